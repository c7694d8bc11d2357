"""The whole-body QP (Eq. 6–11): Jacobians, the QP itself, limits, convergence, failures."""

from __future__ import annotations

import ast
import json
import math
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from tamp_chairs import registry
from tamp_chairs.errors import ConfigError
from tamp_chairs.geometry import Pose2
from tamp_chairs.robot import AeroRobot, GraspMode, load_robot
from tamp_chairs.wholebody import (
    ARMS,
    ARMS_WAIST_LIFT,
    QP_SOLVERS,
    CasadiQP,
    QPOptions,
    StepQP,
    WholeBodyResult,
    WholeBodySolver,
    WholeBodyStatus,
    active_columns,
    dual_arm_jacobian,
    task_error,
)

from .conftest import ROOT

POS_GOAL = 0.5e-3  # [m]
ROT_GOAL = math.radians(0.1)  # [rad]

#: base perturbations (dx [m], dy [m], dyaw [rad]) around the planner's nominal poses
PERTURBATIONS = [
    (0.0, 0.0, 0.0),
    (0.03, 0.03, math.radians(5)),
    (-0.03, -0.03, -math.radians(5)),
    (0.03, -0.03, math.radians(5)),
    (-0.03, 0.03, -math.radians(5)),
    (0.03, 0.0, -math.radians(5)),
    (-0.03, 0.0, math.radians(5)),
    (0.0, 0.03, 0.0),
    (0.0, -0.03, 0.0),
]


@pytest.fixture(scope="module")
def robot() -> AeroRobot:
    return load_robot()


@pytest.fixture(scope="module")
def solver(robot: AeroRobot) -> CasadiQP:
    return CasadiQP(robot=robot)


def _random_q(robot: AeroRobot, rng: np.random.Generator) -> np.ndarray:
    return robot.lower + rng.uniform(0.05, 0.95, robot.nq) * (robot.upper - robot.lower)


def _perturbed(robot: AeroRobot, mode: GraspMode, d: tuple[float, float, float]) -> Pose2:
    b = robot.base_in_chair(mode)
    return Pose2(b.x + d[0], b.y + d[1], b.yaw + d[2])


def test_registered_as_wholebody_plugin() -> None:
    assert registry.get("wholebody", "casadi_qp") is CasadiQP
    assert issubclass(CasadiQP, WholeBodySolver)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_dual_arm_jacobian_matches_finite_differences(robot: AeroRobot, seed: int) -> None:
    """Eq. (10) against central differences of the task error (which moves by -J dq)."""
    rng = np.random.default_rng(seed)
    q = _random_q(robot, rng)
    sides = ("left", "right")
    cols = active_columns(robot, sides, ARMS_WAIST_LIFT)
    jac = dual_arm_jacobian(robot, q, sides, cols)
    targets = robot.hand_poses(q)  # errors are relative to the pose at q
    np.testing.assert_allclose(jac, _finite_difference_jacobian(robot, q, targets, cols), atol=1e-6)


def _finite_difference_jacobian(
    robot: AeroRobot, q: np.ndarray, targets: dict[str, pin.SE3], cols: np.ndarray
) -> np.ndarray:
    """Central differences of the task error over ``cols`` (the error moves by -J dq)."""
    eps = 1e-6
    fd = np.empty((6 * len(targets), len(cols)))
    for k, c in enumerate(cols):
        dq = np.zeros(robot.nq)
        dq[c] = eps
        plus = task_error(robot, q + dq, targets)
        minus = task_error(robot, q - dq, targets)
        fd[:, k] = -(plus - minus) / (2 * eps)
    return fd


