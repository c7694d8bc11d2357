"""The domain files and the strict loader: every bad input names file, key and line."""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import pytest

from tamp_chairs.cli import main
from tamp_chairs.domain import Chair, load_domain
from tamp_chairs.domain.placement import auto_assignment
from tamp_chairs.errors import DomainError
from tamp_chairs.geometry import Pose2

from .conftest import DOMAINS, TINY


@pytest.mark.parametrize("name", ["school", "face_to_face", "u_shape"])
def test_layouts_load_with_paper_furniture(name: str) -> None:
    d = load_domain(DOMAINS / f"{name}.yaml")
    assert len(d.chairs) >= 8
    assert (d.chair_spec.width, d.chair_spec.depth, d.chair_spec.height) == (0.5, 0.5, 0.9)
    assert (d.table_spec.depth, d.table_spec.width, d.table_spec.height) == (0.7, 1.2, 0.7)
    assert sorted(d.assignment) == sorted(c.id for c in d.chairs)
    assert len(set(d.assignment.values())) == len(d.chairs)


def test_a_u_with_seats_inside_loads_without_chairs_under_its_arms(tmp_path: Path) -> None:
    """Inside the U, the bottom row's two corner tables stand under the arms' ends: they get no
    slot (before, the file was rejected for a slot chair colliding with an arm's table)."""
    text = (DOMAINS / "u_shape.yaml").read_text().replace("seats: outside", "seats: inside")
    path = tmp_path / "u_inside.yaml"
    path.write_text(text.replace("count: 8", "count: 6"))
    d = load_domain(path)
    assert sorted(d.slots) == [
        "T1.front",
        "T2.front",
        "T4.front",
        "T5.front",
        "T6.front",
        "T7.front",
    ]
    assert len(d.chairs) == 6
    # every slot faces into the U: its pose lies between the arms and above the bottom row
    xs = [t.pose.x for t in d.tables]
    for slot in d.slots.values():
        assert min(xs) < slot.pose.x < max(xs) and slot.pose.y > d.tables[0].pose.y


def test_two_seats_a_side_fit_between_the_legs_of_a_default_table(tmp_path: Path) -> None:
    """Two seats on a 1.2 m table: spread evenly they would stand on its legs (the file was
    rejected), so each is kept between the legs; on double_desks' 1.6 m desks they stay evenly
    spread (0.4 m off the middle)."""

    def offsets(table: Any) -> list[float]:
        return sorted(round(s.pose.relative_to(table.pose).y, 3) for s in table.slots)

    text = (
        (DOMAINS / "school.yaml")
        .read_text()
        .replace("\nlayout:\n", "\nlayout:\n  seats_per_side: 2\n")
    )
    path = tmp_path / "school2.yaml"
    path.write_text(text)
    d = load_domain(path)
    spec = d.table_spec
    between = spec.width / 2 - spec.leg_inset - spec.leg_size  # the legs' inner faces [m]
    for t in d.tables:
        near, far = offsets(t)
        assert near == -far and far + d.chair_spec.width / 2 < between
    assert all(offsets(t) == [-0.4, 0.4] for t in load_domain(DOMAINS / "double_desks.yaml").tables)


def test_seed_overrides_the_file_seed() -> None:
    a = load_domain(DOMAINS / "school.yaml", seed=3)
    b = load_domain(DOMAINS / "school.yaml", seed=3)
    c = load_domain(DOMAINS / "school.yaml", seed=4)
    assert a.seed == 3 and a.chairs == b.chairs and a.chairs != c.chairs


def test_random_chairs_keep_their_clearance() -> None:
    d = load_domain(DOMAINS / "face_to_face.yaml", seed=7)
    for a, b in itertools.combinations(d.chairs, 2):
        assert a.pose.distance(b.pose) >= 0.5 + 0.4 - 1e-6  # at least the chair width + clearance


