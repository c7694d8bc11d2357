"""The plugin registry: decorator, duplicates, unknown names, module plugins."""

from __future__ import annotations

from pathlib import Path

import pytest

from tamp_chairs import registry
from tamp_chairs.cli import main
from tamp_chairs.errors import PluginError, PluginNotFound
from tamp_chairs.planning import BasePlanner, Budget, MotionProblem, MotionResult


def test_builtins_are_registered() -> None:
    assert {"similarity", "ompl", "hybrid"} <= set(registry.known("planner"))
    assert "paper" in registry.known("posture_scorer")
    assert "greedy" in registry.known("sequencer")


def test_unknown_name_lists_the_known_ones() -> None:
    with pytest.raises(PluginNotFound) as err:
        registry.get("planner", "nope")
    assert "unknown planner 'nope'; known: hybrid, ompl" in str(err.value)
    assert "similarity" in str(err.value)


def test_wrong_base_class_and_duplicates_are_rejected() -> None:
    with pytest.raises(PluginError, match="not a subclass"):
        registry.register("planner")(type("X", (), {"name": "x"}))

    class Dup(BasePlanner):
        name = "similarity"

        def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
            raise NotImplementedError

    with pytest.raises(PluginError, match="already registered"):
        registry.register("planner")(Dup)


def test_module_plugin_via_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    mod = tmp_path / "my_plugin.py"
    mod.write_text(
        "from tamp_chairs.registry import register\n"
        "from tamp_chairs.planning import SimilarityPlanner\n"
        "@register('planner')\n"
        "class Careful(SimilarityPlanner):\n"
        "    name = 'careful_test'\n"
    )
    try:
        assert main(["plugins", "--plugin", str(mod)]) == 0
        out = capsys.readouterr().out
        assert "careful_test" in out and "module" in out
    finally:
        registry.unregister("planner", "careful_test")


def test_unknown_planner_on_the_cli_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    school = str(Path(__file__).resolve().parents[1] / "domains" / "school.yaml")
    assert main(["solve", school, "--planner", "nope", "--no-verify"]) == 2
    assert "unknown planner 'nope'" in capsys.readouterr().err


def test_entry_point_plugins_are_discovered(monkeypatch: pytest.MonkeyPatch) -> None:
    """The example package under plugins/, found through its entry point (no install needed)."""
    from importlib import metadata

    root = Path(__file__).resolve().parents[1]
    monkeypatch.syspath_prepend(str(root / "plugins" / "potential_field"))
    ep = metadata.EntryPoint(
        "potential_ep_test", "tamp_chairs_potential:PotentialFieldPlanner", "tamp_chairs.planners"
    )
    real = metadata.entry_points

    def fake(**kw: str) -> list[metadata.EntryPoint]:
        return [ep] if kw.get("group") == "tamp_chairs.planners" else list(real(**kw))

    monkeypatch.setattr(registry.metadata, "entry_points", fake)
    monkeypatch.setattr(registry, "_discovered", set())
    saved = dict(registry._REGISTRY["planner"])
    try:
        registry._REGISTRY["planner"].pop("potential", None)
        cls = registry.get("planner", "potential")
        info = next(p for p in registry.list_plugins() if p.name == "potential")
        assert info.origin == "entry point" and cls.__name__ == "PotentialFieldPlanner"
    finally:
        registry._REGISTRY["planner"].clear()
        registry._REGISTRY["planner"].update(saved)