@pytest.mark.parametrize(
    ("sides", "groups"),
    [
        (("left", "right"), ARMS_WAIST_LIFT),
        (("left", "right"), ARMS),
        (("right",), ARMS_WAIST_LIFT),
    ],
)
def test_the_qp_solves_with_the_jacobian_and_error_of_the_task(
    robot: AeroRobot, sides: tuple[str, ...], groups: tuple[str, ...]
) -> None:
    """The J and v the QP hands to its solver at q0 (its buffers after one iteration) are the
    dual-arm Jacobian (against finite differences) and the task error, over the active
    columns, for random q0 and targets."""
    rng = np.random.default_rng(17)
    solver = CasadiQP(robot=robot, options=QPOptions(max_iterations=1, stop_at_tolerance=False))
    for _ in range(3):
        q0 = _random_q(robot, rng)
        reach = robot.hand_poses(_random_q(robot, rng))
        targets = {s: reach[s] for s in sides}
        solver.solve(q0, targets, groups)
        cols = active_columns(robot, sides, groups)
        qp = solver.qp(6 * len(sides), len(cols))
        here = robot.hand_poses(q0)  # differences of the error to the poses at q0 are -J dq
        fd = _finite_difference_jacobian(robot, q0, {s: here[s] for s in sides}, cols)
        np.testing.assert_allclose(qp.J, fd, atol=1e-6)
        np.testing.assert_array_equal(qp.J, dual_arm_jacobian(robot, q0, sides, cols))
        np.testing.assert_allclose(qp.v, task_error(robot, q0, targets), atol=1e-12)


def test_dual_arm_jacobian_has_the_block_structure_of_eq10(robot: AeroRobot) -> None:
    q = _random_q(robot, np.random.default_rng(7))
    sides = ("left", "right")
    cols = active_columns(robot, sides, ARMS_WAIST_LIFT)
    jac = dual_arm_jacobian(robot, q, sides, cols)
    pos = {int(c): k for k, c in enumerate(cols)}
    left = [pos[i] for i in robot.groups["left_arm"]]
    right = [pos[i] for i in robot.groups["right_arm"]]
    common = [pos[i] for i in robot.groups["waist"] + robot.groups["lift"]]
    assert np.all(jac[:6, right] == 0) and np.all(jac[6:, left] == 0)
    assert np.linalg.norm(jac[:6, left]) > 0.1 and np.linalg.norm(jac[6:, right]) > 0.1
    # the shared columns move both hands
    assert np.linalg.norm(jac[:6, common]) > 0.1 and np.linalg.norm(jac[6:, common]) > 0.1
    # neck columns never enter, and a one-arm target leaves the other arm out
    assert not set(robot.groups["neck"]) & {int(c) for c in cols}
    one = active_columns(robot, ("right",), ARMS)
    assert list(one) == list(robot.groups["right_arm"])


def test_step_qp_is_the_damped_least_squares_step() -> None:
    """Without active bounds the minimiser of |v - J x|^2 + λ|x|^2 is (JᵀJ + λI)⁻¹ Jᵀ v."""
    rng = np.random.default_rng(3)
    m, n, lam = 12, 14, 1e-4
    qp = StepQP(m, n, lam)
    jac, vel = rng.standard_normal((m, n)), rng.standard_normal(m) * 0.01
    qp.J[:] = jac
    qp.v[:] = vel
    qp.lb[:], qp.ub[:] = -10.0, 10.0
    assert qp.solve()
    exact = np.linalg.solve(jac.T @ jac + lam * np.eye(n), jac.T @ vel)
    np.testing.assert_allclose(qp.x, exact, atol=1e-8)
    # with tight bounds: the answer is feasible and satisfies the KKT conditions
    qp.lb[:], qp.ub[:] = -1e-3, 1e-3
    assert qp.solve()
    x = qp.x.copy()
    assert np.all(x >= -1e-3 - 1e-12) and np.all(x <= 1e-3 + 1e-12)
    grad = 2 * (jac.T @ (jac @ x - vel) + lam * x)
    free = (x > -1e-3 + 1e-9) & (x < 1e-3 - 1e-9)
    np.testing.assert_allclose(grad[free], 0.0, atol=1e-7)
    assert np.all(grad[x <= -1e-3 + 1e-9] >= -1e-7) and np.all(grad[x >= 1e-3 - 1e-9] <= 1e-7)


def _bounded_step(solver: str) -> np.ndarray:
    """The step of one random bounded 6 x 7 QP (the same one every call) by ``solver``."""
    rng = np.random.default_rng(5)
    jac, vel = rng.standard_normal((6, 7)), rng.standard_normal(6) * 0.05
    qp = StepQP(6, 7, 1e-4, solver)
    qp.J[:], qp.v[:] = jac, vel
    qp.lb[:], qp.ub[:] = -0.02, 0.02
    assert qp.solve()
    return qp.x.copy()


@pytest.fixture(scope="module")
def daqp_step() -> np.ndarray:
    return _bounded_step("daqp")


