"""ROS occupancy maps as rooms: map_server's reading of the image (negate, thresholds, origin,
unknown cells), solid cells merged into boxes, bad maps named, and the round trip domain ->
map -> domain with the same collision answers and the same plan verdicts."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tamp_chairs.domain import build_world, load_domain
from tamp_chairs.domain.occupancy import OccupancyGrid, grid_boxes, read_occupancy
from tamp_chairs.errors import DomainError
from tamp_chairs.geometry import Pose2

from .conftest import ROOT

#: A room whose static boxes lie on a 5 cm grid: an L outline, a cabinet, a column.
SOURCE = """\
name: grid_room
room:
  outline: [[0, 0], [7, 0], [7, 3.5], [4.5, 3.5], [4.5, 6], [0, 6]]
tables:
  - {id: T0, pose: [2.0, 1.5, 90], slots: [{side: front}]}
  - {id: T1, pose: [5.5, 1.2, 0], slots: [{side: back}]}
obstacles:
  - {id: cabinet, shape: box, size: [0.5, 1.5], pose: [0.25, 4.25, 0], height: 1.8}
  - {id: column, shape: box, size: [0.4, 0.4], pose: [3.4, 3.4, 0], height: 2.5}
keep_clear:
  - {id: door, pose: [6.4, 3.0, 0], size: [1.0, 0.8]}
chairs:
  - {id: c0, pose: [2.5, 4.8, 20]}
  - {id: c1, pose: [1.2, 2.8, -60]}
