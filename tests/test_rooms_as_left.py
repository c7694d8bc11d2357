"""The rooms of issue 15 (chairs against a wall, double desks, a chair in the way), seed 0:
every chair arranged, with the actions each room needs.  Physics: ``test_reposition`` and
``test_park`` (and ``scripts/bench_verify.py`` for seeds 0-9)."""

from __future__ import annotations

from collections import Counter

import pytest

from tamp_chairs.solve import solve

from .conftest import DOMAINS


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "chairs", "needs"),
    [
        ("along_wall", 8, {"pull": 8}),
        ("chair_in_the_way", 2, {"park": 1}),
        ("double_desks", 16, {}),
    ],
)
def test_room_is_arranged(name: str, chairs: int, needs: dict[str, int]) -> None:
    result = solve(DOMAINS / f"{name}.yaml", seed=0, topview=False)
    report = result.report
    assert report["chairs_arranged"] == report["chairs_total"] == chairs, [
        c.get("reason") for c in report["chairs"]
    ]
    used = Counter(a.type for a in result.plan.actions)
    for kind, n in needs.items():
        assert used[kind] == n, used
