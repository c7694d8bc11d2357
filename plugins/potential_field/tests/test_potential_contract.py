"""The example plugin keeps the base-planner contract, and tamp-chairs finds it by its entry
point (when the package is installed)."""

from __future__ import annotations

from importlib import metadata

import pytest
from tamp_chairs_potential import PotentialFieldOptions, PotentialFieldPlanner

from tamp_chairs import registry
from tamp_chairs.testing import check_planner


def test_the_planner_keeps_the_contract() -> None:
    check_planner(PotentialFieldPlanner)


def test_the_planner_keeps_the_contract_with_other_options() -> None:
    check_planner(PotentialFieldPlanner, options=PotentialFieldOptions(step=0.1, k_rep=0.02))


def test_the_entry_point_registers_the_planner() -> None:
    eps = metadata.entry_points(group=registry.ENTRY_POINT_GROUPS["planner"], name="potential")
    if not eps:
        pytest.skip(
            "tamp-chairs-potential is not installed (pip install -e plugins/potential_field)"
        )
    assert registry.get("planner", "potential") is PotentialFieldPlanner
    info = next(p for p in registry.list_plugins() if p.name == "potential")
    assert info.origin == "entry point"
