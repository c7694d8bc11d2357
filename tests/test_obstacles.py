"""Static obstacles, keep-clear regions and room outlines: their geometry (cylinders as slabs,
polygon walls), the strict loader, and their part in the planning world and the map."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tamp_chairs.cli import main
from tamp_chairs.cspace.grid import Lattice
from tamp_chairs.cspace.map import CSpaceMap
from tamp_chairs.cspace.proofs import components
from tamp_chairs.domain import build_world, load_domain
from tamp_chairs.errors import DomainError
from tamp_chairs.geometry import Body, Box2, Pose2, World
from tamp_chairs.geometry.solids import Polygon, boxes_overlap, cylinder_body
from tamp_chairs.verify.keep_clear import KeepClearWatch

from .conftest import DOMAINS

L_ROOM = """\
name: l_room
room:
  outline: [[0, 0], [8, 0], [8, 4], [5, 4], [5, 7], [0, 7]]
tables:
  - {id: T0, pose: [2.0, 1.5, 90], slots: [{side: front}]}
obstacles:
  - {id: pillar, shape: cylinder, radius: 0.3, pose: [6.5, 2.0, 0], height: 2.5}
  - {id: cabinet, shape: box, size: [0.5, 1.5], pose: [0.25, 5.0, 0], height: 1.8}
keep_clear:
  - {id: door, pose: [7.4, 1.0, 0], size: [1.2, 1.0]}
chairs:
  - {id: c0, pose: [3.0, 5.0, 0]}
