"""The plan as the playback reads it: its trajectory as arrays, interpolated at any time, and
the grasp events (a chair's backrest let touch the grasping links or not, a chair held or let
go) in the order the playback applies them.  No SAPIEN import."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.geometry import Pose2
from tamp_chairs.plan import Plan, active_modes

__all__ = ["GraspEvent", "Inserted", "Timeline", "chair_spans", "grasp_events"]

FloatArray = NDArray[np.float64]

#: the order of events at the same time
_ORDER = {"ignore": 0, "detach": 1, "attach": 2, "restore": 3}


@dataclass
class GraspEvent:
    """A change of the grasp at ``time`` [s]: ``kind`` in (ignore, attach, detach, restore)
    for chair ``chair``; ``mode`` is the grasp mode of an attach (``None``: both hands);
    ``sideways``: the hold that an attach starts pushes the chair sideways (a ``side_push``)."""

    time: float
    kind: str
    chair: str
    mode: str | None
    sideways: bool = False


class Timeline:
    """The plan's trajectory as arrays, interpolated at any time.

    Args:
        plan: the plan.
        joint_names: the simulated joints, in the order of :attr:`joints`' columns.
        reset: their reset positions [rad or m], for the joints the plan does not move.

    Raises:
        ValueError: the plan's trajectory is empty.
    """

    def __init__(self, plan: Plan, joint_names: Sequence[str], reset: FloatArray) -> None:
        tr = plan.trajectory
        if len(tr) == 0:
            raise ValueError("the plan has an empty trajectory")
        self.t = np.asarray(tr.t, dtype=float)
        base = np.asarray(tr.base, dtype=float)
        base[:, 2] = np.unwrap(base[:, 2])
        self.base = base
        if tr.joints is not None and tr.joint_names is not None:
            src = list(tr.joint_names)
            cols = [src.index(n) if n in src else -1 for n in joint_names]
            raw = np.asarray(tr.joints, dtype=float)
            q = np.tile(reset, (len(self.t), 1))
            for j, c in enumerate(cols):
                if c >= 0:
                    q[:, j] = raw[:, c]
            self.joints = q
        else:
            self.joints = np.tile(reset, (len(self.t), 1))
        self.moving_joints = np.any(np.abs(np.diff(self.joints, axis=0)) > 1e-9, axis=1)
        self.held = list(tr.held)
        self.held_pose = list(tr.held_pose)
        self.end = float(self.t[-1])
        self._k = 0
        self.revision = 0  # changed by every splice or offset (what callers cache is stale)

    @property
    def t(self) -> FloatArray:
        """The sample times [s]."""
        return self._t

    @t.setter
    def t(self, value: FloatArray) -> None:
        self._t = np.asarray(value, dtype=float)
        self._times = self._t.tolist()  # the same times as Python floats, for segment()

    def segment(self, t: float) -> tuple[int, float]:
        """The sample ``k`` with ``t[k] <= t < t[k+1]`` and the fraction along it (monotone
        calls only)."""
        times = self._times
        k, n = self._k, len(times)
        while k + 1 < n and times[k + 1] <= t:
            k += 1
        self._k = k
        if k + 1 >= n:
            return n - 1, 0.0
        span = times[k + 1] - times[k]
        return k, 0.0 if span <= 0 else (t - times[k]) / span

    def offset(self, seconds: float) -> None:
        """Every sample ``seconds`` [s] later."""
        self.t = self.t + seconds
        self.end = float(self.t[-1])
        self.revision += 1

    def chair_pose(self, k: int, a: float) -> Pose2 | None:
        """The plan's held-chair pose at sample ``k`` + fraction ``a`` (``None``: not held)."""
        p0 = self.held_pose[k]
        if p0 is None:
            return None
        pose0 = Pose2.from_array(p0)
        if k + 1 < len(self.t) and self.held[k + 1] == self.held[k]:
            p1 = self.held_pose[k + 1]
            if p1 is not None:
                return pose0.interpolate(Pose2.from_array(p1), a)
        return pose0

    def splice(
        self,
        k: int,
        inserted: Inserted,
        resume: int,
        base_after: FloatArray,
    ) -> float:
        """Replace the samples after ``k`` up to ``resume`` by ``inserted`` (a replanned
        motion that starts after sample ``k``), then go on from sample ``resume`` with its
        base poses from ``base_after`` (one row per sample from ``resume`` on), later in time by
        the returned delay [s] (the inserted motion's end minus ``t[resume]``).  Monotone
        :meth:`segment` calls go on from sample ``k``."""
        n = len(inserted.t)
        delay = float(inserted.t[-1] - self.t[resume]) if n else float(self.t[k] - self.t[resume])
        joints = np.tile(self.joints[k], (n, 1))
        self.t = np.concatenate([self.t[: k + 1], inserted.t, self.t[resume:] + delay])
        base = np.concatenate([self.base[: k + 1], inserted.base, base_after])
        base[:, 2] = np.unwrap(base[:, 2])
        self.base = base
        self.joints = np.concatenate([self.joints[: k + 1], joints, self.joints[resume:]])
        self.moving_joints = np.any(np.abs(np.diff(self.joints, axis=0)) > 1e-9, axis=1)
        chair = self.held[k]
        self.held = [*self.held[: k + 1], *([chair] * n), *self.held[resume:]]
        self.held_pose = [*self.held_pose[: k + 1], *inserted.held_pose, *self.held_pose[resume:]]
        self.end = float(self.t[-1])
        self._k = k
        self.revision += 1
        return delay


