"""Options dataclasses from YAML or from Python data, with one set of checks.

:func:`options_from_node` builds a frozen options dataclass from a :class:`~tamp_chairs.config.
YNode` mapping: unknown keys are refused, and every value, each element of a tuple, list or
mapping included, is checked against its type hint; the dataclass then checks ranges in its
``__post_init__``.  :func:`options_from_mapping` does the same for plain Python data (the
API), seen through :class:`PlainNode`; every error names the key path (and, from a file, the
file and line).
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any, TypeVar

from tamp_chairs.config import YNode, _key_join
from tamp_chairs.errors import ConfigError, InputError

__all__ = ["PlainNode", "is_null", "options_from_mapping", "options_from_node", "plain"]

T = TypeVar("T")


def is_null(node: YNode) -> bool:
    """Whether ``node`` is null (YAML's ``null``, ``~`` or an empty value; ``None``)."""
    return node.is_null()


def _convert(hint: Any, node: YNode) -> Any:
    """The value of ``node`` as type ``hint`` (a dataclass, bool, int, float, str, a tuple,
    list or mapping of those, or an optional of one), checked element by element."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        options = [a for a in args if a is not type(None)]
        if is_null(node):
            if len(options) < len(args):
                return None
            raise node.fail("must not be null")
        if len(options) == 1:
            return _convert(options[0], node)
        return node.value() if not (node.is_mapping() or node.is_sequence()) else plain(node)
    if dataclasses.is_dataclass(hint) and isinstance(hint, type):
        if isinstance(node, PlainNode) and isinstance(node.data, hint):
            return node.data  # already built (the Python API)
        return options_from_node(hint, node)
    if hint is bool:
        return node.as_bool()
    if hint is float:
        return node.as_float()
    if hint is int:
        return node.as_int()
    if hint is str:
        return node.as_str()
    if origin is tuple:
        items = node.seq()
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], i) for i in items)
        if args:
            if len(items) != len(args):
                raise node.fail(f"expected a list of {len(args)} items, got {len(items)}")
            return tuple(_convert(a, i) for a, i in zip(args, items, strict=True))
        return tuple(plain(i) for i in items)
    if origin is list:
        return [_convert(args[0], i) if args else plain(i) for i in node.seq()]
    if origin in (dict, Mapping) or hint in (dict, Mapping):
        vhint = args[1] if len(args) == 2 else Any
        return {k: _convert(vhint, v) for k, v in node.items()}
    return plain(node)


def plain(node: YNode) -> Any:
    """``node`` as plain data (mappings, lists and scalars)."""
    if node.is_mapping():
        return {k: plain(v) for k, v in node.items()}
    if node.is_sequence():
        return [plain(v) for v in node.seq()]
    return node.value()


def options_from_node(cls: type[T], node: YNode | None) -> T:
    """Build the frozen dataclass ``cls`` from a YAML mapping, strict about keys and types
    (every element of a tuple, list or mapping is checked against its type hint).

    The dataclass validates ranges in its ``__post_init__``; a ``ValueError`` from it becomes an
    error naming the file and key.
    """
    if node is None:
        return cls()
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    kwargs: dict[str, Any] = {}
    for key, value in node.items():
        if key not in fields:
            raise value.fail(f"unknown option; expected one of: {', '.join(sorted(fields))}")
        kwargs[key] = _convert(hints[key], value)
    try:
        return cls(**kwargs)
    except (ValueError, TypeError, OverflowError) as exc:
        raise node.fail(str(exc)) from None


class PlainNode(YNode):
    """Plain Python data (the Python API's options) seen through the :class:`YNode` accessors,
    so that it is checked by the same code as a YAML file; errors name the key path.

    Args:
        data: the value (mappings, sequences, scalars, or already built option objects).
        path: its key path, for messages.
    """

    def __init__(self, data: Any, path: str = "", error: type[InputError] = ConfigError) -> None:
        super().__init__(path, "", error)
        self.data = data

    @property
    def line(self) -> int:
        """Plain data has no line (0)."""
        return 0

    def fail(self, message: str) -> InputError:
        """An error (to ``raise``) about this value, naming its key path."""
        return self.error(message, key=self.path or None)

    def is_null(self) -> bool:
        """Whether the value is ``None``."""
        return self.data is None

    def is_mapping(self) -> bool:
        """Whether the value is a mapping."""
        return isinstance(self.data, Mapping)

    def is_sequence(self) -> bool:
        """Whether the value is a list or tuple."""
        return isinstance(self.data, list | tuple)

    def _pairs(self) -> list[tuple[str, YNode]]:
        if not self.is_mapping():
            raise self.fail(f"expected a mapping, got {self._kind()}")
        out: list[tuple[str, YNode]] = []
        for key, value in self.data.items():
            if not isinstance(key, str):
                raise self.fail(f"keys must be strings, got {key!r}")
            out.append((key, PlainNode(value, _key_join(self.path, key), self.error)))
        return out

    def seq(self) -> list[YNode]:
        """Items of a list or tuple."""
        if not self.is_sequence():
            raise self.fail(f"expected a list, got {self._kind()}")
        return [PlainNode(v, _key_join(self.path, i), self.error) for i, v in enumerate(self.data)]

    def _kind(self) -> str:
        if self.is_mapping():
            return "a mapping"
        if self.is_sequence():
            return "a list"
        return f"{self.data!r}"

    def value(self) -> Any:
        """The value itself."""
        return self.data


def options_from_mapping(cls: type[T], data: Mapping[str, Any] | None, where: str = "") -> T:
    """Build the frozen dataclass ``cls`` from a plain mapping (the Python API's equal of
    :func:`options_from_node`, with the same checks of keys and of every value's type).

    Raises:
        ConfigError: an unknown key or a value of the wrong type, naming its key path.
    """
    if data is None:
        return cls()
    if isinstance(data, cls):
        return data
    return options_from_node(cls, PlainNode(data, where))
