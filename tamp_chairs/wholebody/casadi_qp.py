"""The whole-body QP of the paper (Eq. 6–11), solved with CasADi: plugin ``casadi_qp``.

Each iteration linearises the hands' pose errors at the current configuration and solves

    min_Δq  |v − J Δq|² + λ|Δq|²                                   (Eq. 8–9, damped)
    s.t.    q̲ ≤ q + Δq ≤ q̄                                          (Eq. 11)
            |Δq_i| ≤ q̇̄_i dt                                         (per-step velocity limit)

with ``J`` the dual-arm Jacobian of Eq. (10) and ``v`` the error twist (``gain`` times the pose
error), both from :mod:`tamp_chairs.wholebody.kinematics` (:func:`dual_arm_jacobian`,
:func:`pose_error`).  In the form of Eq. (6–7) this is ``½ xᵀQx + cᵀx`` with ``Q = 2(JᵀJ + λI)`` and
``c = −2Jᵀv``; the constraints are all bounds on ``x = Δq``.  The damping ``λ`` is a deviation
from the paper: without it ``JᵀJ`` is singular (12 rows, up to 18 columns) and the QP has no
unique solution.

The QP is built once per problem shape with ``J`` and ``v`` as parameters and called through
CasADi's numpy buffer interface, so an iteration does no ``DM`` conversion.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from tamp_chairs.ranges import Checked, at_least, one_of, positive, within
from tamp_chairs.registry import register
from tamp_chairs.robot import AeroRobot
from tamp_chairs.wholebody.base import (
    WholeBodyProblem,
    WholeBodyResult,
    WholeBodySolver,
    WholeBodyStatus,
)
from tamp_chairs.wholebody.kinematics import (
    active_columns,
    dual_arm_jacobian,
    hand_errors,
    pose_error,
)

__all__ = ["QP_SOLVERS", "REFERENCE_SOLVERS", "CasadiQP", "QPOptions", "StepQP"]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: CasADi QP solvers (``qpsol`` plugins) that solve this QP correctly.  ``qrqp`` is left out:
#: it returns wrong answers on it while reporting success.
QP_SOLVERS: tuple[str, ...] = ("daqp", "qpoases", "proxqp", "osqp", "highs")
#: general NLP solvers (``nlpsol``) accepted as a slow reference
REFERENCE_SOLVERS: tuple[str, ...] = ("ipopt",)

_QUIET: dict[str, dict[str, Any]] = {
    # daqp's default primal tolerance lets bounds be violated by ~1e-5 on these problems
    "daqp": {"daqp": {"primal_tol": 1e-10}},
    "qpoases": {"printLevel": "none"},
    "proxqp": {"proxqp": {"eps_abs": 1e-9}},
    "osqp": {"osqp": {"verbose": False, "eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 10000}},
    "highs": {"highs": {"output_flag": False}},
}


@dataclass(frozen=True)
class QPOptions(Checked):
    """Options of :class:`CasadiQP`.

    Attributes:
        solver: the CasADi solver (one of :data:`QP_SOLVERS`, or ``ipopt`` as a reference).
        damping: λ of the damping term λ|Δq|² [-]; must be positive.
        max_iterations: the iteration cap (the paper: 500).
        pos_tolerance: success when every hand's position error is below this [m].
        rot_tolerance: ... and its rotation error below this [rad].
        gain: the fraction of the pose error asked for per step, in (0, 1].
        dt: the time of one step [s]; a joint moves at most its velocity limit times ``dt``
            per step.
        stall_iterations: the window over which progress is judged [iterations].
        stall_improvement: ``UNREACHABLE`` when the error fell by less than this fraction over
            the window.
        stop_at_tolerance: stop at success; ``False`` always runs ``max_iterations`` (the
            benchmark's fixed-length run; stall detection is then off too).
    """

    solver: str = one_of(QP_SOLVERS + REFERENCE_SOLVERS, "daqp")
    damping: float = positive(1e-4)
    max_iterations: int = at_least(1, 500)
    pos_tolerance: float = positive(1e-4)
    rot_tolerance: float = positive(1e-3)
    gain: float = within(0.0, 1.0, 1.0, lo_open=True)
    dt: float = positive(0.1)
    stall_iterations: int = at_least(1, 40)
    stall_improvement: float = within(0.0, 1.0, 0.01, hi_open=True)
    stop_at_tolerance: bool = True


class StepQP:
    """One QP of Eq. (6–9, 11) with ``m`` task rows and ``n`` joints, built once.

    Fill :attr:`J` ``(m, n)``, :attr:`v` ``(m,)``, :attr:`lb` and :attr:`ub` ``(n,)`` in place,
    call :meth:`solve`, read :attr:`x` ``(n,)``.  The arrays are the solver's own input and
    output buffers (``J`` is a column-major view into the parameter vector).
    """

    def __init__(self, m: int, n: int, damping: float, solver: str = "daqp") -> None:
        self.m, self.n, self.solver = m, n, solver
        x = ca.SX.sym("dq", n)
        jac = ca.SX.sym("J", m, n)
        vel = ca.SX.sym("v", m)
        cost = ca.sumsqr(vel - ca.mtimes(jac, x)) + damping * ca.sumsqr(x)
        problem = {"x": x, "p": ca.vertcat(ca.vec(jac), vel), "f": cost}
        # error_on_fail: a failed solve raises, so that success costs nothing to check
        opts: dict[str, Any] = {"print_time": False, "error_on_fail": True}
        if solver in REFERENCE_SOLVERS:
            opts |= {"ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-12}
            self.function = ca.nlpsol("wholebody_ref", solver, problem, opts)
        else:
            opts |= _QUIET.get(solver, {})
            self.function = ca.qpsol("wholebody_qp", solver, problem, opts)
        self.p = np.zeros(m * n + m)
        self.J: FloatArray = self.p[: m * n].reshape(n, m).T  # column-major view: vec(J)
        self.v: FloatArray = self.p[m * n :]
        self.lb = np.zeros(n)
        self.ub = np.zeros(n)
        self.x = np.zeros(n)
        self.error = ""
        # casadi's stubs describe set_arg(i, buffer, size); the binding takes (i, memoryview)
        buffer: Any
        buffer, self._trigger = self.function.buffer()
        self._buffer = buffer
        f = self.function
        buffer.set_arg(f.index_in("p"), self.p.data)
        buffer.set_arg(f.index_in("lbx"), self.lb.data)
        buffer.set_arg(f.index_in("ubx"), self.ub.data)
        buffer.set_res(f.index_out("x"), self.x.data)

    def solve(self) -> bool:
        """Solve with the current buffers; whether the solver reports success (on failure
        the reason is in :attr:`error`)."""
        try:
            self._trigger()
        except RuntimeError as exc:
            self.error = str(exc).splitlines()[0]
            return False
        return True


@register("wholebody")
class CasadiQP(WholeBodySolver[QPOptions]):
    """The paper's whole-body QP (Eq. 6–11) iterated to hand pose targets, solved by CasADi.

    Args:
        options: a :class:`QPOptions`, a mapping of its fields, or ``None`` for the defaults.
        robot: the robot model.

    Attributes:
        last_iteration_times: wall time [s] of each iteration (Jacobian, bounds and QP solve)
            of the last solve (diagnostics for the benchmark).
    """

    name: ClassVar[str] = "casadi_qp"

    def __init__(
        self, options: QPOptions | Mapping[str, Any] | None = None, *, robot: AeroRobot
    ) -> None:
        super().__init__(options, robot=robot)
        self._qps: dict[tuple[int, int], StepQP] = {}
        self.last_iteration_times: FloatArray = np.zeros(0)

    def qp(self, m: int, n: int) -> StepQP:
        """The QP of shape ``(m, n)``, built on first use and kept."""
        key = (m, n)
        if key not in self._qps:
            t = time.perf_counter()
            self._qps[key] = StepQP(m, n, self.options.damping, self.options.solver)
            log.debug(
                "built %s QP %dx%d in %.1f ms",
                self.options.solver,
                m,
                n,
                1e3 * (time.perf_counter() - t),
            )
        return self._qps[key]

    def reach(self, problem: WholeBodyProblem) -> WholeBodyResult:
        """Iterate the QP from ``problem.q0`` until the grasp frames reach the targets (see
        :meth:`WholeBodySolver.solve`)."""
        robot, opts = self.robot, self.options
        answers = _Answers(robot, opts, problem)
        q, targets, sides = problem.q0.copy(), problem.targets, problem.sides
        data = robot.data
        if not (np.all(np.isfinite(q)) and robot.joints.within_limits(q)):
            message = "q0 is outside the joint limits or not finite"
            return answers.result(WholeBodyStatus.INVALID_START, q[None, :], 0, message)
        cols = active_columns(robot, sides, problem.groups)
        waypoints = np.empty((opts.max_iterations + 1, robot.nq))
        waypoints[0] = q
        if cols.size == 0:
            return answers.judged(waypoints[:1], 0, stalled=True)
        m, n = 6 * len(sides), int(cols.size)
        qp = self.qp(m, n)
        step = robot.velocity[cols] * opts.dt
        lo, hi = robot.lower[cols], robot.upper[cols]
        goals = [(robot.hand_frame(s), targets[s]) for s in sides]
        qa = q[cols].copy()
        gain, tol_p, tol_r = opts.gain, opts.pos_tolerance, opts.rot_tolerance
        stop = opts.stop_at_tolerance
        window, keep = opts.stall_iterations, 1.0 - opts.stall_improvement
        history = np.empty(opts.max_iterations + 1)
        times = np.empty(opts.max_iterations)
        J, v = qp.J, qp.v
        status: WholeBodyStatus | None = None
        it = 0
        perf = time.perf_counter
        for it in range(opts.max_iterations):
            t_it = perf()
            # Eq. (10): the dual-arm Jacobian over the active columns, written into the QP's
            # buffer; it leaves data at q, where each hand's error twist v is read.
            dual_arm_jacobian(robot, q, sides, cols, out=J)
            worst_p = worst_r = 0.0
            for i, (fid, goal) in enumerate(goals):
                r0 = 6 * i
                pose_error(data.oMf[fid], goal, out=v[r0 : r0 + 6])
                e_p, e_r = v[r0 : r0 + 3], v[r0 + 3 : r0 + 6]
                worst_p = max(worst_p, math.sqrt(e_p @ e_p))
                worst_r = max(worst_r, math.sqrt(e_r @ e_r))
            if stop:
                if worst_p <= tol_p and worst_r <= tol_r:
                    status = WholeBodyStatus.SUCCESS
                    break
                history[it] = worst_p + worst_r * 0.1  # [m]: 1 rad weighs as 0.1 m
                if it >= window and history[it] > keep * history[it - window]:
                    status = WholeBodyStatus.UNREACHABLE
                    break
            if gain != 1.0:
                v *= gain
            # Eq. (11) and the per-step velocity limits, as bounds on Δq.
            np.maximum(lo - qa, -step, out=qp.lb)
            np.minimum(hi - qa, step, out=qp.ub)
            if not qp.solve():
                status = WholeBodyStatus.SOLVER_FAILED
                break
            # the bounds hold up to the solver's tolerance; clip to make them exact
            qa += np.clip(qp.x, qp.lb, qp.ub)
            np.clip(qa, lo, hi, out=qa)
            q[cols] = qa
            waypoints[it + 1] = q
            times[it] = perf() - t_it
        else:
            it = opts.max_iterations
        self.last_iteration_times = times[:it].copy()
        done = waypoints[: it + 1]
        if status is WholeBodyStatus.SOLVER_FAILED:
            message = f"{opts.solver} failed at iteration {it} ({qp.error})"
            return answers.result(status, done, it, message)
        return answers.judged(done, it, stalled=status is WholeBodyStatus.UNREACHABLE)


class _Answers:
    """The results of one solve, made from its problem and its start time."""

    def __init__(self, robot: AeroRobot, opts: QPOptions, problem: WholeBodyProblem) -> None:
        self.t_start = time.perf_counter()
        self.robot, self.opts, self.problem = robot, opts, problem

    def judged(
        self, waypoints: FloatArray, iterations: int, stalled: bool = False
    ) -> WholeBodyResult:
        """The result where the iteration ended by itself: success if every hand is within the
        tolerances at the last waypoint, else unreachable (``stalled``) or out of iterations."""
        errors = self._errors(waypoints[-1])
        o = self.opts
        ok = all(p <= o.pos_tolerance and r <= o.rot_tolerance for p, r in errors.values())
        if ok:
            status, message = WholeBodyStatus.SUCCESS, "reached"
        elif stalled:
            status, message = WholeBodyStatus.UNREACHABLE, "the error stopped going down"
        else:
            status = WholeBodyStatus.MAX_ITERATIONS
            message = f"not reached in {iterations} iterations"
        return self.result(status, waypoints, iterations, message, errors)

    def result(
        self,
        status: WholeBodyStatus,
        waypoints: FloatArray,
        iterations: int,
        message: str,
        errors: dict[str, tuple[float, float]] | None = None,
    ) -> WholeBodyResult:
        """The result: ``waypoints`` (copied), the hands' errors at the last one (``errors``
        where already known) and ``message`` with the largest errors."""
        errs = self._errors(waypoints[-1]) if errors is None else errors
        pos = max(p for p, _ in errs.values())
        rot = max(r for _, r in errs.values())
        result = WholeBodyResult(
            status=status,
            waypoints=np.array(waypoints, copy=True),
            pos_err_m=pos,
            rot_err_rad=rot,
            iterations=iterations,
            time_s=time.perf_counter() - self.t_start,
            errors=errs,
            message=f"{message}: position error {pos * 1e3:.3f} mm, "
            f"rotation error {math.degrees(rot):.3f} deg",
        )
        log.debug("casadi_qp %s after %d iterations: %s", status.value, iterations, result.message)
        return result

    def _errors(self, q: FloatArray) -> dict[str, tuple[float, float]]:
        return hand_errors(self.robot, q, self.problem.targets, self.problem.sides)
