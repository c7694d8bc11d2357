"""The one base of every plugin role: a ``name`` and an optional ``Options`` dataclass.

Each role's abstract base (``BasePlanner``, ``PostureScorer``, ``Sequencer``,
``WholeBodySolver``) derives from :class:`Plugin`, so every plugin is built the same way:
``cls(options, **deps)`` (see :func:`tamp_chairs.registry.create`), its options checked on the
way in, whatever the caller passes.
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from typing import Any, ClassVar, Generic

from typing_extensions import TypeVar

from tamp_chairs.options import options_from_mapping

__all__ = ["OptionsT", "Plugin"]

#: The type of a plugin's options (``Any`` where a plugin class does not say).
OptionsT = TypeVar("OptionsT", default=Any)


class Plugin(Generic[OptionsT]):
    """A plugin: a class attribute ``name`` and optionally its options, a frozen dataclass.

    A plugin names its options class as the type argument of its role's base, and that sets
    ``Options`` (and the type of ``self.options``)::

        @register("planner")
        class MyPlanner(BasePlanner[MyOptions]):
            name = "mine"

    A class may also set ``Options`` itself (then ``self.options`` is ``Any`` to a type
    checker unless it is annotated).

    Args:
        options: an ``Options`` instance, a mapping of its fields (checked key by key and value
            by value), or ``None`` for the defaults.

    Raises:
        ConfigError: an unknown option or a value of the wrong type.
    """

    name: ClassVar[str]
    Options: ClassVar[type[Any] | None] = None
    options: OptionsT

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "Options" in cls.__dict__:
            return
        for base in cls.__dict__.get("__orig_bases__", ()):
            for arg in typing.get_args(base):
                if isinstance(arg, type) and dataclasses.is_dataclass(arg):
                    cls.Options = arg

    def __init__(self, options: Any = None) -> None:
        if self.Options is not None and (options is None or isinstance(options, Mapping)):
            options = options_from_mapping(self.Options, options, type(self).name)
        self.options = options
