"""Value ranges declared on the fields of options dataclasses, and one check for all of them.

A field says its range where it is declared::

    @dataclass(frozen=True)
    class MyOptions(Checked):
        step: float = positive(0.05)          # (0, inf)
        margin: float = within(0.0, 0.2, 0.08)  # [0, 0.2]
        passes: int = at_least(1, 3)          # [1, inf), an integer

and :class:`Checked`'s ``__post_init__`` (or :func:`check_ranges`, from a ``__post_init__`` of
one's own) refuses a value outside it with one message shape: ``"step must be positive, got
-1"``; :func:`one_of` does the same for a string field with a fixed set of values.  A number
must be finite and not a bool; an integer field refuses a float.  The module imports nothing of
the package, so that every layer can use it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, TypeVar, overload

__all__ = [
    "Checked",
    "Choice",
    "Range",
    "at_least",
    "check_ranges",
    "nonnegative",
    "one_of",
    "positive",
    "within",
]

N = TypeVar("N", int, float)

_KEY = "tamp_chairs.range"


@dataclass(frozen=True)
class Range:
    """An interval of numbers: ``lo``/``hi`` (``None``: unbounded), each end open or closed."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    optional: bool = False  # ``None`` is allowed too (a null in YAML: "off")

    def describe(self) -> str:
        """The range in words: ``positive``, ``>= 0``, ``in (0, 0.05]``, ``>= 0 or null``."""
        return self._interval() + (" or null" if self.optional else "")

    def _interval(self) -> str:
        if self.lo == 0 and self.hi is None and not self.integer:
            return "positive" if self.lo_open else ">= 0"
        if self.hi is None:
            return f"{'>' if self.lo_open else '>='} {_num(self.lo)}"
        if self.lo is None:
            return f"{'<' if self.hi_open else '<='} {_num(self.hi)}"
        left, right = "(" if self.lo_open else "[", ")" if self.hi_open else "]"
        return f"in {left}{_num(self.lo)}, {_num(self.hi)}{right}"

    def contains(self, value: object) -> bool:
        """Whether ``value`` is a finite number (an integer if so declared) in the range, or
        ``None`` where the range is optional."""
        if value is None:
            return self.optional
        if isinstance(value, bool) or not isinstance(value, int | float):
            return False
        if self.integer and not isinstance(value, int):
            return False
        if not math.isfinite(value):
            return False
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            return False
        return self.hi is None or (value < self.hi if self.hi_open else value <= self.hi)


@dataclass(frozen=True)
class Choice:
    """A set of allowed strings."""

    choices: tuple[str, ...]

    def describe(self) -> str:
        """The choices in words: ``one of a, b``."""
        return f"one of {', '.join(self.choices)}"

    def contains(self, value: object) -> bool:
        """Whether ``value`` is one of the choices."""
        return isinstance(value, str) and value in self.choices


def one_of(choices: tuple[str, ...], default: str) -> str:
    """A string field whose value must be one of ``choices``."""
    if default not in choices:
        raise ValueError(f"default {default!r} is not one of {', '.join(choices)}")
    out: str = dataclasses.field(default=default, metadata={_KEY: Choice(tuple(choices))})
    return out


def _num(v: float | None) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _field(default: Any, rng: Range) -> Any:
    if default is dataclasses.MISSING:  # a required float field
        return dataclasses.field(metadata={_KEY: rng})
    rng = dataclasses.replace(rng, integer=isinstance(default, int))
    if not rng.contains(default):
        raise ValueError(f"default {default!r} is not {rng.describe()}")
    return dataclasses.field(default=default, metadata={_KEY: rng})


@overload
def positive() -> Any: ...
@overload
def positive(default: N) -> N: ...
def positive(default: Any = dataclasses.MISSING) -> Any:
    """A field whose value must be > 0 (an integer if ``default`` is one; without a default,
    a required float)."""
    return _field(default, Range(0, None, lo_open=True))


def nonnegative(default: N, *, optional: bool = False) -> N:
    """A field whose value must be >= 0 (or ``None``, with ``optional``)."""
    out: N = _field(default, Range(0, None, optional=optional))
    return out


def at_least(lo: float, default: N, *, optional: bool = False) -> N:
    """A field whose value must be >= ``lo`` (or ``None``, with ``optional``)."""
    out: N = _field(default, Range(lo, None, optional=optional))
    return out


def within(lo: float, hi: float, default: N, *, lo_open: bool = False, hi_open: bool = False) -> N:
    """A field whose value must be in ``[lo, hi]`` (an end left out with ``lo_open`` or
    ``hi_open``)."""
    out: N = _field(default, Range(lo, hi, lo_open=lo_open, hi_open=hi_open))
    return out


def check_ranges(obj: Any, prefix: str = "") -> None:
    """Raise ``ValueError`` naming the first field of the dataclass ``obj`` whose value is
    outside its declared range (``prefix`` goes before the field's name, e.g. ``"chair."``)."""
    for f in dataclasses.fields(obj):
        rng: Range | Choice | None = f.metadata.get(_KEY)
        if rng is None:
            continue
        value = getattr(obj, f.name)
        if not rng.contains(value):
            integer = isinstance(rng, Range) and rng.integer
            what = f"an integer {rng.describe()}" if integer else rng.describe()
            raise ValueError(f"{prefix}{f.name} must be {what}, got {value!r}")


class Checked:
    """A mixin for dataclasses: ``__post_init__`` checks the declared ranges.  A subclass
    with checks of its own calls ``super().__post_init__()`` first."""

    def __post_init__(self) -> None:
        check_ranges(self)
