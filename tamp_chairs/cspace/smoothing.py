"""Smoothing of lattice paths on a configuration-space map: straight shortcuts between path
states that the map (or, off the map near the path's ends, an exact check) proves free, and
corners rounded by Bezier turns where the rounded turn stays free."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.cspace.fields import search_bytes
from tamp_chairs.cspace.map import CSpaceMap
from tamp_chairs.geometry import Pose2, wrap_angle

__all__ = ["polyline_free", "round_corners", "segment_free", "shortcut"]


def segment_free(cmap: CSpaceMap, a: Pose2, b: Pose2) -> bool:
    """Whether the straight motion from ``a`` to ``b`` (heading the short way) stays in free
    states of ``cmap``, sampled every third of a cell and of a heading bin."""
    return polyline_free(cmap, [a, b])


def polyline_free(cmap: CSpaceMap, poses: list[Pose2]) -> bool:
    """Whether the straight motions between successive ``poses`` all stay in free states of
    ``cmap`` (each sampled as :func:`segment_free` samples it, all in one pass)."""
    return _points_free(cmap, [(p.x, p.y, p.yaw) for p in poses])


def _points_free(cmap: CSpaceMap, points: list[tuple[float, float, float]]) -> bool:
    """:func:`polyline_free` of the poses ``(x, y, yaw)`` ([m], [m], [rad])."""
    rows = _rows(cmap, points)
    if len(rows) == 1 and rows[0][6] <= _LOOP_SAMPLES:
        return _short_segment_free(cmap, *rows[0])
    states = _samples(cmap, rows)
    return states is not None and bool(cmap.free[states].all())


def _free_by_parts(
    cmap: CSpaceMap, a: Pose2, b: Pose2, exact: Callable[[Pose2, Pose2], bool]
) -> bool:
    """Whether the straight motion from ``a`` to ``b`` is free: its samples (as
    :func:`segment_free` takes them) in free states of ``cmap`` are (the map is conservative),
    and each stretch of the others, from the last free sample before it to the first one
    after, passes ``exact`` (a coal check of that part of the motion alone)."""
    rows = _rows(cmap, [(a.x, a.y, a.yaw), (b.x, b.y, b.yaw)])
    states = _samples(cmap, rows)
    if states is None:  # (off the lattice: coal for all of it)
        return exact(a, b)
    blocked = np.flatnonzero(~cmap.free[states])
    if not len(blocked):
        return True
    n = rows[0][6]
    gaps = np.flatnonzero(np.diff(blocked) > 1)
    firsts = np.concatenate([blocked[:1], blocked[gaps + 1]]).tolist()
    lasts = np.concatenate([blocked[gaps], blocked[-1:]]).tolist()
    for i0, i1 in zip(firsts, lasts, strict=True):
        t0, t1 = max(i0 - 1, 0) / n, min(i1 + 1, n) / n
        if not exact(a.interpolate(b, t0), a.interpolate(b, t1)):
            return False
    return True


_Row = tuple[float, float, float, float, float, float, int]


def _rows(cmap: CSpaceMap, points: list[tuple[float, float, float]]) -> list[_Row]:
    """Per straight motion between successive ``points``: its start, its change (the heading
    the short way) and how many steps sample it (a third of a cell or a heading bin each)."""
    lat = cmap.lattice
    rows: list[_Row] = []
    for (ax, ay, ayaw), (bx, by, byaw) in itertools.pairwise(points):
        dyaw = math.remainder(byaw - ayaw, 2 * math.pi)  # the short way
        n = max(
            1,
            math.ceil(math.hypot(ax - bx, ay - by) / (lat.cell / 3)),
            math.ceil(abs(dyaw) / (lat.dtheta / 3)),
        )
        rows.append((ax, ay, ayaw, bx - ax, by - ay, dyaw, n))
    return rows


def _samples(
    cmap: CSpaceMap, rows: list[_Row]
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]] | None:
    """The states ``(k, iy, ix)`` of the samples of the motions ``rows``, or ``None`` when
    one lies off the lattice."""
    lat = cmap.lattice
    if len(rows) == 1:  # (the common case, without the batching's overhead)
        x, y, yaw, dx, dy, dyaw, n = rows[0]
        s = np.arange(n + 1.0) * (1.0 / n)  # = np.linspace(0, 1, n + 1)
        s[-1] = 1.0
    else:
        table = np.array(rows)
        steps = table[:, 6].astype(np.intp)
        seg = np.repeat(np.arange(len(rows)), steps + 1)
        ends = np.cumsum(steps + 1)
        s = (np.arange(ends[-1]) - np.repeat(ends - steps - 1, steps + 1)) * (1.0 / steps)[seg]
        s[ends - 1] = 1.0
        x, y, yaw, dx, dy, dyaw = (table[seg, i] for i in range(6))
    ix = np.floor((x + s * dx - lat.x0) / lat.cell).astype(np.intp)
    iy = np.floor((y + s * dy - lat.y0) / lat.cell).astype(np.intp)
    if ix.min() < 0 or iy.min() < 0 or ix.max() >= lat.nx or iy.max() >= lat.ny:
        return None
    k = np.rint((yaw + s * dyaw) / lat.dtheta).astype(np.intp) % lat.headings
    return k, iy, ix


#: A segment of at most this many samples is checked sample by sample (with numpy's overhead
#: per call, the arrays only pay for longer ones).
_LOOP_SAMPLES = 64


def _short_segment_free(
    cmap: CSpaceMap, x: float, y: float, yaw: float, dx: float, dy: float, dyaw: float, n: int
) -> bool:
    """:func:`polyline_free` of one segment from ``(x, y, yaw)`` by ``(dx, dy, dyaw)`` in ``n``
    steps, sample by sample on the map's byte copy (the same samples, the same answer)."""
    lat = cmap.lattice
    free = search_bytes(cmap)
    x0, y0, cell, dth = lat.x0, lat.y0, lat.cell, lat.dtheta
    nx, ny, n_k = lat.nx, lat.ny, lat.headings
    inv = 1.0 / n
    for i in range(n + 1):
        s = 1.0 if i == n else i * inv
        ix = math.floor((x + s * dx - x0) / cell)
        iy = math.floor((y + s * dy - y0) / cell)
        if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
            return False
        k = round((yaw + s * dyaw) / dth) % n_k
        if not free[(k * ny + iy) * nx + ix]:
            return False
    return True


