"""The rooms of the issue on real rooms: the lecture room (L-shaped outline, pillars, a
cabinet, a door kept clear) and the same room from its occupancy map, solved and verified in
physics with every chair arranged."""

from __future__ import annotations

from pathlib import Path

import pytest

from tamp_chairs.solve import solve

from .conftest import DOMAINS


@pytest.mark.slow
@pytest.mark.physics
@pytest.mark.parametrize("name", ["lecture_room.yaml", "from_map/lecture_from_map.yaml"])
def test_room_is_arranged_and_verified(name: str, tmp_path: Path) -> None:
    result = solve(DOMAINS / name, out_dir=tmp_path / "run", verify=True, topview=False)
    report = result.report
    assert report["chairs_arranged"] == report["chairs_total"] == 6
    assert report["verification"]["success"], [
        c["verification"]["reason"] for c in report["chairs"] if not c["verification"]["success"]
    ]
    # nothing entered the door's keep-clear region, in the plan or in physics
    for c in report["chairs"]:
        assert all("door" not in col["bodies"] for col in c["verification"]["collisions"])
