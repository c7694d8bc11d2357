"""Pose2 laws, contour sampling and coal collision queries."""

from __future__ import annotations

import itertools
import math

import coal
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tamp_chairs.domain import ChairSpec, TableSpec
from tamp_chairs.geometry import (
    Body,
    Box2,
    CollisionWorld,
    Part,
    Pose2,
    World,
    interpolate_path,
    sample_contour,
    wrap_angle,
)

coord = st.floats(-10, 10, allow_nan=False)
angle = st.floats(-10, 10, allow_nan=False)
poses = st.builds(Pose2, coord, coord, angle)


def close(a: Pose2, b: Pose2, tol: float = 1e-9) -> bool:
    return a.is_close(b, tol_m=tol, tol_rad=tol)


@given(poses, poses, poses)
def test_composition_is_associative(a: Pose2, b: Pose2, c: Pose2) -> None:
    assert close((a @ b) @ c, a @ (b @ c), 1e-7)


@given(poses)
def test_inverse_composes_to_identity(a: Pose2) -> None:
    assert close(a @ a.inverse(), Pose2(), 1e-9)
    assert close(a.inverse() @ a, Pose2(), 1e-9)
    assert close(a.inverse().inverse(), a, 1e-9)


@given(poses, poses)
def test_transform_agrees_with_composition(a: Pose2, b: Pose2) -> None:
    assert np.allclose(a.transform(b.position[None, :])[0], (a @ b).position, atol=1e-9)
    assert close(b.relative_to(a), a.inverse() @ b, 1e-9)


@given(angle)
def test_yaw_is_wrapped(y: float) -> None:
    p = Pose2(0, 0, y)
    assert -math.pi <= p.yaw < math.pi
    assert math.isclose(math.cos(p.yaw), math.cos(y), abs_tol=1e-9)
    assert abs(wrap_angle(y)) <= math.pi


def test_contour_points_are_on_the_outline_and_evenly_spaced() -> None:
    box = Box2(Pose2(1.0, 2.0, 0.3), 1.2, 0.7)
    pts = sample_contour(box, 0.05)
    local = box.pose.inverse().transform(pts)
    on_edge = np.isclose(np.abs(local[:, 0]), 0.6) | np.isclose(np.abs(local[:, 1]), 0.35)
    assert on_edge.all()
    gaps = np.linalg.norm(np.diff(np.vstack([pts, pts[:1]]), axis=0), axis=1)
    assert gaps.max() <= 0.05 + 1e-9
    assert len(pts) == 2 * (24 + 14)


def test_a_5cm_post_on_the_path_is_never_missed() -> None:
    world = CollisionWorld()
    world.add("post", Body.box("post", 0.05, 0.05, 1.0), Pose2(2.0, 0.0, 0.0))
    robot = Body.box("robot", 0.7, 0.45, 1.3)
    for y in np.linspace(-0.24, 0.24, 7):
        hit = world.first_collision(robot, [Pose2(0, y, 0), Pose2(4, y, 0)], resolution=0.02)
        assert hit is not None and hit.obstacles == ("post",)
    assert world.first_collision(robot, [Pose2(0, 0.3, 0), Pose2(4, 0.3, 0)]) is None


def test_the_obstacles_named_follow_every_change_of_the_world() -> None:
    """``collisions`` names every obstacle the body meets (two at once where it stands
    between them, each named once however many of its boxes it meets, a touching one
    included), and follows the obstacles as they are removed, added and moved."""
    world = CollisionWorld()
    table = TableSpec().body("T")
    world.add("T", table, Pose2(0.0, 0.0, 0.0))
    world.add("post", Body.box("post", 0.1, 0.1, 1.0), Pose2(1.0, 0.0, 0.0))
    robot = Body.box("robot", 0.7, 0.45, 1.3)
    between = Pose2(0.7, 0.0, 0.0)  # over the table's edge and the post
    assert world.collisions(robot, between) == ("T", "post")
    assert world.collisions(robot, Pose2(1.0 + 0.05 + 0.35, 0.0, 0.0)) == ("post",)  # touching
    world.remove("post")
    assert world.collisions(robot, between) == ("T",)
    world.add("post", Body.box("post", 0.1, 0.1, 1.0), Pose2(3.0, 0.0, 0.0))
    assert world.collisions(robot, Pose2(3.0, 0.0, 0.5)) == ("post",)
    assert world.collisions(robot, Pose2(2.0, 0.0, 0.0)) == ()


def test_a_chair_seat_slides_under_the_table_top_but_the_robot_does_not() -> None:
    world = CollisionWorld()
    table = TableSpec().body("T")
    world.add("T", table, Pose2())
    chair = ChairSpec().body()
    # chair facing the table, its front 0.25 m under the top, between the legs
    assert not world.in_collision(chair, Pose2(0.35, 0.0, math.pi))
    # the backrest cannot go under the top
    assert world.collisions(chair, Pose2(0.10, 0.0, math.pi)) == ("T",)
    robot = Body.box("robot", 0.7, 0.45, 1.3)
    assert world.in_collision(robot, Pose2(0.65, 0.0, 0.0))
    assert world.clearance(robot, Pose2(1.0, 0.0, 0.0)) > 0.29


