"""The input boundary: every file the package reads, and strict YAML reading.

:func:`read_input` is the one door every input file goes through (domain, solve, experiment and
robot configs, verification options, ``plan.json``): it refuses what is not a regular file,
what is larger than its limit and what is not UTF-8, each as an :class:`InputError` naming the
file.  :func:`read_yaml` parses a file into a :class:`YamlNode` tree, whose :class:`YNode`
accessors check types and ranges and raise the caller's error class (``DomainError``,
``ConfigError``) naming the file, the key path and the line.  Options dataclasses are built
from it by :mod:`tamp_chairs.options`.
"""

from __future__ import annotations

import abc
import math
import os
import re
import stat
import typing
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from tamp_chairs.errors import ConfigError, InputError

__all__ = ["MAX_PLAN_BYTES", "MAX_YAML_BYTES", "YNode", "YamlNode", "read_input", "read_yaml"]

#: Largest YAML input (domain, configs) [bytes]; the paper rooms' files are about 1 kB.
MAX_YAML_BYTES = 1 << 20
#: Largest ``plan.json`` [bytes]; a 48-chair room's plan is a few MB.
MAX_PLAN_BYTES = 256 << 20


_EXPONENT = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+$")


def _key_join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


class YNode(abc.ABC):
    """One input value with where it came from, read through checking accessors.

    The accessors (:meth:`get`, :meth:`req`, :meth:`items`, :meth:`check_keys`, :meth:`seq`,
    :meth:`as_float`, :meth:`as_int`, ...) check structure, types and ranges and raise
    ``error`` naming the file, the key path and the line.  They stand on a few primitives that
    each kind of node gives: :class:`YamlNode` (a value of a YAML document) and
    :class:`~tamp_chairs.options.PlainNode` (plain Python data, the API's options).

    Attributes:
        path: the key path from the top (``tables[2].pose``), empty at the top.
        file: the file name used in error messages.
        error: the exception class raised on bad values.
    """

    def __init__(self, path: str, file: str, error: type[InputError] = ConfigError) -> None:
        self.path = path
        self.file = file
        self.error = error
        self._used: set[str] = set()

    # -- the primitives ------------------------------------------------------------------------
    @property
    @abc.abstractmethod
    def line(self) -> int:
        """1-based line of the value in its file (0: none)."""

    def fail(self, message: str) -> InputError:
        """An error (to ``raise``) about this value."""
        return self.error(message, file=self.file, key=self.path or None, line=self.line)

    @abc.abstractmethod
    def is_null(self) -> bool:
        """Whether the value is null."""

    @abc.abstractmethod
    def is_mapping(self) -> bool:
        """Whether the value is a mapping."""

    @abc.abstractmethod
    def is_sequence(self) -> bool:
        """Whether the value is a sequence."""

    @abc.abstractmethod
    def _pairs(self) -> list[tuple[str, YNode]]:
        """``(key, value)`` of a mapping, in order (an error for anything else)."""

    @abc.abstractmethod
    def seq(self) -> list[YNode]:
        """Items of a sequence."""

    @abc.abstractmethod
    def _kind(self) -> str:
        """What the value is, for messages (``a mapping``, ``a list``, the value's repr)."""

    @abc.abstractmethod
    def value(self) -> Any:
        """The plain Python value."""

    def _scalar(self) -> Any:
        """The plain value of a scalar, or ``None`` for a mapping or a sequence."""
        return None if self.is_mapping() or self.is_sequence() else self.value()

    def _number(self) -> Any:
        """The scalar as read for a number (default: :meth:`_scalar`)."""
        return self._scalar()

    # -- structure -----------------------------------------------------------------------------
    def keys(self) -> list[str]:
        """Keys of a mapping, in file order."""
        return [k for k, _ in self._pairs()]

    def items(self) -> Iterator[tuple[str, YNode]]:
        """``(key, value)`` pairs of a mapping (marks every key used)."""
        for key, value in self._pairs():
            self._used.add(key)
            yield key, value

    def has(self, key: str) -> bool:
        """Whether a mapping has ``key``."""
        return key in self.keys()

    def get(self, key: str) -> YNode | None:
        """The value under ``key`` of a mapping, or ``None``; marks the key used."""
        self._used.add(key)
        for k, v in self._pairs():
            if k == key:
                return v
        return None

    def req(self, key: str) -> YNode:
        """The value under ``key``; a missing key is an error."""
        value = self.get(key)
        if value is None:
            raise self.fail(f"missing required key {key!r}")
        return value

    def check_keys(self, allowed: typing.Iterable[str] | None = None) -> None:
        """Reject keys other than ``allowed`` (default: those read so far)."""
        ok = set(self._used if allowed is None else allowed)
        for key, value in self._pairs():
            if key not in ok:
                raise value.fail(f"unknown key; expected one of: {', '.join(sorted(ok))}")

    # -- scalars -------------------------------------------------------------------------------
    def as_float(
        self, *, minimum: float | None = None, positive: bool = False, maximum: float | None = None
    ) -> float:
        """A number (int or float), optionally at least ``minimum``, positive, at most
        ``maximum``."""
        v = self._number()
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail(f"expected a number, got {self._kind()}")
        try:
            f = float(v)
        except OverflowError:
            raise self.fail(f"number too large, got {self._kind()}") from None
        if not math.isfinite(f):
            raise self.fail(f"expected a finite number, got {f}")
        if positive and not f > 0:
            raise self.fail(f"must be positive, got {f:g}")
        return _in_range(self, f, minimum, maximum, "g")

    def as_int(self, *, minimum: int | None = None, maximum: int | None = None) -> int:
        """An integer, optionally at least ``minimum`` and at most ``maximum``."""
        v = self._scalar()
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(f"expected an integer, got {self._kind()}")
        return _in_range(self, v, minimum, maximum, "")

    def as_str(self, choices: typing.Collection[str] | None = None) -> str:
        """A string, optionally one of ``choices``."""
        v = self._scalar()
        if not isinstance(v, str) or v == "":
            raise self.fail(f"expected a non-empty string, got {self._kind()}")
        if choices is not None and v not in choices:
            raise self.fail(f"must be one of {', '.join(sorted(choices))}; got {v!r}")
        return v

    def as_bool(self) -> bool:
        """``true`` or ``false``."""
        v = self._scalar()
        if not isinstance(v, bool):
            raise self.fail(f"expected true or false, got {self._kind()}")
        return v

    def floats(self, n: int) -> list[float]:
        """A list of exactly ``n`` numbers."""
        items = self.seq()
        if len(items) != n:
            raise self.fail(f"expected a list of {n} numbers, got {len(items)} items")
        return [i.as_float() for i in items]


