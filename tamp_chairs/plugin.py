"""The one base of every plugin role: a ``name`` and an optional ``Options`` dataclass.

Each role's abstract base (``BasePlanner``, ``PostureScorer``, ``Sequencer``,
``WholeBodySolver``) derives from :class:`Plugin`, so every plugin is built the same way:
``cls(options, **deps)`` (see :func:`tamp_chairs.registry.create`), its options checked on the
way in, whatever the caller passes.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

from tamp_chairs.options import options_from_mapping

__all__ = ["Plugin"]


class Plugin:
    """A plugin: a class attribute ``name`` and optionally ``Options`` (a frozen dataclass).

    Args:
        options: an ``Options`` instance, a mapping of its fields (checked key by key and value
            by value), or ``None`` for the defaults.

    Raises:
        ConfigError: an unknown option or a value of the wrong type.
    """

    name: ClassVar[str]
    Options: ClassVar[type[Any] | None] = None

    def __init__(self, options: Any = None) -> None:
        if self.Options is not None and (options is None or isinstance(options, Mapping)):
            options = options_from_mapping(self.Options, options, type(self).name)
        self.options = options