robot: {start: [2.0, 6.2, 0]}
"""


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "room.yaml"
    p.write_text(text)
    return p


def test_cylinder_slabs_hold_the_disc_and_cores_lie_inside_it() -> None:
    rng = np.random.default_rng(0)
    for radius in (0.05, 0.25, 1.3):
        body = cylinder_body("p", radius, 2.0)
        # points of the disc are in some slab's box
        r = radius * np.sqrt(rng.uniform(0, 1, 2000))
        a = rng.uniform(0, 2 * math.pi, 2000)
        pts = np.stack([r * np.cos(a), r * np.sin(a)], axis=1)
        held = np.zeros(len(pts), bool)
        for part in body.parts:
            held |= part.box.contains(pts, 1e-12)
        assert held.all()
        # every core corner is in the disc, every core inside its box
        for part in body.parts:
            assert part.core is not None
            assert (np.linalg.norm(part.core.corners(), axis=1) <= radius + 1e-9).all()
            assert part.box.contains(part.core.corners(), 1e-9).all()
        # the slabs stick out of the disc by little: the bound of CYLINDER_SLABS's comment,
        # and 11 % more area than the disc
        far = max(np.linalg.norm(p.box.corners(), axis=1).max() for p in body.parts)
        assert far <= radius * math.sqrt(1 + math.sin(math.pi / len(body.parts))) + 1e-9
        area = sum(p.box.length * p.box.width for p in body.parts)
        assert area < 1.12 * math.pi * radius**2


def test_map_of_a_pillar_is_conservative_both_ways() -> None:
    """Free states keep the body off the true disc; states the map calls surely occupied
    (the possibly-free labels are 0) really make the body meet the disc."""
    radius, c = 0.3, (1.0, 1.0)
    world = World((0.0, 0.0, 2.0, 2.0))
    world.add("pillar", cylinder_body("pillar", radius, 2.5), Pose2(*c, 0.0))
    probe = Body.box("probe", 0.5, 0.3, 1.0)
    m = CSpaceMap(world, probe, Lattice.over(world.bounds, 0.05, 72))
    labels = components(m)
    rng = np.random.default_rng(1)
    lat = m.lattice
    checked_free = checked_sure = 0
    for _ in range(3000):
        k, iy, ix = int(rng.integers(72)), int(rng.integers(lat.ny)), int(rng.integers(lat.nx))
        centre = lat.pose_of(k, iy, ix)
        pose = Pose2(
            centre.x + rng.uniform(-0.025, 0.025),
            centre.y + rng.uniform(-0.025, 0.025),
            centre.yaw + rng.uniform(-lat.dtheta / 2, lat.dtheta / 2),
        )
        box = probe.placed_outline(pose)
        # distance from the disc centre to the probe square (exact for a rectangle)
        local = box.pose.inverse().transform(np.array([c]))[0]
        dx = max(abs(local[0]) - box.length / 2, 0.0)
        dy = max(abs(local[1]) - box.width / 2, 0.0)
        meets_disc = math.hypot(dx, dy) < radius
        inside_room = all(0.0 <= v <= 2.0 for v in box.corners().ravel())
        if m.free[k, iy, ix]:
            checked_free += 1
            assert not meets_disc
        if labels[k, iy, ix] == 0 and inside_room:
            checked_sure += 1
            assert meets_disc
    assert checked_free > 500 and checked_sure > 20


def test_polygon_walls_close_the_outline() -> None:
    poly = Polygon([[0, 0], [8, 0], [8, 4], [5, 4], [5, 7], [0, 7]])
    walls = poly.walls(0.1)
    rng = np.random.default_rng(2)
    pts = rng.uniform(-0.1, 8.1, (20000, 2))
    pts[:, 1] *= 7.2 / 8.2
    pts[:, 1] -= 0.0
    outside = ~poly.contains_points(pts)
    # a point outside the room but within 0.1 m of it lies in a wall
    near = np.array([min(_dist_to_poly(p, poly), 1.0) for p in pts]) < 0.095
    covered = np.zeros(len(pts), bool)
    for w in walls:
        covered |= w.contains(pts)
    assert (covered[outside & near]).all()
    # no wall reaches into the room
    assert not covered[~outside & (np.array([_dist_to_poly(p, poly) for p in pts]) > 1e-6)].any()


def _dist_to_poly(p: np.ndarray, poly: Polygon) -> float:
    best = math.inf
    for i in range(len(poly.points)):
        a, b = poly.edge(i)
        t = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
        best = min(best, float(np.linalg.norm(p - (a + t * (b - a)))))
    return best


def test_outline_room_contains_only_boxes_on_its_floor(tmp_path: Path) -> None:
    d = load_domain(_write(tmp_path, L_ROOM))
    room = d.room
    assert room.bounds == (0.0, 0.0, 8.0, 7.0)
    assert room.contains(Box2(Pose2(2.0, 6.0, 0.3), 0.5, 0.5))
    assert not room.contains(Box2(Pose2(6.5, 5.5, 0.0), 0.5, 0.5))  # in the missing corner
    assert not room.contains(Box2(Pose2(5.0, 4.0, 0.0), 0.5, 0.5))  # across the inner corner
    assert [n for n, _, _ in room.walls()] == [f"wall_{k}" for k in range(6)]


def test_obstacles_and_keep_clear_are_in_the_planning_world(tmp_path: Path) -> None:
    d = load_domain(_write(tmp_path, L_ROOM))
    world = build_world(d)
    assert {"pillar", "cabinet", "door"} <= set(world.names())
    robot = d.robot.body()
    assert "door" in world.collision.collisions(robot, Pose2(7.4, 1.0, 0.0))
    assert "pillar" in world.collision.collisions(robot, Pose2(6.5, 2.5, 0.0))
    # the slabs are close to the disc: 0.34 m from the axis the robot's side is clear
    half = robot.outline.width / 2
    assert not world.collision.collisions(robot, Pose2(6.5 + 0.3 + half + 0.02, 2.0, math.pi / 2))
    # the missing corner is walled off
    assert world.collision.collisions(robot, Pose2(5.1, 5.0, 0.0))


def test_random_chairs_stay_on_an_outline_floor(tmp_path: Path) -> None:
    text = L_ROOM.replace(
        "chairs:\n  - {id: c0, pose: [3.0, 5.0, 0]}", "chairs: {random: {count: 1, clearance: 0.1}}"
    )
    room = load_domain(_write(tmp_path, text)).room
    for seed in range(15):
        d = load_domain(_write(tmp_path, text), seed=seed)
        for c in d.chairs:
            assert room.contains(d.chair_spec.body().placed_outline(c.pose))
            assert not boxes_overlap(
                d.chair_spec.body().placed_outline(c.pose), d.keep_clear[0].area
            )


@pytest.mark.parametrize(
    ("old", "new", "key", "words"),
    [
        ("pose: [3.0, 5.0, 0]}", "pose: [7.4, 1.2, 0]}", "chairs[0]", "keep-clear region door"),
        ("pose: [6.5, 2.0, 0]", "pose: [2.0, 1.5, 0]", "obstacles[0]", "overlaps table T0"),
        ("pose: [6.5, 2.0, 0]", "pose: [2.0, 2.3, 0]", "obstacles[0]", "slot T0.front"),
        ("pose: [6.5, 2.0, 0]", "pose: [6.5, 5.5, 0]", "obstacles[0]", "not inside the room"),
        ("pose: [7.4, 1.0, 0]", "pose: [2.0, 1.5, 0]", "keep_clear[0]", "table T0"),
        ("id: door", "id: T0", "keep_clear[0]", "a table"),
        ("radius: 0.3", "radius: -1", "obstacles[0].radius", "positive"),
        ("shape: box", "shape: cone", "obstacles[1].shape", "one of"),
        ("[0, 0], [8, 0]", "[0, 0], [8, 7], [8, 0]", "room.outline", "cross"),
        ("robot: {start: [2.0, 6.2, 0]}", "robot: {start: [7.4, 1.0, 0]}", "robot.start", "door"),
    ],
)
def test_bad_static_inputs_name_file_key_and_line(
    tmp_path: Path, old: str, new: str, key: str, words: str
) -> None:
    assert old in L_ROOM
    path = _write(tmp_path, L_ROOM.replace(old, new, 1))
    with pytest.raises(DomainError) as info:
        load_domain(path)
    err = info.value
    assert err.key == key, str(err)
    assert err.line is not None and err.line > 1
    assert words in str(err)


@pytest.mark.parametrize(
    ("old", "new", "where"),
    [
        (
            "pose: [3.0, 5.0, 0]}",
            "pose: [7.4, 1.2, 0]}",
            ":12: chairs[0]: chair c0 stands in keep-clear region door",
        ),
        (
            "pose: [6.5, 2.0, 0]",
            "pose: [2.0, 1.5, 0]",
            ":7: obstacles[0]: obstacle pillar overlaps table T0",
        ),
    ],
)
def test_cli_rejects_with_one_line_naming_file_line_and_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], old: str, new: str, where: str
) -> None:
    path = _write(tmp_path, L_ROOM.replace(old, new))
    for command in ("validate", "solve"):
        assert (
            main(
                [command, str(path), "--out", str(tmp_path / "out")][
                    : 2 if command == "validate" else 4
                ]
            )
            == 2
        )
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "Traceback" not in err
        assert f"{path}{where}" in err, err
    assert not (tmp_path / "out").exists()


def test_keep_clear_watch_reports_each_entry_once() -> None:
    d = load_domain(DOMAINS / "lecture_room.yaml")
    door = d.keep_clear[0].area
    watch = KeepClearWatch(d, d.robot.body().outline, 0.002)
    away = Pose2(6.0, 8.0, 0.0)
    inside = Pose2(door.pose.x, door.pose.y, 0.0)
    for t, pose in enumerate([away, inside, inside, away, inside]):
        watch.check(float(t), pose, {"c0": away})
    entries = watch.of("robot")
    assert [e.time for e in entries] == [1.0, 4.0]
    assert entries[0].bodies == ("robot", "door") and entries[0].duration_s == 1.0
    assert watch.of("c0") == []
    watch.check(5.0, away, {"c0": inside})
    assert [e.bodies for e in watch.of("c0")] == [("c0", "door")]


def test_lecture_room_loads_with_its_static_parts() -> None:
    d = load_domain(DOMAINS / "lecture_room.yaml")
    assert d.room.outline is not None and len(d.room.outline) == 6
    assert sorted(o.shape for o in d.obstacles) == ["box", "cylinder", "cylinder"]
    assert [k.id for k in d.keep_clear] == ["door"]


@pytest.mark.physics
def test_physics_reports_a_plan_that_enters_a_keep_clear_region(tmp_path: Path) -> None:
    """A plan made without a region, played in the same room with the region across its
    path: the playback names the region, and the plan fails."""
    from tamp_chairs.solve import solve
    from tamp_chairs.verify import verify_plan

    from .conftest import TINY

    (tmp_path / "tiny.yaml").write_text(TINY)
    plan = solve(tmp_path / "tiny.yaml", topview=False).plan
    region = Box2(Pose2(3.3, 3.65, 0.0), 0.4, 2.7)  # y 2.3..5.0, between the chair and the start
    base = [Pose2(*b) for b in plan.trajectory.base]
    outline = load_domain(tmp_path / "tiny.yaml").robot.body().outline
    assert any(boxes_overlap(outline.placed(p), region) for p in base)  # the plan crosses it
    text = TINY + "keep_clear:\n  - {id: aisle, pose: [3.3, 3.65, 0], size: [0.4, 2.7]}\n"
    (tmp_path / "with_region.yaml").write_text(text)
    domain = load_domain(tmp_path / "with_region.yaml")
    v = verify_plan(domain, plan)
    assert not v.success
    entries = [c for c in v.robot_collisions if "aisle" in c.bodies]
    assert entries and entries[0].links == ("base", "keep_clear")


def test_plans_go_round_a_keep_clear_region(tmp_path: Path) -> None:
    """The same region, with a 1 m gap left at the north wall: the robot and the chair go
    round it (no base sample and no held chair pose overlaps it)."""
    from tamp_chairs.solve import solve

    from .conftest import TINY

    text = TINY + "keep_clear:\n  - {id: aisle, pose: [3.3, 3.15, 0], size: [0.4, 1.7]}\n"
    (tmp_path / "with_region.yaml").write_text(text)
    domain = load_domain(tmp_path / "with_region.yaml")
    result = solve(domain, topview=False)
    assert result.success
    region = domain.keep_clear[0].area
    robot = domain.robot.body().outline
    chair = domain.chair_spec.body().outline
    tr = result.plan.trajectory
    assert not any(boxes_overlap(robot.placed(Pose2(*b)), region) for b in tr.base)
    held = [Pose2(*p) for p in tr.held_pose if p is not None]
    assert held and not any(boxes_overlap(chair.placed(p), region) for p in held)


class _Node:
    """A stand-in for a meshcat node that records what is drawn where."""

    def __init__(self, drawn: dict[str, tuple[str, np.ndarray]], path: str) -> None:
        self.drawn, self.path = drawn, path

    def __getitem__(self, key: str) -> _Node:
        return _Node(self.drawn, f"{self.path}/{key}".strip("/"))

    def set_object(self, geometry: object, material: object) -> None:
        self.drawn[self.path] = (type(geometry).__name__, np.eye(4))

    def set_transform(self, m: np.ndarray) -> None:
        self.drawn[self.path] = (self.drawn[self.path][0], m)


def test_plan_html_scene_draws_obstacles_and_keep_clear() -> None:
    from tamp_chairs.viz.room_scene import _draw_static

    d = load_domain(DOMAINS / "lecture_room.yaml")
    drawn: dict[str, tuple[str, np.ndarray]] = {}
    _draw_static(_Node(drawn, ""), d)
    kind, m = drawn["tamp/obstacles/pillar_w"]
    assert kind == "Cylinder" and np.allclose(m[:3, 1], [0, 0, 1])  # meshcat's y axis upright
    assert np.allclose(m[:3, 3], [2.0, 6.6, 1.25])
    assert drawn["tamp/obstacles/cabinet"][0] == "Box"
    kind, m = drawn["tamp/keep_clear/door"]
    assert kind == "Box" and np.allclose(m[:2, 3], [11.45, 1.6])


def test_a_tiny_obstacle_is_read_not_a_crash(tmp_path: Path) -> None:
    text = L_ROOM.replace("size: [0.5, 1.5]", "size: [0.001, 0.001]").replace(
        "size: [1.2, 1.0]", "size: [0.001, 0.001]"
    )
    d = load_domain(_write(tmp_path, text))
    assert d.obstacles[1].size == (0.001, 0.001) and d.keep_clear[0].area.length == 0.001


def test_plan_html_floor_follows_the_outline() -> None:
    from tamp_chairs.viz.room_scene import _floor_tiles

    d = load_domain(DOMAINS / "lecture_room.yaml")
    tiles = _floor_tiles(d)
    area = sum(t.length * t.width for t in tiles)
    assert area == pytest.approx(12 * 9 - 4 * 3, abs=1e-6)  # the L, not its bounding box
    assert len(tiles) <= 4
    assert not any(t.contains(np.array([[10.0, 7.5]]))[0] for t in tiles)  # the missing corner
