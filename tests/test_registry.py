"""The plugin registry: decorator, duplicates, unknown names, module plugins, entry points, and
the one-line error (exit 2, no traceback) of every plugin that cannot be loaded."""

from __future__ import annotations

import sys
import typing
from collections.abc import Callable, Iterator
from importlib import metadata
from pathlib import Path

import pytest

from tamp_chairs import registry
from tamp_chairs.cli import main
from tamp_chairs.errors import InputError, PluginError, PluginLoadError, PluginNotFound
from tamp_chairs.planning import BasePlanner, Budget, MotionProblem, MotionResult
from tamp_chairs.testing import check_planner

ROOT = Path(__file__).resolve().parents[1]


def test_builtins_are_registered() -> None:
    assert {"similarity", "ompl", "hybrid"} <= set(registry.known("planner"))
    assert "paper" in registry.known("posture_scorer")
    assert "greedy" in registry.known("sequencer")


def test_unknown_name_lists_the_known_ones() -> None:
    with pytest.raises(PluginNotFound) as err:
        registry.get("planner", "nope")
    assert "unknown planner 'nope'; known: hybrid, lattice, ompl" in str(err.value)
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

    monkeypatch.syspath_prepend(str(ROOT / "plugins" / "potential_field"))
    ep = metadata.EntryPoint(
        "potential_ep_test", "tamp_chairs_potential:PotentialFieldPlanner", "tamp_chairs.planners"
    )
    real = metadata.entry_points

    def fake(**kw: str) -> list[metadata.EntryPoint]:
        return [ep] if kw.get("group") == "tamp_chairs.planners" else list(real(**kw))  # type: ignore[arg-type]

    monkeypatch.setattr(metadata, "entry_points", fake)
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


# --- entry-point groups ---------------------------------------------------------------------


def test_entry_point_groups_are_the_documented_ones(monkeypatch: pytest.MonkeyPatch) -> None:
    assert registry.ENTRY_POINT_GROUPS == {
        "planner": "tamp_chairs.planners",
        "wholebody": "tamp_chairs.wholebody",
        "posture_scorer": "tamp_chairs.posture_scorers",
        "sequencer": "tamp_chairs.sequencers",
    }
    assert set(registry.ENTRY_POINT_GROUPS) == set(registry.ROLES)
    asked: list[str] = []

    def fake(**kw: str) -> list[metadata.EntryPoint]:
        asked.append(kw["group"])
        return []

    monkeypatch.setattr(metadata, "entry_points", fake)
    monkeypatch.setattr(registry, "_discovered", set())
    list(registry.list_plugins())
    assert sorted(asked) == sorted(registry.ENTRY_POINT_GROUPS.values())


# --- --plugin modules that load ---------------------------------------------------------------


@pytest.mark.parametrize("module", ["json", "os.path", "tamp_chairs.planning.similarity"])
def test_a_module_name_is_imported(module: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plugins", "--plugin", module]) == 0
    out, err = capsys.readouterr()
    assert "similarity" in out and err == ""


def _dotted_package(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, name: str, plug: str) -> Path:
    """A package ``name`` in ``tmp_path`` (on ``sys.path`` for the test) whose module ``plug``
    holds the text ``plug``; the module's path."""
    pkg = tmp_path / name
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "plug.py").write_text(plug)
    monkeypatch.syspath_prepend(str(tmp_path))
    return pkg / "plug.py"