@pytest.mark.parametrize("name", [s for s in (*QP_SOLVERS, "ipopt") if s != "daqp"])
def test_every_selectable_solver_agrees_with_daqp(name: str, daqp_step: np.ndarray) -> None:
    if name == "highs":  # casadi's highs and ortools (routing) cannot share a process
        code = (
            "from tests.test_wholebody import _bounded_step; "
            "print(repr(_bounded_step('highs').tolist()))"
        )
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT
        )
        step = np.array(ast.literal_eval(out.stdout.strip().splitlines()[-1]))
    else:
        step = _bounded_step(name)
    np.testing.assert_allclose(step, daqp_step, atol=1e-5)


def test_options_are_checked(robot: AeroRobot) -> None:
    with pytest.raises(ValueError, match="solver"):
        QPOptions(solver="qrqp")
    with pytest.raises(ValueError, match="damping"):
        QPOptions(damping=0.0)
    with pytest.raises(ValueError, match="max_iterations"):
        QPOptions(max_iterations=0)
    with pytest.raises(ConfigError, match="nope"):
        CasadiQP(robot=robot, options={"nope": 1})
    with pytest.raises(ConfigError, match="daqp"):
        CasadiQP(robot=robot, options={"solver": "unknown"})
    assert CasadiQP(robot=robot, options={"solver": "qpoases"}).options.solver == "qpoases"


@pytest.mark.parametrize("mode", GraspMode)
def test_grasps_converge_from_reset_with_arms_only(
    robot: AeroRobot, solver: CasadiQP, mode: GraspMode
) -> None:
    """Every grasp the planner uses, from the reset posture, arms only (as in the paper), for
    the nominal base pose and +-3 cm / +-5 deg around it."""
    q0 = robot.reset_configuration()
    for d in PERTURBATIONS:
        res = solver.solve(q0, robot.grasp_targets(mode, _perturbed(robot, mode, d)), ARMS)
        assert res, (mode, d, res.message)
        assert res.pos_err_m < POS_GOAL and res.rot_err_rad < ROT_GOAL
        moved = np.flatnonzero(np.any(res.waypoints != q0, axis=0))
        assert set(moved) <= set(robot.joints.group_indices(ARMS))


@pytest.mark.parametrize("mode", ["right", "left"])
def test_every_extra_stance_is_reached_and_clears_the_chair(
    robot: AeroRobot, solver: CasadiQP, mode: str
) -> None:
    """The extra grasp stances of the config: the arms-only QP reaches the same hand targets
    from each, and the base stands clear of the chair."""
    from tamp_chairs.domain import ChairSpec
    from tamp_chairs.geometry import CollisionWorld, Pose2

    stances = robot.extra_stances(mode)
    assert stances
    world = CollisionWorld()
    world.add("chair", ChairSpec().body("chair"), Pose2())
    for stance in stances:
        assert not world.in_collision(robot.envelope_body(), stance), stance
        res = solver.solve(robot.reset_configuration(), robot.grasp_targets(mode, stance), ARMS)
        assert res, (stance, res.message)
        assert res.pos_err_m < POS_GOAL and res.rot_err_rad < ROT_GOAL


@pytest.mark.parametrize("mode", GraspMode)
def test_stow_push_converges_with_arm_waist_and_lift(
    robot: AeroRobot, solver: CasadiQP, mode: GraspMode
) -> None:
    """The targets of a stow's arm push, from the reset posture with arms, waist and lift, for
    the nominal base pose and +-3 cm / +-5 deg around it: the grasp moved forward by the motion
    layer's ``arm_push``, and for one hand the push on the backrest's rear face at the start
    and at the end of that push."""
    from tamp_chairs.motion import MotionOptions

    push = MotionOptions().arm_push
    q0 = robot.reset_configuration()
    for d in PERTURBATIONS:
        base = _perturbed(robot, mode, d)
        targets = [robot.grasp_targets(mode, base, advance=push)]
        if mode.one_arm:
            targets += [robot.push_targets(mode, 0.0, base), robot.push_targets(mode, push, base)]
        for target in targets:
            res = solver.solve(q0, target, ARMS_WAIST_LIFT)
            assert res, (mode, d, res.message)
            assert res.pos_err_m < POS_GOAL and res.rot_err_rad < ROT_GOAL


