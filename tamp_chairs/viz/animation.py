"""meshcat's keyframe animation, encoded: the ``set_animation`` command that plays a plan.

One clip per animated node (a chair, the robot base, each robot link, each hand marker), each
with three.js keyframe tracks (``.position``, ``.quaternion``, ``.visible``).  Keys that linear
interpolation reproduces are dropped (:func:`tamp_chairs.viz.frames.reduce_keys`), quaternions
are made sign-continuous first (:func:`continuous_quaternions`), and numbers are sent as
float32 typed arrays, which meshcat's viewer decodes into ``Float32Array``.

Nothing here talks to a server: :meth:`Animation.lower` gives the command as plain data (what
``meshcat.Visualizer.window.send`` packs), so it can be inspected and tested alone.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.viz.frames import reduce_keys

__all__ = [
    "DEFAULT_FPS",
    "Animation",
    "FloatArray",
    "Track",
    "continuous_quaternions",
    "float32_ext",
    "pose_matrix",
]

FloatArray = NDArray[np.float64]

DEFAULT_FPS = 10.0
"""Animation keys per second of plan time [1/s]: the viewer interpolates in between, so 10 is
smooth at the robot's 0.3 m/s and keeps the school plan (460 s) near 2 MB."""


def pose_matrix(x: float, y: float, yaw: float, z: float = 0.0) -> FloatArray:
    """Homogeneous 4x4 transform of a rotation by ``yaw`` [rad] about z and a translation
    ``(x, y, z)`` [m]."""
    c, s = math.cos(yaw), math.sin(yaw)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:3, 3] = [x, y, z]
    return m


def float32_ext(values: NDArray[Any]) -> Any:
    """``values`` as little-endian float32, wrapped in msgpack's typed-array extension (type
    0x17, which meshcat's viewer decodes into a ``Float32Array``)."""
    import umsgpack

    return umsgpack.Ext(0x17, np.ascontiguousarray(values, dtype="<f4").tobytes())


def continuous_quaternions(quat: FloatArray) -> FloatArray:
    """``quat (F, 4)`` with signs flipped so that consecutive quaternions agree (q and -q are
    the same rotation; interpolation and key reduction want the near one)."""
    q = np.array(quat, dtype=float)
    for i in range(1, len(q)):
        if float(np.dot(q[i - 1], q[i])) < 0.0:
            q[i] = -q[i]
    return q


class Track:
    """One three.js keyframe track: ``name`` (``.position``, ``.quaternion``, ``.visible``),
    value ``kind`` (vector3, quaternion, bool), key ``frames`` (frame indices, at the clip's
    fps) and ``values`` (an array, one row per key, or a list of bools)."""

    def __init__(self, name: str, kind: str, frames: NDArray[Any], values: Any) -> None:
        self.name, self.kind, self.frames, self.values = name, kind, frames, values

    def lower(self) -> dict[str, Any]:
        """The track as meshcat's viewer reads it (numbers as float32 typed arrays)."""
        values = self.values
        if not isinstance(values, list):
            values = float32_ext(np.asarray(values).reshape(-1))
        return {
            "name": self.name,
            "type": self.kind,
            "times": float32_ext(np.asarray(self.frames, dtype=float)),
            "values": values,
        }


class Animation:
    """The ``set_animation`` command: one clip per animated node (paths as meshcat ``Path``),
    played once at ``fps`` keys per second of plan time [1/s].  Pass it to
    ``vis.window.send``."""

    def __init__(self, fps: float) -> None:
        self.fps = fps
        self.clips: dict[str, list[Track]] = {}

    def add_pose(self, path: str, position: FloatArray, quaternion: FloatArray) -> None:
        """Animate node ``path`` through ``position (F, 3)`` [m] and ``quaternion (F, 4)``
        (x, y, z, w), one per frame; redundant keys are dropped."""
        tracks = self.clips.setdefault(path, [])
        keep = reduce_keys(position, tol=1e-4)
        tracks.append(Track(".position", "vector3", keep, position[keep]))
        quat = continuous_quaternions(quaternion)
        keep = reduce_keys(quat, tol=2e-4)
        tracks.append(Track(".quaternion", "quaternion", keep, quat[keep]))

    def add_visible(self, path: str, visible: NDArray[np.bool_]) -> None:
        """Show node ``path`` on the frames where ``visible (F,)`` is true (discrete keys at
        every change)."""
        v = np.asarray(visible, dtype=bool)
        change = np.flatnonzero(v[1:] != v[:-1]) + 1
        keep = np.unique(np.concatenate([[0], change, [len(v) - 1]]))
        tracks = self.clips.setdefault(path, [])
        tracks.append(Track(".visible", "bool", keep, [bool(x) for x in v[keep]]))

    def key_count(self) -> int:
        """Total number of keys over every track."""
        return sum(len(t.frames) for tracks in self.clips.values() for t in tracks)

    def lower(self) -> dict[str, Any]:
        """The command as meshcat's viewer reads it (what ``vis.window.send`` packs)."""
        return {
            "type": "set_animation",
            "path": "",
            "animations": [
                {
                    "path": path,
                    "clip": {
                        "fps": self.fps,
                        "name": "default",
                        "tracks": [t.lower() for t in tracks],
                    },
                }
                for path, tracks in self.clips.items()
            ],
            "options": {"play": True, "repetitions": 1},
        }