_N = typing.TypeVar("_N", int, float)


def _in_range(node: YNode, v: _N, minimum: _N | None, maximum: _N | None, spec: str) -> _N:
    """``v`` if it is at least ``minimum`` and at most ``maximum`` (where given), else the
    error at ``node`` (numbers written with the format ``spec``)."""
    if minimum is not None and v < minimum:
        raise node.fail(f"must be at least {minimum:{spec}}, got {v:{spec}}")
    if maximum is not None and v > maximum:
        raise node.fail(f"must be at most {maximum:{spec}}, got {v:{spec}}")
    return v


class YamlNode(YNode):
    """A value of a YAML document (:func:`read_yaml`).

    Attributes:
        node: the underlying ``yaml.Node``.
    """

    def __init__(
        self, node: yaml.Node, path: str, file: str, error: type[InputError] = ConfigError
    ) -> None:
        super().__init__(path, file, error)
        self.node = node

    @property
    def line(self) -> int:
        """1-based line of the value in its file."""
        return int(self.node.start_mark.line) + 1

    def is_null(self) -> bool:
        """Whether the value is YAML's null."""
        return isinstance(self.node, yaml.ScalarNode) and self.node.tag == "tag:yaml.org,2002:null"

    def is_mapping(self) -> bool:
        """Whether the value is a YAML mapping."""
        return isinstance(self.node, yaml.MappingNode)

    def is_sequence(self) -> bool:
        """Whether the value is a YAML sequence."""
        return isinstance(self.node, yaml.SequenceNode)

    def _child(self, node: yaml.Node, key: str | int) -> YamlNode:
        return YamlNode(node, _key_join(self.path, key), self.file, self.error)

    def _pairs(self) -> list[tuple[str, YNode]]:
        if not self.is_mapping():
            raise self.fail(f"expected a mapping, got {self._kind()}")
        out: list[tuple[str, YNode]] = []
        seen: set[str] = set()
        for knode, vnode in self.node.value:
            if not isinstance(knode, yaml.ScalarNode):
                raise YamlNode(knode, self.path, self.file, self.error).fail("keys must be strings")
            key = str(knode.value)
            if key in seen:
                raise self._child(knode, key).fail("duplicate key")
            seen.add(key)
            out.append((key, self._child(vnode, key)))
        return out

    def seq(self) -> list[YNode]:
        """Items of a sequence."""
        if not self.is_sequence():
            raise self.fail(f"expected a list, got {self._kind()}")
        return [self._child(n, i) for i, n in enumerate(self.node.value)]

    def _kind(self) -> str:
        if isinstance(self.node, yaml.MappingNode):
            return "a mapping"
        if isinstance(self.node, yaml.SequenceNode):
            return "a list"
        return f"{self.node.value!r}"

    def value(self) -> Any:
        """The plain Python value (for scalars, as YAML resolves it)."""
        if not isinstance(self.node, yaml.ScalarNode):
            raise self.fail(f"expected a single value, got {self._kind()}")
        try:
            return yaml.SafeLoader("").construct_object(self.node)
        except (yaml.YAMLError, ValueError, OverflowError) as exc:
            # a tag the safe loader refuses (``!!python/...``) or cannot apply (``!!float abc``)
            what = getattr(exc, "problem", None) or str(exc)
            raise self.fail(
                f"cannot read value {self.node.value!r} ({self.node.tag}): {what}"
            ) from None

    def _number(self) -> Any:
        v = self._scalar()
        if isinstance(v, str) and getattr(self.node, "style", "") is None and _EXPONENT.match(v):
            v = float(v)  # YAML 1.1 reads 1e9 and 1e-3 (no dot or sign) as strings
        return v


