"""ROS occupancy maps (map_server's ``map.yaml`` and its image) as rooms, and rooms as maps.

Reading follows map_server's trinary interpretation: a pixel value ``x`` in 0..255 (the mean of
the colour channels; an alpha channel is ignored) gives ``p = (255 - x) / 255`` (``p = x / 255``
with ``negate: 1``); ``p > occupied_thresh`` is occupied, ``p < free_thresh`` free, anything
between is *unknown*.  Unknown cells are treated as occupied: the robot must not plan through
space nobody has seen (so a SLAM map's outside, usually unknown grey, is solid).  ``mode:
scale`` is read the same way (its grades between the thresholds are unknown here too); ``mode:
raw`` has no thresholds and is refused.  The image's top row is the map's far edge (largest
y); ``origin`` is the pose of the lower-left pixel's corner, and its yaw must be 0 (map_server's
own tools mostly ignore it).

The solid cells become boxes: the runs of solid cells of each row, merged with the identical
runs of the rows above, so a wall is one box, not one box per cell.
"""

from __future__ import annotations

import math
import os
import stat
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tamp_chairs.config import YNode, read_yaml
from tamp_chairs.domain.model import Domain, Room
from tamp_chairs.errors import DomainError
from tamp_chairs.geometry import Box2, Pose2

__all__ = [
    "MAX_MAP_CELLS",
    "OccupancyGrid",
    "grid_boxes",
    "rasterise_room",
    "read_map_room",
    "read_occupancy",
    "write_map",
]

#: Most cells of a map image: a bound on the work any file can ask for.
MAX_MAP_CELLS = 16_000_000
_MAX_IMAGE_BYTES = 64 << 20
#: Pixel values :func:`write_map` writes (map_saver's): free, occupied, unknown.
FREE, OCCUPIED, UNKNOWN = 254, 0, 205


class OccupancyGrid:
    """Solid cells ``solid`` ``(ny, nx)`` (row 0 at the smallest y) of ``resolution`` [m]
    from corner ``origin`` (x, y) [m]."""

    def __init__(
        self, solid: NDArray[np.bool_], resolution: float, origin: tuple[float, float]
    ) -> None:
        self.solid = np.asarray(solid, bool)
        self.resolution = resolution
        self.origin = origin

    @property
    def extent(self) -> tuple[float, float]:
        """Width and depth of the map [m]."""
        ny, nx = self.solid.shape
        return nx * self.resolution, ny * self.resolution


def grid_boxes(grid: OccupancyGrid) -> list[Box2]:
    """The solid cells of ``grid`` as axis-aligned boxes: each row's runs, merged upward with
    the identical runs of the next rows (every solid cell in exactly one box)."""
    res, (ox, oy) = grid.resolution, grid.origin
    boxes: list[Box2] = []
    open_runs: dict[tuple[int, int], int] = {}  # run (x0, x1) -> first row
    ny = grid.solid.shape[0]

    def close(run: tuple[int, int], row0: int, row1: int) -> None:
        x0, x1 = run
        cx, cy = ox + (x0 + x1) / 2 * res, oy + (row0 + row1) / 2 * res
        boxes.append(Box2(Pose2(cx, cy, 0.0), (x1 - x0) * res, (row1 - row0) * res))

    for row in range(ny + 1):
        runs: set[tuple[int, int]] = set()
        if row < ny:
            line = np.concatenate([[False], grid.solid[row], [False]]).astype(np.int8)
            edges = np.flatnonzero(np.diff(line))
            runs = {(int(a), int(b)) for a, b in zip(edges[::2], edges[1::2], strict=True)}
        for run in sorted(set(open_runs) - runs):
            close(run, open_runs.pop(run), row)
        for run in runs - set(open_runs):
            open_runs[run] = row
    return boxes


def _number(node: YNode, key: str, lo: float, hi: float) -> float:
    return node.req(key).as_float(minimum=lo, maximum=hi)


def read_occupancy(path: str | Path) -> tuple[OccupancyGrid, YNode]:
    """The map of ``path`` (a ``map.yaml``) as solid cells, and its top node.

    Raises:
        DomainError: a bad ``map.yaml`` or image, naming the file, the key and the line.
    """
    top = read_yaml(path, DomainError)
    image_node = top.req("image")
    res = top.req("resolution").as_float(positive=True, maximum=10.0)
    onode = top.req("origin")
    ox, oy, oyaw = onode.floats(3)
    if abs(oyaw) > 1e-9:
        raise onode.fail("the origin's yaw must be 0; rotated maps are not supported")
    negate_node = top.get("negate")
    negate = 0 if negate_node is None else negate_node.as_int(minimum=0, maximum=1)
    occ = _number(top, "occupied_thresh", 0.0, 1.0)
    free = _number(top, "free_thresh", 0.0, 1.0)
    if not free <= occ:
        raise top.req("free_thresh").fail(f"free_thresh {free:g} is above occupied_thresh {occ:g}")
    mode = top.get("mode")
    if mode is not None:
        mode.as_str(("trinary", "scale"))
    top.check_keys(
        ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
    )
    image = Path(path).parent / image_node.as_str()
    values = _image_values(image, image_node)
    p = values / 255.0 if negate else (255.0 - values) / 255.0
    solid = ~(p < free)  # occupied and unknown alike (see the module docstring)
    return OccupancyGrid(solid[::-1].copy(), res, (ox, oy)), top


