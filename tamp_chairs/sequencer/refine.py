"""Refinement of one chair into motions, shared by the sequencers.

For a chair: approach (base to a reachable grasp candidate), grasp (the whole-body QP reach),
transport, optionally a re-grasp where the clearance allows (release, reposition, grasp in the
other mode), transport on, for a one-arm stow a turn of the chair toward the table, the push
into the slot (the base, then the arms and waist), release.  A chair is refined completely, and
its symbolic action sequence checked, before any of it enters a plan, so a failure leaves the
plan and the room as they were.  Candidates and mode sequences are tried in preference order
(backtracking over grasp candidate x mode sequence x stow candidate x turn direction); each
alternative that fails leaves a :class:`~tamp_chairs.sequencer.failures.RefineFailure`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

from tamp_chairs.geometry import Pose2, interpolate_path
from tamp_chairs.motion import Lift, MotionLayer
from tamp_chairs.planning import Budget
from tamp_chairs.posture import Candidate, GraspMode, Selection
from tamp_chairs.sequencer.failures import FailureStatus, RefineFailure, Stage
from tamp_chairs.sequencer.reach import from_stance, nominal, reachable
from tamp_chairs.sequencer.reposition import RepositionSearch
from tamp_chairs.sequencer.steps import Approach, Refinement, Regrasp, Step, Transport
from tamp_chairs.sequencer.stow import StowSearch, fallback_at, qp_figures
from tamp_chairs.sequencer.symbolic import SymbolicState, mode_sequences

__all__ = ["ChairRefiner", "RefineOptions"]

_Carry = tuple[list[Step], Candidate]


@dataclass(frozen=True)
class RefineOptions:
    """How a chair is refined.

    Attributes:
        regrasp: allow re-grasps (release, reposition, grasp in another mode).
        regrasp_clearance: the re-grasp rule's clearance threshold [m] (Sec. IV-B).
        regrasp_spacing: distance between re-grasp points tried along the transport [m].
        max_regrasp_points: how many re-grasp points to try per chair and mode switch.
    """

    regrasp: bool = True
    regrasp_clearance: float = 0.25
    regrasp_spacing: float = 0.30
    max_regrasp_points: int = 6

    def __post_init__(self) -> None:
        if self.regrasp_clearance < 0 or not self.regrasp_spacing > 0:
            raise ValueError("regrasp_clearance must be >= 0 and regrasp_spacing > 0")
        if self.max_regrasp_points < 1:
            raise ValueError("max_regrasp_points must be >= 1")


def _exhausted(
    stage: Stage,
    failures: list[RefineFailure],
    candidate: str | None = None,
    mode: str | None = None,
) -> RefineFailure:
    """``stage`` stopped because the solve's budget ran out, after ``failures``."""
    return RefineFailure.of_all(stage, failures, candidate, mode, FailureStatus.BUDGET_EXHAUSTED)