def test_joint_and_step_limits_hold_over_random_targets(robot: AeroRobot) -> None:
    """Random targets (reachable ones from random configurations, and random poses that may be
    out of reach): no waypoint leaves the limits and no step exceeds velocity x dt."""
    rng = np.random.default_rng(11)
    opts = QPOptions(max_iterations=120)
    solver = CasadiQP(robot=robot, options=opts)
    q0 = robot.reset_configuration()
    step = robot.velocity * opts.dt
    for k in range(24):
        if k % 2 == 0:
            targets = robot.hand_poses(_random_q(robot, rng))
        else:
            targets = {
                s: pin.SE3(
                    pin.rpy.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3)),
                    rng.uniform([-0.2, -0.8, 0.2], [1.0, 0.8, 1.8]),
                )
                for s in ("left", "right")
            }
        if k % 3 == 0:
            targets = {"left": targets["left"]}
        groups = ARMS if k % 4 < 2 else ARMS_WAIST_LIFT
        res = solver.solve(q0, targets, groups)
        assert isinstance(res, WholeBodyResult)
        w = res.waypoints
        assert w.shape == (res.iterations + 1, robot.nq)
        assert np.all(w >= robot.lower) and np.all(w <= robot.upper)
        assert np.all(np.abs(np.diff(w, axis=0)) <= step + 1e-9)
        fixed = [i for i in range(robot.nq) if i not in robot.joints.group_indices(groups)]
        assert np.all(w[:, fixed] == q0[fixed])


def test_unreachable_target_is_a_status_with_its_residual(
    robot: AeroRobot, solver: CasadiQP
) -> None:
    q0 = robot.reset_configuration()
    far = robot.grasp_targets("two_arm", Pose2(-2.0, 0.0, 0.0))
    res = solver.solve(q0, far, ARMS)
    assert not res
    assert res.status is WholeBodyStatus.UNREACHABLE
    assert res.iterations < solver.options.max_iterations  # stopped when progress stalled
    assert res.pos_err_m > 0.5
    assert set(res.errors) == {"left", "right"}
    assert robot.joints.within_limits(res.q)
    assert "position error" in res.message and res.to_dict()["status"] == "unreachable"


def test_iteration_cap_and_invalid_start(robot: AeroRobot) -> None:
    q0 = robot.reset_configuration()
    targets = robot.grasp_targets("two_arm")
    res = CasadiQP(robot=robot, options={"max_iterations": 3}).solve(q0, targets, ARMS)
    assert res.status is WholeBodyStatus.MAX_ITERATIONS and res.iterations == 3
    assert len(res.waypoints) == 4
    bad = q0.copy()
    bad[robot.joints.q_index("l_elbow_joint")] = 1.0
    res = CasadiQP(robot=robot).solve(bad, targets, ARMS)
    assert res.status is WholeBodyStatus.INVALID_START and not res
    with pytest.raises(ConfigError, match="unknown hand"):
        CasadiQP(robot=robot).solve(q0, {"middle": targets["left"]}, ARMS)
    with pytest.raises(ConfigError, match="unknown joint group"):
        CasadiQP(robot=robot).solve(q0, targets, ["tail"])


def test_fixed_length_run_and_reference_agree(robot: AeroRobot) -> None:
    """The benchmark's run: 500 iterations without stopping end at the target, as does the
    ipopt reference on the same problem (fewer iterations here to stay fast)."""
    q0 = robot.reset_configuration()
    targets = robot.grasp_targets("two_arm")
    qp = CasadiQP(robot=robot, options=QPOptions(max_iterations=500, stop_at_tolerance=False))
    res = qp.solve(q0, targets, ARMS)
    assert res.iterations == 500 and res
    assert len(qp.last_iteration_times) == 500
    ref = CasadiQP(robot=robot, options=QPOptions(solver="ipopt", max_iterations=30))
    res_ref = ref.solve(q0, targets, ARMS)
    assert res_ref
    assert np.allclose(res_ref.q, qp.solve(q0, targets, ARMS).q, atol=1e-3)


def test_bench_json_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from tamp_chairs.wholebody import bench

    real = bench.measure
    monkeypatch.setattr(bench, "measure", lambda s, r: real(s, r, iterations=40))
    out = bench.run(json_out=True)
    last = capsys.readouterr().out.strip().splitlines()[-1]
    data = json.loads(last)
    for key in ("us_per_iter", "ref_us_per_iter", "loop500_s", "pos_err_m", "rot_err_rad"):
        assert isinstance(data[key], float)
    assert data["us_per_iter"] == out["us_per_iter"]
    assert out["all_reached"]