def test_auto_assignment_is_minimal() -> None:
    d = load_domain(DOMAINS / "u_shape.yaml", seed=1)
    chairs = list(d.chairs)[:5]
    slots = dict(list(d.slots.items())[:6])
    got = auto_assignment(chairs, slots)

    def cost(m: dict[str, str]) -> float:
        return sum(d.chair(c).pose.distance(slots[s].pose) for c, s in m.items())

    best = min(
        cost(dict(zip([c.id for c in chairs], perm, strict=True)))
        for perm in itertools.permutations(slots, len(chairs))
    )
    assert math.isclose(cost(got), best, rel_tol=1e-9)


def test_explicit_assignment_and_listed_chairs(tiny_domain: Path) -> None:
    d = load_domain(tiny_domain)
    assert d.assignment == {"c0": "T0.front"}
    assert d.chairs == (Chair("c0", Pose2(1.5, 3.8, math.radians(30))),)


BAD = [
    # (description, file text or None for a missing file, expected fragments)
    ("missing file", None, ["file not found"]),
    ("yaml syntax", "room: {width: 6\nchairs: [", ["YAML syntax error", ":2"]),
    ("empty", "", ["file is empty"]),
    ("not a mapping", "- 1\n- 2\n", ["top level must be a mapping"]),
    ("unknown key", TINY + "colour: red\n", ["colour", "unknown key", ":11"]),
    (
        "wrong type",
        TINY.replace("width: 6.0", "width: wide"),
        ["room.width", "expected a number", ":2"],
    ),
    (
        "negative size",
        TINY.replace("depth: 5.0", "depth: -5.0"),
        ["room.depth", "must be positive"],
    ),
    (
        "overlapping tables",
        TINY.replace(
            "    slots: [{side: front}]\n",
            "    slots: [{side: front}]\n  - id: T1\n    pose: [3.3, 1.0, 90]\n",
        ),
        ["tables[1]", "overlaps table T0", ":7"],
    ),
    (
        "slot outside",
        TINY.replace("[3.0, 1.0, 90]", "[3.0, 0.36, -90]"),
        ["slot T0.front is outside the room"],
    ),
    (
        "chair on furniture",
        TINY.replace("[1.5, 3.8, 30]", "[3.0, 1.0, 0]"),
        ["chairs[0]", "overlaps T0"],
    ),
    (
        "more chairs than slots",
        TINY.replace(
            "  - {id: c0, pose: [1.5, 3.8, 30]}\n",
            "  - {id: c0, pose: [1.5, 3.8, 30]}\n  - {id: c1, pose: [1.0, 2.5, 0]}\n",
        ),
        ["2 chairs but only 1 slots", "chairs"],
    ),
    (
        "unknown slot",
        TINY.replace("assignment: auto", "assignment: {c0: T9.front}"),
        ["assignment.c0", "unknown slot 'T9.front'", "T0.front"],
    ),
    (
        "unknown chair",
        TINY.replace("assignment: auto", "assignment: {c9: T0.front}"),
        ["unknown chair 'c9'"],
    ),
    (
        "bad pose",
        TINY.replace("[1.5, 3.8, 30]", "[1.5, 3.8]"),
        ["chairs[0].pose", "list of 3 numbers"],
    ),
    (
        "more random chairs than slots",
        TINY.replace(
            "chairs:\n  - {id: c0, pose: [1.5, 3.8, 30]}",
            "chairs: {random: {count: 40, clearance: 0.5}}",
        ),
        ["chairs.random.count", "40 chairs but only 1 slots"],
    ),
]


@pytest.mark.parametrize(("what", "text", "fragments"), BAD, ids=[b[0] for b in BAD])
def test_bad_input_is_one_line_with_file_and_key(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    what: str,
    text: str | None,
    fragments: list[str],
) -> None:
    path = tmp_path / "room.yaml"
    if text is not None:
        path.write_text(text)
    with pytest.raises(DomainError):
        load_domain(path)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert str(path) in err
    for frag in fragments:
        assert frag in err, (frag, err)


def test_a_robot_start_in_the_furniture_is_rejected(tmp_path: Path) -> None:
    path = tmp_path / "room.yaml"
    path.write_text(TINY.replace("[5.0, 4.2, 180]", "[3.0, 1.0, 0]"))
    with pytest.raises(DomainError, match=r"robot.start: the robot's start pose collides with T0"):
        load_domain(path)