def shortcut(
    cmap: CSpaceMap,
    path: list[Pose2],
    exact: Callable[[Pose2, Pose2], bool] | None = None,
    near: float = 0.3,
    coal: Callable[[Pose2, Pose2], bool] | None = None,
) -> list[Pose2]:
    """``path`` with every stretch that a straight free motion can replace replaced: from each
    kept pose, the farthest later pose reachable straight (found by doubling, then bisection).

    A motion is free when it stays in free states of the map, or, for one that starts at the
    first pose or ends at the last (which may lie off the conservative map, close to an
    obstacle), when its first (last) ``near`` [m] pass ``exact(a, b)`` (a coal check) and the
    rest stays in free states; or, given ``coal`` (an exact check that keeps a margin off the
    obstacles), when every stretch of it off the free states passes ``coal`` (the map's
    margins close some straight ways past obstacles)."""
    if len(path) <= 2:
        return list(path)
    last = len(path) - 1

    def free(i: int, j: int) -> bool:
        a, b = path[i], path[j]
        if segment_free(cmap, a, b):
            return True
        if coal is not None and _free_by_parts(cmap, a, b, coal):
            return True
        if exact is None or not (i == 0 or j == last):
            return False
        # off the map near the path's end only: coal for that stretch, the map for the rest
        # (the map first: it is the cheaper check, and most candidates fail there)
        length = a.distance(b)
        if length <= near:
            return exact(a, b)
        if i == 0 and j == last:
            m0, m1 = a.interpolate(b, near / length), a.interpolate(b, 1 - near / length)
            return segment_free(cmap, m0, m1) and exact(a, m0) and exact(m1, b)
        if i == 0:
            m = a.interpolate(b, near / length)
            return segment_free(cmap, m, b) and exact(a, m)
        m = a.interpolate(b, 1 - near / length)
        return segment_free(cmap, a, m) and exact(m, b)

    out = [path[0]]
    i = 0
    while i < last:
        good, step, bad = i + 1, 1, None
        while True:
            j = min(good + step, last)
            if j == good:
                break
            if free(i, j):
                good, step = j, step * 2
            else:
                bad = j
                break
        while bad is not None and bad - good > 1:
            mid = (good + bad) // 2
            if free(i, mid):
                good = mid
            else:
                bad = mid
        out.append(path[good])
        i = good
    return out


