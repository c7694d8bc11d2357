"""A plan resampled for animation: uniform frames, and keyframe tracks with the redundant keys
removed.

Viewers play an animation as keyframe tracks (three.js ``AnimationClip``): per animated node a
list of key times and values, interpolated linearly (slerp for quaternions) in between.  This
module turns a :class:`~tamp_chairs.plan.Plan` into such tracks without knowing the viewer:

* :func:`sample_plan` resamples the trajectory at a fixed frame rate (real time: frame ``k`` is
  at ``k / fps`` seconds): base pose, joints, every chair's pose and the active grasp mode;
* :func:`reduce_keys` drops every key that linear interpolation between the kept keys
  reproduces, so a chair that stands still for minutes costs two keys, not thousands.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.plan import Plan, active_modes
from tamp_chairs.robot.modes import GraspMode

__all__ = [
    "PlanFrames",
    "mode_code",
    "reduce_keys",
    "sample_plan",
    "yaw_quaternions",
]

FloatArray = NDArray[np.float64]

_CODES: dict[str | None, int] = {m.value: k + 1 for k, m in enumerate(GraspMode)}


def mode_code(mode: GraspMode | str | None) -> int:
    """The code of a grasp mode in :attr:`PlanFrames.mode`: 1, 2, 3 for the modes in the order
    of :class:`~tamp_chairs.robot.modes.GraspMode`, 0 for ``None`` (no grasp) or a name that is
    not a mode."""
    return _CODES.get(mode.value if isinstance(mode, GraspMode) else mode, 0)


@dataclass(frozen=True)
class PlanFrames:
    """A plan sampled at ``fps`` frames per second of plan time.

    Attributes:
        fps: frame rate [1/s]; frame ``k`` is at time ``k / fps`` [s].
        times: frame times ``(F,)`` [s], the last one the end of the plan.
        base: base pose per frame ``(F, 3)``: x [m], y [m], yaw [rad] (unwrapped: continuous).
        joints: joint positions per frame ``(F, J)`` [rad or m], or ``None`` when the plan has
            no joint trajectory.
        chairs: chair id -> pose per frame ``(F, 3)`` (x [m], y [m], unwrapped yaw [rad]).
        mode: grasp mode code per frame ``(F,)`` (:func:`mode_code`: 0 none, 1, 2, 3 the modes
            in the order of :class:`~tamp_chairs.robot.modes.GraspMode`).
        held: the held chair per frame (``None``: hands free).
    """

    fps: float
    times: FloatArray
    base: FloatArray
    joints: FloatArray | None
    chairs: dict[str, FloatArray]
    mode: NDArray[np.int64]
    held: list[str | None]

    @property
    def duration(self) -> float:
        """Length of the plan [s]."""
        return float(self.times[-1])

    def __len__(self) -> int:
        return len(self.times)


def _interp_columns(t: FloatArray, tp: FloatArray, values: FloatArray) -> FloatArray:
    """Linear interpolation of each column of ``values (N, D)`` sampled at ``tp`` to ``t``."""
    return np.stack([np.interp(t, tp, values[:, j]) for j in range(values.shape[1])], axis=1)


def sample_plan(plan: Plan, fps: float) -> PlanFrames:
    """Resample ``plan`` at ``fps`` frames per second [1/s] (real time).

    Between two trajectory samples the base, the joints and the chairs move linearly (yaw
    unwrapped); the grasp mode and the held chair are those of the last sample at or before
    the frame.

    Raises:
        ValueError: ``fps`` not positive, or an empty trajectory.
    """
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be positive, got {fps}")
    tr = plan.trajectory
    n = len(tr)
    if n == 0:
        raise ValueError("the plan has an empty trajectory")
    tp = np.asarray(tr.t, dtype=float)
    if np.any(np.diff(tp) < 0):
        raise ValueError("trajectory times must not decrease")
    duration = float(tp[-1] - tp[0])
    count = max(math.floor(duration * fps + 1e-9) + 1, 1)
    times = tp[0] + np.arange(count) / fps
    if times[-1] < tp[-1] - 1e-9:
        times = np.append(times, tp[-1])

    base = np.asarray(tr.base, dtype=float).reshape(n, 3).copy()
    base[:, 2] = np.unwrap(base[:, 2])
    joints = None
    if tr.joints is not None and len(tr.joints) == n:
        joints = _interp_columns(times, tp, np.asarray(tr.joints, dtype=float).reshape(n, -1))

    # every chair's pose at every sample, carried forward from its last held pose
    chairs: dict[str, FloatArray] = {}
    current = {cid: np.asarray(p, dtype=float) for cid, p in plan.initial_chairs.items()}
    per_sample = {cid: np.empty((n, 3)) for cid in current}
    for i, (held, pose) in enumerate(zip(tr.held, tr.held_pose, strict=True)):
        if held is not None and pose is not None:
            current[held] = np.asarray(pose, dtype=float)
        for cid, arr in per_sample.items():
            arr[i] = current[cid]
    for cid, arr in per_sample.items():
        arr[:, 2] = np.unwrap(arr[:, 2])
        chairs[cid] = _interp_columns(times, tp, arr)

    idx = np.clip(np.searchsorted(tp, times + 1e-9, side="right") - 1, 0, n - 1)
    modes = active_modes(plan)
    mode = np.array([mode_code(modes[i]) for i in idx], dtype=np.int64)
    held_at = [tr.held[i] for i in idx]
    return PlanFrames(
        fps=float(fps),
        times=times,
        base=_interp_columns(times, tp, base),
        joints=joints,
        chairs=chairs,
        mode=mode,
        held=held_at,
    )


def reduce_keys(values: NDArray[np.floating], tol: float = 1e-5) -> NDArray[np.int64]:
    """The key indices to keep from ``values (F, D)`` sampled on uniform frames.

    A key is dropped when it lies, within ``tol`` in every component, on the straight line
    between the previous kept key and the next key; it is kept otherwise, as are the first and
    last.  Linear interpolation between the kept keys then reproduces every dropped key within
    ``tol``, so a constant stretch costs two keys and a uniform motion two more.

    Returns:
        Increasing indices into ``values``, starting at 0 and ending at ``F - 1``.
    """
    v = np.asarray(values, dtype=float)
    if v.ndim == 1:
        v = v[:, None]
    f = len(v)
    if f <= 2:
        return np.arange(f, dtype=np.int64)
    # quick pass: where the second difference vanishes, the key lies on its neighbours' line
    second = np.abs(v[:-2] - 2.0 * v[1:-1] + v[2:]).max(axis=1)
    candidates = np.flatnonzero(second > tol) + 1
    keep = [0]
    # exact pass: extend each segment from the last kept key as long as every skipped key lies
    # within tol of the chord (runs of small second differences can still drift); a run whose
    # second differences all vanish to rounding is a straight line and needs no check
    exact = second <= 1e-12
    breaks = np.zeros(f, dtype=bool)
    breaks[candidates] = True
    anchor = 0
    straight = True
    for i in range(1, f - 1):
        if breaks[i]:
            keep.append(i)
            anchor, straight = i, True
            continue
        straight = straight and bool(exact[i - 1])
        if straight:
            continue
        nxt = i + 1
        span = np.arange(anchor + 1, nxt)
        w = ((span - anchor) / (nxt - anchor))[:, None]
        chord = (1.0 - w) * v[anchor] + w * v[nxt]
        if np.abs(chord - v[span]).max() > tol:
            keep.append(i)
            anchor, straight = i, True
    keep.append(f - 1)
    return np.asarray(keep, dtype=np.int64)


def yaw_quaternions(yaw: FloatArray) -> FloatArray:
    """Quaternions ``(F, 4)`` in three.js order (x, y, z, w) of rotations by ``yaw`` [rad]
    about z; continuous along the frames when ``yaw`` is unwrapped."""
    half = 0.5 * np.asarray(yaw, dtype=float)
    zeros = np.zeros_like(half)
    return np.stack([zeros, zeros, np.sin(half), np.cos(half)], axis=1)
