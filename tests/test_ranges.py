"""The value ranges that options fields declare (tamp_chairs.ranges): every declared range of
every plugin's options, and of the motion and room data, refuses the values just outside it and
keeps those at its closed ends."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import pytest

from tamp_chairs import registry
from tamp_chairs.cspace.search import SearchOptions
from tamp_chairs.domain.model import Room, TableSpec
from tamp_chairs.motion import MotionOptions
from tamp_chairs.ranges import Checked, Choice, Range, at_least, one_of, positive, within
from tamp_chairs.robot.chair import ChairGeometry

_KEY = "tamp_chairs.range"


def _options_classes() -> list[type[Any]]:
    classes: list[type[Any]] = [MotionOptions, SearchOptions, TableSpec, ChairGeometry]
    for role in ("planner", "posture_scorer", "sequencer", "wholebody"):
        for name in registry.known(role):
            opts = registry.get(role, name).Options
            if opts is not None and opts not in classes:
                classes.append(opts)
    return classes


def _outside(rng: Range) -> list[float]:
    """Values just outside ``rng`` (and a non-number)."""
    step = 1 if rng.integer else 1e-6
    out: list[Any] = ["x", True]
    if rng.lo is not None:
        out.append(rng.lo if rng.lo_open else rng.lo - step)
    if rng.hi is not None:
        out.append(rng.hi if rng.hi_open else rng.hi + step)
    if not rng.integer:
        out.append(float("nan"))
    return out


CASES = [
    (cls, f.name, f.metadata[_KEY])
    for cls in _options_classes()
    for f in dataclasses.fields(cls)
    if _KEY in f.metadata
]


def test_the_options_of_the_package_declare_their_ranges() -> None:
    owners = {cls.__name__ for cls, _, _ in CASES}
    assert {"LatticeOptions", "OmplOptions", "SimilarityOptions", "MotionOptions"} <= owners
    assert len(CASES) > 60


@pytest.mark.parametrize(
    ("cls", "name", "rng"), CASES, ids=[f"{c.__name__}.{n}" for c, n, _ in CASES]
)
def test_a_value_outside_a_declared_range_is_refused_with_its_name(
    cls: type[Any], name: str, rng: Range | Choice
) -> None:
    bad: list[Any] = _outside(rng) if isinstance(rng, Range) else ["not one of them", 3]
    for value in bad:
        with pytest.raises(ValueError, match=rf"{name} must be"):
            cls(**{name: value})
    if isinstance(rng, Range) and rng.lo is not None and not rng.lo_open:
        try:  # a closed end is in the range (other checks of the class may still refuse it)
            cls(**{name: int(rng.lo) if rng.integer else rng.lo})
        except ValueError as err:
            assert f"{name} must be" not in str(err)


def test_messages_say_the_range_in_words() -> None:
    @dataclass(frozen=True)
    class Opts(Checked):
        step: float = positive(0.05)
        passes: int = at_least(1, 3)
        margin: float = within(0.0, 0.2, 0.1)
        cell: float = within(0.0, 0.05, 0.05, lo_open=True)
        mode: str = one_of(("fast", "slow"), "fast")

    assert Opts().passes == 3
    cases: list[tuple[dict[str, Any], str]] = [
        ({"step": -1.0}, "step must be positive, got -1.0"),
        ({"passes": 0}, "passes must be an integer >= 1, got 0"),
        ({"passes": 1.5}, "passes must be an integer >= 1, got 1.5"),
        ({"margin": 0.3}, "margin must be in [0, 0.2], got 0.3"),
        ({"cell": 0.0}, "cell must be in (0, 0.05], got 0.0"),
        ({"mode": "medium"}, "mode must be one of fast, slow, got 'medium'"),
    ]
    for kwargs, message in cases:
        with pytest.raises(ValueError) as err:
            Opts(**kwargs)
        assert str(err.value) == message


def test_a_default_outside_its_own_range_is_a_programming_error() -> None:
    with pytest.raises(ValueError, match="default -1 is not > 0"):
        positive(-1)
    with pytest.raises(ValueError, match="default 'x' is not one of a, b"):
        one_of(("a", "b"), "x")


def test_the_room_names_the_key_of_a_bad_size() -> None:
    with pytest.raises(ValueError, match=r"room\.depth must be positive, got 0"):
        Room(4.0, 0)
    with pytest.raises(ValueError, match=r"table\.leg_inset must be >= 0"):
        TableSpec(leg_inset=-0.01)