def test_a_dotted_plugin_module_registers_its_planner(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _dotted_package(
        tmp_path,
        monkeypatch,
        "dotted_pkg_test",
        "from tamp_chairs.registry import register\n"
        "from tamp_chairs.planning import SimilarityPlanner\n"
        "@register('planner')\n"
        "class Dotted(SimilarityPlanner):\n"
        "    name = 'dotted_test'\n",
    )
    try:
        assert main(["plugins", "--plugin", "dotted_pkg_test.plug"]) == 0
        info = next(p for p in registry.list_plugins() if p.name == "dotted_test")
        assert (info.origin, info.source) == ("module", "dotted_pkg_test.plug")
    finally:
        registry.unregister("planner", "dotted_test")
        for name in ("dotted_pkg_test.plug", "dotted_pkg_test"):
            sys.modules.pop(name, None)


FUTURE_PLUGIN = """\
from __future__ import annotations

from dataclasses import dataclass

from tamp_chairs.planning import BasePlanner, Budget, MotionProblem, MotionResult
from tamp_chairs.registry import register


@dataclass(frozen=True)
class Options:
    step: float = 0.1
    mode: str = "fast"


@register("planner")
class Future(BasePlanner):
    name = "future_test"
    Options = Options

    def solve(self, problem: MotionProblem, budget: Budget) -> MotionResult:
        raise NotImplementedError
"""


def test_a_plugin_file_with_future_annotations_and_dataclass_options(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mod = tmp_path / "future_plugin.py"
    mod.write_text(FUTURE_PLUGIN)
    try:
        # loading the same file twice does nothing the second time
        assert main(["plugins", "--plugin", str(mod), "--plugin", str(mod)]) == 0
        assert "future_test" in capsys.readouterr().out
        cls = registry.get("planner", "future_test")
        assert cls().options == cls.Options(step=0.1, mode="fast")
        assert typing.get_type_hints(cls.Options) == {"step": float, "mode": str}
        # it lives under a name that no real module has, not as `future_plugin`
        assert cls.__module__.startswith("_tamp_chairs_plugin_future_plugin_")
        assert sys.modules[cls.__module__].__file__ == str(mod.resolve())
        assert "future_plugin" not in sys.modules
    finally:
        registry.unregister("planner", "future_test")


# --- every plugin that cannot be loaded: exit 2, one line naming it, no traceback -------------


def _one_error_line(argv: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """Run the CLI, expecting exit 2 and one line on stderr; return that line."""
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("tamp-chairs: error: ")
    return lines[0]


REGISTER = "from tamp_chairs.registry import register\n"
BROKEN_PLUGINS = {
    "raises_at_import": (
        "x = 1\nraise ValueError('boom\\non two lines')\n",
        2,
        "import failed: ValueError: boom on two lines",
    ),
    "syntax_error": ("x = 1\ndef f(:\n    pass\n", 2, "syntax error: "),
    "missing_dependency": (
        "import no_such_dependency_xyz\n",
        1,
        "import failed: ModuleNotFoundError: No module named 'no_such_dependency_xyz'",
    ),
    "exits": ("import sys\nsys.exit(3)\n", 2, "import failed: SystemExit: 3"),
    "name_clash": (
        REGISTER + "from tamp_chairs.planning import SimilarityPlanner\n"
        "@register('planner')\n"
        "class Clash(SimilarityPlanner):\n"
        "    name = 'similarity'\n",
        None,
        "planner 'similarity' is already registered by tamp_chairs.planning.similarity (built-in)",
    ),
    "not_a_subclass": (
        REGISTER + "@register('planner')\nclass NotAPlanner:\n    name = 'not_a_planner'\n",
        None,
        "NotAPlanner is not a subclass of tamp_chairs.planning.base.BasePlanner",
    ),
    "unknown_role": (
        REGISTER + "from tamp_chairs.planning import SimilarityPlanner\n"
        "register('planer')(SimilarityPlanner)\n",
        3,
        "unknown plugin role 'planer'",
    ),
}


@pytest.mark.parametrize("stem", sorted(BROKEN_PLUGINS))
def test_a_broken_plugin_file_is_one_line_naming_it(
    stem: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    source, line, message = BROKEN_PLUGINS[stem]
    mod = tmp_path / f"{stem}.py"
    mod.write_text(source)
    before = {role: registry.known(role) for role in registry.ROLES}
    where = f"{mod}:{line}" if line is not None else f"{mod}:"
    text = _one_error_line(["plugins", "--plugin", str(mod)], capsys)
    assert text.startswith(f"tamp-chairs: error: {where}") and message in text
    with pytest.raises(PluginLoadError) as err:
        registry.load_module(str(mod))
    assert isinstance(err.value, InputError) and err.value.file == str(mod)
    if line is not None:
        assert err.value.line == line
    assert not any(m.startswith(registry._FILE_MODULE_PREFIX + stem) for m in sys.modules)
    assert {role: registry.known(role) for role in registry.ROLES} == before


def test_a_failed_plugin_file_keeps_none_of_its_plugins(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mod = tmp_path / "half.py"
    mod.write_text(
        REGISTER + "from tamp_chairs.planning import SimilarityPlanner\n"
        "@register('planner')\n"
        "class First(SimilarityPlanner):\n"
        "    name = 'first_half_test'\n"
        "@register('planner')\n"
        "class Second(SimilarityPlanner):\n"
        "    name = 'hybrid'\n"
    )
    text = _one_error_line(["plugins", "--plugin", str(mod)], capsys)
    assert f"{mod}:" in text and "'hybrid' is already registered" in text
    assert "first_half_test" not in registry.known("planner")
    assert registry.get("planner", "hybrid").__module__ == "tamp_chairs.planning.hybrid"


@pytest.mark.parametrize(
    ("plugin", "message"),
    [
        ("missing.py", "no such plugin file"),
        ("sub/missing.py", "no such plugin file"),
        (".", "is a directory, not a .py plugin file"),
        ("notes.txt", "not a .py file"),
    ],
)
def test_a_plugin_path_that_is_not_a_plugin_file(
    plugin: str,
    message: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("not python\n")
    text = _one_error_line(["plugins", "--plugin", plugin], capsys)
    assert text == f"tamp-chairs: error: {plugin}: {message}"


def test_a_directory_given_by_its_full_path(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = _one_error_line(["plugins", "--plugin", str(tmp_path)], capsys)
    assert text == f"tamp-chairs: error: {tmp_path}: is a directory, not a .py plugin file"


@pytest.mark.parametrize(
    ("module", "missing"),
    [
        ("no_such_plugin_xyz", "no_such_plugin_xyz"),
        ("no_such_plugin_xyz.sub", "no_such_plugin_xyz"),
        ("json.no_such_sub", "json.no_such_sub"),
    ],
)
def test_a_missing_module(module: str, missing: str, capsys: pytest.CaptureFixture[str]) -> None:
    text = _one_error_line(["plugins", "--plugin", module], capsys)
    assert text.startswith(f"tamp-chairs: error: {module}: no module named {missing!r}")


def test_a_dotted_module_that_raises_names_its_file_and_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    plug = _dotted_package(
        tmp_path, monkeypatch, "broken_pkg_test", "x = 1\nraise RuntimeError('boom')\n"
    )
    text = _one_error_line(["plugins", "--plugin", "broken_pkg_test.plug"], capsys)
    assert text == (
        f"tamp-chairs: error: {plug}:2: import failed: RuntimeError: boom "
        "(plugin broken_pkg_test.plug)"
    )
    assert "broken_pkg_test.plug" not in sys.modules


def test_solve_and_experiment_report_a_broken_plugin_the_same_way(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    mod = tmp_path / "broken.py"
    mod.write_text("raise ValueError('boom')\n")
    school = str(ROOT / "domains" / "school.yaml")
    text = _one_error_line(["solve", school, "--no-verify", "--plugin", str(mod)], capsys)
    assert text == f"tamp-chairs: error: {mod}:1: import failed: ValueError: boom"


# --- entry points ---------------------------------------------------------------------------


@pytest.fixture
def entry_points(monkeypatch: pytest.MonkeyPatch) -> Iterator[Callable[..., None]]:
    """Add entry points (``name``, ``value``, ``group``) to the installed ones."""
    real = metadata.entry_points
    added: list[metadata.EntryPoint] = []

    def fake(**kw: str) -> list[metadata.EntryPoint]:
        return [*real(**kw), *(ep for ep in added if ep.group == kw.get("group"))]

    def add(name: str, value: str, group: str = "tamp_chairs.planners") -> None:
        added.append(metadata.EntryPoint(name, value, group))
        registry._discovered.clear()

    monkeypatch.setattr(metadata, "entry_points", fake)
    monkeypatch.setattr(registry, "_discovered", set())
    yield add


def test_an_entry_point_that_fails_to_import_is_skipped_with_one_warning(
    entry_points: Callable[..., None],
    caplog: pytest.LogCaptureFixture,
    capsys: pytest.CaptureFixture[str],
) -> None:
    entry_points("broken_ep_test", "no_such_package_xyz:Planner")
    assert main(["plugins"]) == 0
    out, err = capsys.readouterr()
    assert "similarity" in out and "Traceback" not in out + err
    (warning,) = [r for r in caplog.records if "broken_ep_test" in r.getMessage()]
    assert warning.levelname == "WARNING" and warning.exc_info is None
    assert "\n" not in warning.getMessage()
    assert "No module named 'no_such_package_xyz'" in warning.getMessage()


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (
            "json:JSONDecoder",
            "JSONDecoder is not a subclass of tamp_chairs.planning.base.BasePlanner",
        ),
        ("json:dumps", "json:dumps is a function, not a class or module"),
        ("clash_ep_test:Clash", "planner 'similarity' is already registered"),
    ],
)
def test_an_entry_point_that_registers_a_bad_plugin_is_one_line(
    value: str,
    message: str,
    entry_points: Callable[..., None],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    (tmp_path / "clash_ep_test.py").write_text(
        "from tamp_chairs.planning import SimilarityPlanner\n"
        "class Clash(SimilarityPlanner):\n"
        "    name = 'similarity'\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    entry_points("bad_ep_test", value)
    text = _one_error_line(["plugins"], capsys)
    assert text.startswith(
        f"tamp-chairs: error: entry point bad_ep_test = {value} (?, group tamp_chairs.planners): "
    )
    assert message in text
    with pytest.raises(PluginLoadError):  # every look-up, not only the first
        registry.known("planner")
    similarity = registry._REGISTRY["planner"]["similarity"]
    assert similarity.cls.__module__ == "tamp_chairs.planning.similarity"


# --- the example plugin ----------------------------------------------------------------------


def test_the_example_plugin_keeps_the_planner_contract(monkeypatch: pytest.MonkeyPatch) -> None:
    """The same check as plugins/potential_field/tests, so that the root test run covers it."""
    monkeypatch.syspath_prepend(str(ROOT / "plugins" / "potential_field"))
    from tamp_chairs_potential import PotentialFieldPlanner

    check_planner(PotentialFieldPlanner)