def read_input(
    path: str | Path, error: type[InputError] = ConfigError, *, limit: int = MAX_YAML_BYTES
) -> str:
    """The text of the input file ``path``, checked at the door.

    Args:
        path: the file.
        error: the error class to raise (``DomainError``, ``ConfigError``, ``PlanError``).
        limit: largest accepted size [bytes].

    Raises:
        error: the file is missing, a folder, not a regular file (a device, a pipe), larger
            than ``limit``, unreadable or not UTF-8; the message names the file.
    """
    file = str(path)
    try:
        fd = os.open(file, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise error("file not found", file=file) from None
    except IsADirectoryError:
        raise error("is a directory, expected a file", file=file) from None
    except (OSError, ValueError) as exc:
        raise error(f"cannot open: {getattr(exc, 'strerror', None) or exc}", file=file) from None
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise error("is a directory, expected a file", file=file)
        if not stat.S_ISREG(st.st_mode):
            raise error("not a regular file (a device, a pipe or a socket)", file=file)
        if st.st_size > limit:
            raise error(f"file is {st.st_size} bytes, larger than the limit of {limit}", file=file)
        with os.fdopen(fd, "rb", closefd=False) as f:
            raw = f.read(limit + 1)
    except OSError as exc:
        raise error(f"cannot read: {exc.strerror or exc}", file=file) from None
    finally:
        os.close(fd)
    if len(raw) > limit:
        raise error(f"file is larger than the limit of {limit} bytes", file=file)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"not UTF-8 text (byte {exc.start})", file=file) from None


def read_yaml(path: str | Path, error: type[InputError] = ConfigError) -> YNode:
    """Parse ``path`` (through :func:`read_input`) into a :class:`YNode`; the top level must be
    a mapping.

    Raises:
        error: the file is missing or unreadable, too large, not valid YAML, empty, or not a
            mapping.
    """
    file = str(path)
    text = read_input(path, error)
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = None if mark is None else mark.line + 1
        what = exc.problem or exc.context or "invalid YAML"
        raise error(f"YAML syntax error: {what}", file=file, line=line) from None
    except yaml.YAMLError as exc:
        raise error(f"YAML error: {exc}", file=file) from None
    if node is None:
        raise error("file is empty, expected a mapping", file=file)
    top = YamlNode(node, "", file, error)
    if not top.is_mapping():
        raise top.fail(f"top level must be a mapping, got {top._kind()}")
    return top