def round_corners(
    cmap: CSpaceMap,
    path: list[Pose2],
    radius: float = 0.30,
    turn_step: float = math.radians(10.0),
    exact: Callable[[Pose2, Pose2], bool] | None = None,
    coal: Callable[[Pose2, Pose2], bool] | None = None,
    near: float = 0.3,
) -> list[Pose2]:
    """``path`` with each corner replaced by a curve, so that the direction of travel turns by
    at most ``turn_step`` [rad] from one pose to the next (a chair on casters pushed round a
    sharp corner is jerked sideways and may tip).

    Each corner is cut from ``radius`` [m] before it to ``radius`` after it (at most half of
    each side) along a quadratic Bezier curve through it, the heading interpolated along; a curve
    that leaves the free states (or, at the path's ends, fails ``exact``) is tried at half and a
    quarter of the radius, and the corner is kept sharp if none fits; given ``coal`` (as
    :func:`shortcut` takes it), a curve is also free when the stretches of its steps off the
    free states pass it.  As in :func:`shortcut`, a stretch within ``near`` [m] of the path's
    first or last pose (which may lie off the conservative map, closer to an obstacle than
    ``coal``'s margin, as a grasp stance does) may pass ``exact`` instead: a robot backing off
    a chair it let go then turns round a curve, not on the spot."""
    if len(path) <= 2:
        return list(path)
    out = [path[0]]
    last = len(path) - 2
    for i in range(1, len(path) - 1):
        a, v, b = out[-1], path[i], path[i + 1]
        ends = [e for e, at in ((path[0], i == 1), (path[-1], i == last)) if at]
        check = _off_map_check(coal, exact, ends, near)
        curve = _corner(cmap, a, v, b, radius, turn_step, exact, i == 1, check)
        out.extend(curve if curve is not None else [v])
    out.append(path[-1])
    return out


def _off_map_check(
    coal: Callable[[Pose2, Pose2], bool] | None,
    exact: Callable[[Pose2, Pose2], bool] | None,
    ends: list[Pose2],
    near: float,
) -> Callable[[Pose2, Pose2], bool] | None:
    """The check of a curve's stretches off the map's free states: ``coal``, or, for a stretch
    within ``near`` [m] of one of the path's ``ends``, ``exact`` (``None``: no stretch passes)."""
    if exact is None or not ends:
        return coal

    def check(p: Pose2, q: Pose2) -> bool:
        if coal is not None and coal(p, q):
            return True
        close = any(max(p.distance(e), q.distance(e)) <= near for e in ends)
        return close and exact(p, q)

    return check


def _corner(
    cmap: CSpaceMap,
    a: Pose2,
    v: Pose2,
    b: Pose2,
    radius: float,
    turn_step: float,
    exact: Callable[[Pose2, Pose2], bool] | None,
    first: bool,
    coal: Callable[[Pose2, Pose2], bool] | None,
) -> list[Pose2] | None:
    """The poses of a free curve round corner ``v`` (between ``a`` and ``b``), or ``None``."""
    la, lb = v.distance(a), v.distance(b)
    if la < 1e-6 or lb < 1e-6:
        return None
    ua = np.array([a.x - v.x, a.y - v.y]) / la
    ub = np.array([b.x - v.x, b.y - v.y]) / lb
    turn = math.pi - math.acos(float(np.clip(ua @ ub, -1.0, 1.0)))
    if turn <= turn_step:
        return None
    n = 2 * math.ceil(turn / turn_step) + 1  # the tangent of a Bezier turns unevenly
    t = np.linspace(0.0, 1.0, n + 1)
    for d in (radius, radius / 2, radius / 4):
        da, db = min(d, la / 2), min(d, lb / 2)
        p_pose = v.interpolate(a, da / la)
        q_pose = v.interpolate(b, db / lb)
        p, q, c = p_pose.position, q_pose.position, v.position
        xy = (1 - t)[:, None] ** 2 * p + (2 * (1 - t) * t)[:, None] * c + (t**2)[:, None] * q
        # the heading interpolated from p to q (as Pose2.interpolate does), checked on the map
        # before any pose is made: most curves that fail, fail there
        py, turn_pq = p_pose.yaw, wrap_angle(q_pose.yaw - p_pose.yaw)
        yaws = [wrap_angle(py + s * turn_pq) for s in t.tolist()]
        xs, ys = xy[:, 0].tolist(), xy[:, 1].tolist()
        on_map = _points_free(cmap, list(zip(xs, ys, map(wrap_angle, yaws), strict=True)))
        check = None if on_map else coal  # (off the map: coal for those stretches, if given)
        if not on_map and check is None:
            continue
        poses = [Pose2(x, y, yaw) for x, y, yaw in zip(xs, ys, yaws, strict=True)]
        steps = itertools.pairwise(poses)
        if check is not None and not all(_free_by_parts(cmap, p, q, check) for p, q in steps):
            continue
        # the first step may leave the map at the path's start (then coal decides)
        if segment_free(cmap, a, poses[0]) or (exact is not None and first and exact(a, poses[0])):
            return poses
    return None