class ChairRefiner:
    """Refines chairs with a :class:`MotionLayer`."""

    def __init__(self, motion: MotionLayer, options: RefineOptions | None = None) -> None:
        self.motion = motion
        self.options = options or RefineOptions()
        self._stows = StowSearch(motion)
        self._repositions = RepositionSearch(motion, self._refine_direct)

    def refine(self, cid: str, robot: Pose2, budget: Budget) -> Refinement | RefineFailure:
        """All steps for chair ``cid`` from base pose ``robot``, or why it cannot be arranged
        (a :attr:`Stage.CHAIR` failure with one child per grasp candidate tried)."""
        with self.motion.timings.timed("sequencing"):
            return self._refine(cid, robot, budget)

    def _refine(self, cid: str, robot: Pose2, budget: Budget) -> Refinement | RefineFailure:
        """From a grasp stance; where none works, after a pull or side push (with the motion
        options' ``reposition`` and ``extra_stances``).  A chair whose slot no stow candidate
        can ever be taken at (the walls and tables close every one) fails at once."""
        m = self.motion
        blocked = m.posture.stow_blocked(m.room.slot(cid))
        if blocked is not None:
            return RefineFailure.of_selection(Stage.STOW_SELECTION, Selection((), blocked))
        direct = self._refine_direct(cid, robot, budget)
        if not isinstance(direct, RefineFailure) or m.out_of_time or budget.expired():
            return direct
        if not (m.options.reposition and m.options.extra_stances):
            return direct
        moved = self._repositions.refine(cid, robot, budget)
        if isinstance(moved, RefineFailure):
            # the chair's alternatives side by side: its grasps, then the repositions
            flat = direct.stage == Stage.CHAIR and direct.status == FailureStatus.ALL_FAILED
            return RefineFailure.of_all(
                Stage.CHAIR, [*(direct.children if flat else [direct]), moved]
            )
        SymbolicState().run(moved.symbolic())  # raises on an inconsistent sequence
        return moved

    def _refine_direct(self, cid: str, robot: Pose2, budget: Budget) -> Refinement | RefineFailure:
        m = self.motion
        grasps = m.posture.grasp_selection(cid, robot)
        if not grasps.ranked:
            return RefineFailure.of_selection(Stage.GRASP_SELECTION, grasps)
        failures: list[RefineFailure] = []
        for cand, _ in reachable(m, grasps.ranked, budget, failures, nominal(m), Stage.GRASP):
            found = from_stance(m, cid, robot, cand, failures, partial(self._carry_any, grasp=cand))
            if found is None:
                continue
            (steps, stow), approach = found
            first = Approach(
                cand.mode, cand.variant, approach.path, cand.label, fallback_at(approach)
            )
            ref = Refinement(cid, (first, *steps), cand, stow)
            SymbolicState().run(ref.symbolic())  # raises on an inconsistent sequence
            return ref
        if len(failures) < len(grasps.ranked):  # each candidate tried left one failure
            return _exhausted(Stage.CHAIR, failures)
        return RefineFailure.of_all(Stage.CHAIR, failures)

    def _carry_any(self, lift: Lift, grasp: Candidate) -> _Carry | RefineFailure:
        """Try the mode sequences from ``grasp.mode`` in preference order for the lifted chair.
        A chair taken from an extra stance is re-grasped before the stow (into p1..p3 of any
        mode)."""
        label, mode = grasp.label, grasp.mode.value
        seqs = mode_sequences(grasp.mode) if self.options.regrasp else [[grasp.mode]]
        if grasp.variant:
            if not self.options.regrasp:
                why = "an extra stance needs a re-grasp before the stow (regrasp is off)"
                return RefineFailure(
                    Stage.GRASP, FailureStatus.NOT_ALLOWED, label, mode, detail=why
                )
            seqs = [seq if len(seq) > 1 else seq * 2 for seq in seqs]
        failures: list[RefineFailure] = []
        for seq in seqs:
            if self.motion.out_of_time:
                return _exhausted(Stage.GRASP, failures, candidate=label, mode=mode)
            if len(seq) == 1:
                out = self._stows.stow(lift, seq[0], grasp.pose)
            else:
                out = self._carry_with_regrasp(lift, seq[0], seq[1], grasp.pose, grasp.variant)
            if not isinstance(out, RefineFailure):
                return out
            names = " -> ".join(m.value for m in seq)
            failures.append(RefineFailure.of_all(Stage.CARRY, [out], mode=names))
        return RefineFailure.of_all(Stage.GRASP, failures, label, mode)

    def _carry_with_regrasp(
        self, lift: Lift, first: GraspMode, second: GraspMode, base: Pose2, variant: int = 0
    ) -> _Carry | RefineFailure:
        """Carry in ``first`` (from stance ``variant``), re-grasp to ``second`` (nominal stance)
        where the clearance allows, then stow.

        The re-grasp points are tried along the path toward the slot, every
        ``regrasp_spacing``: from the start when switching to two arms (switch as soon as the
        clearance allows, the paper's rule) or from an extra stance, from the end otherwise (as
        late as possible)."""
        m, o, cid = self.motion, self.options, lift.chair
        stows = m.posture.stow_selection(cid, base)
        if not any(c.mode is second for c, _ in stows.ranked):
            return RefineFailure.of_selection(Stage.STOW_SELECTION, stows, second.value)
        regrasp = m.grasps.grasp(second)
        if not regrasp.reachable:
            return RefineFailure.of_qp(Stage.REGRASP, regrasp.joints, mode=second.value)
        held = m.bodies.held(cid, m.grasps.grasp(first, variant))
        toward = m.paths.plan(base, held.base_for(m.room.pre_slot(cid)), held)
        if not toward:
            return RefineFailure.of_motion(Stage.TRANSPORT, toward)
        # the re-grasp points lie along the path, however few vertices the planner gave it
        path = tuple(interpolate_path(toward.path, 0.0, o.regrasp_spacing / 4))
        points = _spaced_indices(path, o.regrasp_spacing)
        if second is not GraspMode.TWO_ARM and not variant:
            points = points[::-1]
        failures: list[RefineFailure] = []
        tried = 0
        for k in points:
            if m.out_of_time:
                return _exhausted(Stage.REGRASP, failures, mode=second.value)
            if tried >= o.max_regrasp_points:
                break
            chair = held.pose(path[k])
            if not m.posture.regrasp_allowed(first, second, chair, o.regrasp_clearance):
                continue
            tried += 1
            new_base = chair @ regrasp.base_in_chair
            with lift.let_go(chair):
                reposition = m.paths.plan(path[k], new_base)
            if not reposition:
                failures.append(RefineFailure.of_motion(Stage.REGRASP, reposition))
                continue
            rest = self._stows.stow(lift, second, new_base)
            if isinstance(rest, RefineFailure):
                failures.append(rest)
                continue
            steps, stow = rest
            qp = None if regrasp.joints is None else qp_figures(regrasp.joints)
            head: list[Step] = [
                Transport(first, variant, path[: k + 1], None, fallback_at(toward)),
                Regrasp(second, first, variant, reposition.path, fallback_at(reposition), qp),
            ]
            return head + steps, stow
        if tried == 0:
            return RefineFailure(Stage.REGRASP, FailureStatus.NO_ROOM, mode=second.value)
        return RefineFailure.of_all(Stage.REGRASP, failures, mode=second.value)


def _spaced_indices(path: tuple[Pose2, ...], spacing: float) -> list[int]:
    """Indices of ``path`` about ``spacing`` [m] apart along it, the start excluded."""
    out, run = [], 0.0
    for i in range(1, len(path)):
        run += path[i - 1].distance(path[i])
        if run >= spacing:
            out.append(i)
            run = 0.0
    return out