assignment: auto
robot: {start: [3.0, 5.5, 0]}
"""


def _map_domain(source: str) -> str:
    """``source`` with its room given by ``map.yaml`` and its obstacles left to the map."""
    head, rest = source.split("tables:", 1)
    room_less = head.split("room:", 1)[0] + "room: {map: map.yaml}\n"
    tables, tail = rest.split("obstacles:", 1)
    return room_less + "tables:" + tables + "keep_clear:" + tail.split("keep_clear:", 1)[1]


@pytest.fixture
def pair(tmp_path: Path) -> tuple[Path, Path]:
    """The source domain and the domain of its map (written with scripts/domain_to_map.py)."""
    src = tmp_path / "source.yaml"
    src.write_text(SOURCE)
    script = ROOT / "scripts" / "domain_to_map.py"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    subprocess.run(
        [sys.executable, str(script), str(src), "--out", str(tmp_path / "map.yaml")],
        check=True,
        env=env,
        capture_output=True,
    )
    dst = tmp_path / "from_map.yaml"
    dst.write_text(_map_domain(SOURCE))
    return src, dst


def _write_map(folder: Path, pixels: np.ndarray, **keys: object) -> Path:
    Image.fromarray(pixels.astype(np.uint8)).save(folder / "m.pgm")
    meta = {
        "image": "m.pgm",
        "resolution": 0.5,
        "origin": "[1.0, -2.0, 0.0]",
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        **keys,
    }
    path = folder / "m.yaml"
    path.write_text("".join(f"{k}: {v}\n" for k, v in meta.items()))
    return path


def test_pixels_are_read_as_map_server_reads_them(tmp_path: Path) -> None:
    # top row first, as in the image: black (occupied), white (free), grey (unknown)
    px = np.array([[0, 254, 205], [254, 254, 254]])
    grid, _ = read_occupancy(_write_map(tmp_path, px))
    assert grid.origin == (1.0, -2.0) and grid.resolution == 0.5
    # row 0 of the grid is the image's bottom row (smallest y); unknown is solid
    assert grid.solid.tolist() == [[False, False, False], [True, False, True]]
    grid, _ = read_occupancy(_write_map(tmp_path, px, negate=1))
    assert grid.solid.tolist() == [[True, True, True], [False, True, True]]
    # thresholds: p = (255 - 205) / 255 = 0.196..., free below 0.2
    grid, _ = read_occupancy(_write_map(tmp_path, px, free_thresh=0.2))
    assert grid.solid.tolist() == [[False, False, False], [True, False, False]]


@pytest.mark.parametrize(
    ("keys", "key", "words"),
    [
        ({"origin": "[0, 0, 0.5]"}, "origin", "yaw must be 0"),
        ({"free_thresh": 0.9}, "free_thresh", "above occupied_thresh"),
        ({"mode": "raw"}, "mode", "one of"),
        ({"image": "missing.pgm"}, "image", "cannot read image"),
        ({"resolution": -1}, "resolution", "positive"),
        ({"extra": 1}, "extra", "unknown key"),
    ],
)
def test_bad_maps_name_the_file_and_key(
    tmp_path: Path, keys: dict[str, object], key: str, words: str
) -> None:
    path = _write_map(tmp_path, np.full((4, 4), 254), **keys)
    with pytest.raises(DomainError) as info:
        read_occupancy(path)
    assert info.value.key == key and info.value.file == str(path) and info.value.line
    assert words in str(info.value)


def test_a_broken_image_is_an_input_error(tmp_path: Path) -> None:
    path = _write_map(tmp_path, np.full((4, 4), 254))
    (tmp_path / "m.pgm").write_bytes(b"P5 not an image")
    with pytest.raises(DomainError, match="cannot read image"):
        read_occupancy(path)


def test_boxes_cover_exactly_the_solid_cells() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        solid = rng.uniform(size=(23, 31)) < 0.3
        solid[5:9, :] = True  # a wall: one box, not 31 * 4
        grid = OccupancyGrid(solid, 0.1, (-1.0, 2.0))
        boxes = grid_boxes(grid)
        count = np.zeros(solid.shape, int)
        for b in boxes:
            x0 = round((b.pose.x - b.length / 2 + 1.0) / 0.1)
            y0 = round((b.pose.y - b.width / 2 - 2.0) / 0.1)
            count[y0 : y0 + round(b.width / 0.1), x0 : x0 + round(b.length / 0.1)] += 1
        assert (count == solid).all()  # every solid cell once, no free cell
        assert len(boxes) < solid.sum() / 2


def test_round_trip_gives_the_same_collision_answers(pair: tuple[Path, Path]) -> None:
    src, dst = (load_domain(p) for p in pair)
    assert dst.room.occupied and len(dst.room.occupied) < 40
    a, b = build_world(src), build_world(dst)
    poly = src.room.polygon()
    assert poly is not None
    rng = np.random.default_rng(4)
    bodies = [src.robot.body(), src.chair_spec.body()]
    answers = []
    for _ in range(1500):
        pose = Pose2(rng.uniform(0, 7), rng.uniform(0, 6), rng.uniform(-math.pi, math.pi))
        if not poly.contains_points(np.array([[pose.x, pose.y]]))[0]:
            continue
        for body in bodies:
            hit_a = a.collision.in_collision(body, pose)
            hit_b = b.collision.in_collision(body, pose)
            assert hit_a == hit_b, (
                pose,
                a.collision.collisions(body, pose),
                b.collision.collisions(body, pose),
            )
            answers.append(hit_a)
    assert 200 < sum(answers) < len(answers) - 200  # both answers were asked often


@pytest.mark.slow
def test_round_trip_gives_the_same_plan_verdicts(pair: tuple[Path, Path], tmp_path: Path) -> None:
    from tamp_chairs.solve import solve

    results = [
        solve(p, out_dir=tmp_path / p.stem, topview=False, verify=False, html=False) for p in pair
    ]
    verdicts = [{c["id"]: c["status"] for c in r.report["chairs"]} for r in results]
    assert verdicts[0] == verdicts[1] == {"c0": "arranged", "c1": "arranged"}


def test_colour_images_are_read_by_the_mean_of_their_channels(tmp_path: Path) -> None:
    # (0, 254, 254): mean 169 -> p = 0.34, unknown (solid); white with alpha 0: free
    px = np.array([[[0, 254, 254, 255], [254, 254, 254, 0]]], dtype=np.uint8)
    Image.fromarray(px, "RGBA").save(tmp_path / "m.png")
    path = _write_map(tmp_path, np.zeros((1, 1)), image="m.png")
    grid, _ = read_occupancy(path)
    assert grid.solid.tolist() == [[True, False]]
    Image.fromarray(px[..., [1, 3]], "LA").save(tmp_path / "m.png")  # grey 254 with alpha
    assert read_occupancy(path)[0].solid.tolist() == [[False, False]]


def test_a_map_room_refuses_furniture_on_occupied_cells(pair: tuple[Path, Path]) -> None:
    _, dst = pair
    text = dst.read_text()
    # the column (3.2..3.6 x 3.2..3.6) is occupied in the map: a table on it is refused
    on_column = text.replace("pose: [5.5, 1.2, 0]", "pose: [3.4, 3.4, 0]")
    dst.write_text(on_column)
    with pytest.raises(DomainError) as info:
        load_domain(dst)
    assert info.value.key == "tables[1]" and "T1" in str(info.value)
    dst.write_text(text.replace("room: {map: map.yaml}", "room: {map: nowhere.yaml}"))
    with pytest.raises(DomainError) as info:
        load_domain(dst)
    assert info.value.key == "room.map" and "not found" in str(info.value)