@dataclass
class Inserted:
    """Samples spliced into a :class:`Timeline`: times ``t`` [s], base poses ``base`` (x, y,
    yaw rows) and the held chair's pose at each (``held_pose``)."""

    t: FloatArray
    base: FloatArray
    held_pose: list[list[float] | None]


def grasp_events(plan: Plan, timeline: Timeline) -> list[GraspEvent]:
    """Grasp changes, in time order: the grasping links stop touching a chair's backrest from
    its first action (the approach, while the robot is still away) to the end of its last
    release; a drive holds it wherever the plan holds it."""
    t = timeline.t
    out: list[GraspEvent] = []
    for s, e, cid in chair_spans(plan, timeline):
        out.append(GraspEvent(s, "ignore", cid, None))
        out.append(GraspEvent(e, "restore", cid, None))
    held = timeline.held
    modes = active_modes(plan)
    pushes: dict[str, list[tuple[int, int]]] = {}
    for a in plan.actions:
        if a.type == "side_push":
            pushes.setdefault(a.chair, []).append((a.start, a.end))
    for k in range(len(held)):
        prev = held[k - 1] if k > 0 else None
        if held[k] != prev:
            if prev is not None:
                out.append(GraspEvent(float(t[k]), "detach", prev, None))
            chair = held[k]
            if chair is not None:
                sideways = False
                if chair in pushes:  # the hold's end, only for a chair that is pushed sideways
                    end = next((j for j in range(k, len(held)) if held[j] != chair), len(held))
                    sideways = any(s < end and e > k for s, e in pushes[chair])
                out.append(GraspEvent(float(t[k]), "attach", str(chair), modes[k], sideways))
    out.sort(key=lambda e: (e.time, _ORDER[e.kind]))
    return out


def chair_spans(plan: Plan, timeline: Timeline) -> list[tuple[float, float, str]]:
    """(start [s], end [s], chair) of each chair's handling: its first to its last action."""
    spans: dict[str, list[float]] = {}
    for a in plan.actions:
        s, e = float(timeline.t[a.start]), float(timeline.t[a.end])
        span = spans.setdefault(a.chair, [s, e])
        span[0], span[1] = min(span[0], s), max(span[1], e)
    return [(s, e, c) for c, (s, e) in spans.items()]