def _box_at(part: Part, frame: Pose2) -> coal.CollisionObject:
    """A coal box of ``part`` built from scratch with the body at ``frame``."""
    p = frame @ part.box.pose
    c, s = math.cos(p.yaw), math.sin(p.yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    tf = coal.Transform3s(rot, np.array([p.x, p.y, part.z_center]))
    return coal.CollisionObject(coal.Box(part.box.length, part.box.width, part.height), tf)


def test_moving_body_queries_agree_with_boxes_built_at_the_pose() -> None:
    """The reused, re-placed coal objects of a many-box body answer like boxes built from
    scratch at each pose (rotated parts, offsets, heights), and the bounds check like the
    outline's corners."""
    world = World((0.0, 0.0, 3.0, 3.0))
    world.add("table", TableSpec().body("table"), Pose2(2.0, 1.0, 0.3))
    world.add("chair", ChairSpec().body("chair"), Pose2(0.5, 2.0, -1.0))
    obstacles = [_box_at(q, at) for _, body, at in world.collision.bodies() for q in body.parts]
    held = Body.box("robot", 0.7, 0.45, 1.3).merged(
        ChairSpec().body("held"), Pose2(0.7, 0.0, math.pi / 2)
    )
    arm = Part(Box2(Pose2(0.3, -0.25, 0.7), 0.4, 0.1), 0.8, 1.2)
    body = Body("moving", (*held.parts, arm), held.outline)
    rng = np.random.default_rng(3)
    hits = 0
    for x, y, yaw in rng.uniform([-1.0, -1.0, -4.0], [4.0, 4.0, 4.0], size=(400, 3)):
        pose = Pose2(x, y, yaw)
        expected = any(
            coal.collide(_box_at(part, pose), b, coal.CollisionRequest(), coal.CollisionResult())
            for part in body.parts
            for b in obstacles
        )
        assert world.collision.in_collision(body, pose) == expected, pose
        assert world.collision.path_free(body, [pose], 0.02) == (not expected)
        hits += expected
        corners = body.placed_outline(pose).corners()
        inside = bool((corners >= 0.0).all() and (corners <= 3.0).all())
        assert world.bounds_contain(body, pose) == inside, pose
    assert 0 < hits < 400  # both answers occur


def _every_sample(
    world: CollisionWorld, body: Body, poses: list[Pose2]
) -> tuple[int, Pose2] | None:
    """The first colliding sample, every sample of ``interpolate_path`` checked."""
    if world.in_collision(body, poses[0]):
        return 0, poses[0]
    for i, (a, b) in enumerate(itertools.pairwise(poses)):
        for p in interpolate_path([a, b], body.radius, 0.02)[1:]:
            if world.in_collision(body, p):
                return i, p
    return None


def test_the_first_collision_skipping_by_clearance_is_that_of_every_sample() -> None:
    """Samples that the clearance proves free are skipped; the answer must be the one that
    checking every sample of ``interpolate_path`` gives (same segment, same pose), and a
    grazing pass between two samples stays as undetected as before."""
    world = CollisionWorld()
    table = TableSpec().body("T")
    for k, (x, y, yaw) in enumerate([(2.0, 2.0, 0.3), (4.0, 1.2, 1.2), (3.2, 3.6, 0.0)]):
        world.add(f"T{k}", table, Pose2(x, y, yaw))
    chair = ChairSpec().body("c")
    robot = Body.box("robot", 0.7, 0.45, 1.3)
    rng = np.random.default_rng(7)
    hits = 0
    for trial in range(150):
        body = robot if trial % 2 else chair
        poses = [
            Pose2(rng.uniform(0.0, 6.0), rng.uniform(0.0, 5.0), rng.uniform(-math.pi, math.pi))
            for _ in range(int(rng.integers(2, 5)))
        ]
        expected = _every_sample(world, body, poses)
        got = world.first_collision(body, poses, 0.02)
        assert (got is None) == (expected is None), trial
        if got is not None and expected is not None:
            hits += 1
            assert got.index == expected[0] and got.pose.is_close(expected[1]), trial
    assert 30 < hits < 150  # both free and colliding paths were tried


def test_a_path_free_with_a_margin_keeps_that_far_off_the_obstacles() -> None:
    """``path_free(..., keep=d)``: a motion that passes 1.5 cm from a wall is free, but not
    when it must keep 2 cm off; a negative margin is refused."""
    from tests.conftest import walled_world

    robot = Body.box("robot", 0.72, 0.45, 1.5)
    world = walled_world((6, 4), {"wall": (0.2, 2.0, 3.0, 1.0)})  # x 2.9..3.1, y 0..2
    coll = world.collision
    # the robot's side 1.5 cm above the wall's top (y = 2.0), moving along x across it
    path = [Pose2(2.0, 2.0 + 0.225 + 0.015, 0.0), Pose2(4.0, 2.0 + 0.225 + 0.015, 0.0)]
    assert coll.path_free(robot, path, 0.02)
    assert coll.path_free(robot, path, 0.02, keep=0.01)
    assert not coll.path_free(robot, path, 0.02, keep=0.02)
    with pytest.raises(ValueError, match="keep"):
        coll.path_free(robot, path, 0.02, keep=-0.01)