def _image_values(image: Path, node: YNode) -> NDArray[np.float64]:
    """The image's pixel values 0..255 (the mean of its colour channels), top row first."""
    from PIL import Image, UnidentifiedImageError

    try:
        st = os.stat(image)
    except OSError as exc:
        raise node.fail(f"cannot read image {str(image)!r}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode) or st.st_size > _MAX_IMAGE_BYTES:
        raise node.fail(f"image {str(image)!r} is not a regular file of at most 64 MiB")
    try:
        with Image.open(image) as img:
            if img.width * img.height > MAX_MAP_CELLS:
                raise node.fail(f"image has more than {MAX_MAP_CELLS} pixels")
            if img.mode not in ("L", "RGB", "RGBA"):  # grey+alpha, palette: as RGBA; else grey
                rgba = "A" in img.mode or img.mode == "P"
                arr: Any = np.asarray(img.convert("RGBA" if rgba else "L"))
            else:
                arr = np.asarray(img)
    except (OSError, UnidentifiedImageError, ValueError) as exc:
        raise node.fail(f"cannot read image {str(image)!r}: {exc}") from None
    arr = np.asarray(arr, dtype=np.float64)
    if arr.ndim == 3:
        arr = arr[..., :3].mean(axis=2)
    if arr.dtype.kind != "f" or arr.ndim != 2 or arr.max(initial=0.0) > 255:
        raise node.fail("the image must be 8-bit grey or colour")
    return np.asarray(arr, dtype=np.float64)


def read_map_room(
    path: Path, node: YNode, wall_thickness: float, height: float, max_side: float
) -> Room:
    """The room of the map ``path``: the map's rectangle, walled, with its solid cells as
    boxes (:func:`grid_boxes`).  ``node`` is the domain's ``room.map`` value (for messages)."""
    if not path.is_file():
        raise node.fail(f"map file {str(path)!r} not found")
    grid, top = read_occupancy(path)
    width, depth = grid.extent
    if not (0 < width <= max_side and 0 < depth <= max_side):
        raise top.fail(f"the map is {width:g} x {depth:g} m; at most {max_side:g} m a side")
    boxes = grid_boxes(grid)
    if not grid.solid.size or grid.solid.all():
        raise node.fail("the map has no free cell")
    return Room(
        width=width,
        depth=depth,
        wall_thickness=wall_thickness,
        height=height,
        origin=grid.origin,
        occupied=tuple(boxes),
        source=str(path),
    )


def write_map(
    path: str | Path, grid: OccupancyGrid, unknown: NDArray[np.bool_] | None = None
) -> Path:
    """Write ``grid`` as ``path`` (a ``map.yaml``) and a PGM image beside it (same stem);
    the cells ``unknown`` (``None``: none) are written unknown grey.  Returns the image path."""
    from PIL import Image

    path = Path(path)
    pixels = np.where(grid.solid, OCCUPIED, FREE).astype(np.uint8)
    if unknown is not None:
        pixels[unknown] = UNKNOWN
    image = path.with_suffix(".pgm")
    Image.fromarray(pixels[::-1]).save(image)
    ox, oy = grid.origin
    path.write_text(
        f"image: {image.name}\n"
        f"resolution: {grid.resolution:.6g}\n"
        f"origin: [{ox:.6g}, {oy:.6g}, 0.0]\n"
        "negate: 0\n"
        "occupied_thresh: 0.65\n"
        "free_thresh: 0.196\n",
        encoding="utf-8",
    )
    return image


def rasterise_room(domain: Domain, resolution: float) -> tuple[OccupancyGrid, NDArray[np.bool_]]:
    """The static room of ``domain`` (walls, a map's boxes, obstacles; not the tables, the
    chairs or the keep-clear regions, which a domain gives beside its map) as solid cells of
    ``resolution`` [m], and the cells outside its outline that no body covers (unknown).

    The map spans the room's bounds grown by whole cells to hold the walls.  A cell is solid
    when a body's box overlaps its square (touching an edge is not enough), so grid-aligned
    boxes come back exactly and anything else grows by less than a cell."""
    from tamp_chairs.cspace.grid import touched_cells

    if not 0 < resolution <= 1.0:
        raise ValueError(f"resolution must be in (0, 1] m, got {resolution}")
    room = domain.room
    pad = math.ceil(room.wall_thickness / resolution - 1e-9) * resolution
    x0, y0, x1, y1 = room.bounds
    ox, oy = x0 - pad, y0 - pad
    nx = max(1, math.ceil((x1 - x0 + 2 * pad) / resolution - 1e-9))
    ny = max(1, math.ceil((y1 - y0 + 2 * pad) / resolution - 1e-9))
    xs = ox + (np.arange(nx) + 0.5) * resolution
    ys = oy + (np.arange(ny) + 0.5) * resolution
    X, Y = np.meshgrid(xs, ys)
    solid = np.zeros((ny, nx), bool)
    half = resolution / 2 - 1e-6
    for _, body, pose in domain.static_bodies():
        for part in body.parts:
            solid |= touched_cells(part.box.placed(pose), X, Y, half)
    poly = room.polygon()
    unknown = np.zeros_like(solid)
    if poly is not None:
        inside = poly.contains_points(np.stack([X.ravel(), Y.ravel()], axis=1)).reshape(X.shape)
        unknown = ~inside & ~solid
    return OccupancyGrid(solid, resolution, (ox, oy)), unknown
