"""Hostile and careless inputs at the CLI: each ends in one clear line and the documented exit
status, never a traceback, and nothing half-written.

The classes follow the hardening issue: plugins, ids, tracebacks where one line is promised,
inputs judged instead of rejected, outputs, and limits (the plan format, the viewer and the
limits have their own files: test_plan_format.py, test_viewer_server.py, test_limits.py).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tamp_chairs.cli import main

from .conftest import DOMAINS, ROOT, TINY, arranged_tiny


def _run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    """Exit status and stderr of the CLI; asserts stderr is at most one line, no traceback."""
    rc = main(list(argv))
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    assert err.count("\n") <= 1, err
    return rc, err


def _write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    return p


def _solve_arranged(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, out: Path, *extra: str
) -> tuple[int, str]:
    """``solve`` of the arranged tiny room into ``out`` (no physics, no HTML)."""
    domain = str(arranged_tiny(tmp_path))
    return _run(capsys, "solve", domain, "--no-verify", "--no-html", "--out", str(out), *extra)


# -- 1. ids cannot hide one another -----------------------------------------------------------

ID_CASES = [
    (
        "chair named like a table",
        TINY.replace("{id: c0, pose: [1.5, 3.8, 30]}", "{id: T0, pose: [1.5, 3.8, 30]}"),
        ["chairs[0]", "already the id of a table"],
    ),
    (
        "table named like a wall",
        TINY.replace("id: T0", "id: wall_west").replace("assignment: auto", "assignment: auto"),
        ["tables[0]", "name of a wall"],
    ),
    (
        "chair named like a wall",
        TINY.replace("{id: c0,", "{id: wall_north,"),
        ["chairs[0]", "already the id of a wall"],
    ),
    (
        "duplicate slot ids",
        TINY.replace(
            "slots: [{side: front}]",
            "slots: [{id: s, side: front, offset: -0.3}, {id: s, side: front, offset: 0.3}]",
        ),
        ["tables[0]", "duplicate slot id 's'"],
    ),
    (
        "robot start outside the room",
        TINY.replace("start: [5.0, 4.2, 180]", "start: [7.5, 4.2, 180]"),
        ["robot.start", "not inside the room"],
    ),
    (
        "robot start half through a wall",
        TINY.replace("start: [5.0, 4.2, 180]", "start: [5.9, 4.2, 0]"),
        ["robot.start", "not inside the room"],
    ),
]


@pytest.mark.parametrize(
    ("text", "fragments"), [c[1:] for c in ID_CASES], ids=[c[0] for c in ID_CASES]
)
def test_ids_and_the_robot_start_are_checked_at_the_door(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, fragments: list[str]
) -> None:
    path = _write(tmp_path, "room.yaml", text)
    rc, err = _run(capsys, "validate", str(path))
    assert rc == 2
    assert str(path) in err
    for frag in fragments:
        assert frag in err, (frag, err)


# -- 2. one line where a traceback was ---------------------------------------------------------

CONFIG_CASES = [
    ("float tag on a word", "time_limit_s: !!float abc\n", "time_limit_s"),
    ("python tag", "planner: !!python/object/apply:os.system [echo hi]\n", "planner"),
    ("python name tag", "scorer: !!python/name:os.system\n", "scorer"),
    ("integer too large for a float", "time_limit_s: 1" + "0" * 400 + "\n", "number too large"),
    ("typed tuple", "motion: {arranged_tolerance: [foo, bar]}\n", "arranged_tolerance[0]"),
    ("tuple of the wrong length", "motion: {arranged_tolerance: [0.1]}\n", "arranged_tolerance"),
    ("options not a mapping", "planner_options: 3\n", "planner_options"),
    ("unknown key", "planer: ompl\n", "unknown key"),
    ("unknown planner", "planner: nope\n", "unknown planner 'nope'"),
    ("wholebody options of no solver", "wholebody: nope\n", "unknown wholebody"),
    ("NaN", "time_limit_s: .nan\n", "finite"),
    ("option out of its range", "planner_options: {cell: 0.2}\n", "cell must be in (0, 0.05]"),
    ("option not one of", "planner_options: {fallback: rrt}\n", "fallback must be one of"),
    ("nested option", "planner_options: {search: {field_pool: 0}}\n", "field_pool must be"),
    ("motion option", "motion: {chair_margin: -0.01}\n", "chair_margin must be in [0, 0.2]"),
]


@pytest.mark.parametrize(
    ("text", "fragment"), [c[1:] for c in CONFIG_CASES], ids=[c[0] for c in CONFIG_CASES]
)
def test_bad_solve_configs_are_one_line_before_any_work(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, fragment: str
) -> None:
    cfg = _write(tmp_path, "config.yaml", text)
    out = tmp_path / "out"
    t0 = time.perf_counter()
    rc, err = _run(
        capsys, "solve", str(DOMAINS / "school.yaml"), "--config", str(cfg), "--out", str(out)
    )
    assert rc == 2
    assert str(cfg) in err and fragment in err, err
    assert time.perf_counter() - t0 < 10.0  # rejected at the door, not after planning
    assert not out.exists()


def test_wholebody_null_is_accepted_as_documented(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = _write(tmp_path, "config.yaml", "wholebody: null\n")
    rc, _ = _solve_arranged(capsys, tmp_path, tmp_path / "o", "--config", str(cfg))
    assert rc == 0
    report = json.loads((tmp_path / "o" / "report.json").read_text())
    assert report["complete"] is True and report["chairs_arranged"] == 1


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["solve", "DOMAIN", "--seed", "-1"], "--seed"),
        (["solve", "DOMAIN", "--seed", "x"], "--seed"),
        (["validate", "DOMAIN", "--seed", "-3"], "--seed"),
        (["experiment", "CFG", "--workers", "0"], "--workers"),
        (["view", "PLAN", "--duration", "nan"], "--duration"),
        (["solve"], "domain"),
        (["nope"], "invalid choice"),
    ],
)
def test_bad_arguments_are_one_line_with_exit_2(
    capsys: pytest.CaptureFixture[str], argv: list[str], fragment: str
) -> None:
    argv = [str(DOMAINS / "school.yaml") if a == "DOMAIN" else a for a in argv]
    with pytest.raises(SystemExit) as exc:
        main(argv)
    err = capsys.readouterr().err
    assert exc.value.code == 2
    assert err.count("\n") == 1 and "Traceback" not in err and fragment in err, err


@pytest.mark.parametrize(
    ("make", "fragment"),
    [
        (lambda p: Path("/dev/zero"), "not a regular file"),
        (lambda p: p, "is a directory"),
        (lambda p: p / "missing.yaml", "file not found"),
        (lambda p: _write(p, "bin.yaml", b"name: \xff\xfe\n"), "not UTF-8"),
        (lambda p: _write(p, "big.yaml", "# " + "x" * (1 << 21) + "\n"), "larger than the limit"),
        (lambda p: _write(p, "tab.yaml", "room:\n\t width: 3\n"), "YAML syntax error"),
        (lambda p: _write(p, "list.yaml", "- 1\n- 2\n"), "top level must be a mapping"),
    ],
    ids=["device", "folder", "missing", "non-utf8", "too large", "syntax", "not a mapping"],
)
def test_files_that_are_not_domains_are_refused_at_the_door(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], make: object, fragment: str
) -> None:
    path = make(tmp_path)  # type: ignore[operator]
    for argv in (["validate", str(path)], ["solve", str(path)], ["experiment", str(path)]):
        rc, err = _run(capsys, *argv)
        assert rc == 2 and str(path) in err and fragment in err, (argv, err)


# -- 3. inputs that were judged instead of rejected --------------------------------------------


def _layout_room(**layout: int) -> str:
    """The school room with its layout's counts replaced by ``layout``."""
    text = (DOMAINS / "school.yaml").read_text()
    for key, value in layout.items():
        lines = text.splitlines()
        lines = [ln for ln in lines if not ln.strip().startswith(f"{key}:")]
        text = "\n".join(lines).replace("  type: school", f"  type: school\n  {key}: {value}")
    return text + "\n"


@pytest.mark.parametrize(
    ("layout", "fragment"),
    [
        ({"seats_per_side": 100000}, "layout.seats_per_side"),
        ({"seats_per_side": 3}, "at most 2 chairs"),
        ({"rows": 100000}, "more than 1000 tables"),
        ({"rows": 100000, "columns": 100000}, "more than 1000 tables"),
    ],
    ids=["seats 100000", "seats 3", "rows 100000", "rows and columns 100000"],
)
def test_huge_layouts_are_rejected_quickly(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], layout: dict[str, int], fragment: str
) -> None:
    path = _write(tmp_path, "huge.yaml", _layout_room(**layout))
    t0 = time.perf_counter()
    rc, err = _run(capsys, "validate", str(path))
    assert rc == 2 and fragment in err, err
    assert time.perf_counter() - t0 < 5.0


def test_a_huge_room_is_rejected(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path, "room.yaml", TINY.replace("width: 6.0", "width: 1.0e9"))
    rc, err = _run(capsys, "validate", str(path))
    assert rc == 2 and "room.width" in err and "at most" in err


def test_more_random_chairs_than_slots_is_rejected_before_placing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = TINY.replace(
        "chairs:\n  - {id: c0, pose: [1.5, 3.8, 30]}", "chairs: {random: {count: 1000000000}}"
    )
    path = _write(tmp_path, "room.yaml", text)
    t0 = time.perf_counter()
    rc, err = _run(capsys, "validate", str(path))
    assert rc == 2 and "chairs.random.count" in err
    assert time.perf_counter() - t0 < 5.0


# -- 4. outputs ------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["file", "inside a file"])
def test_out_that_cannot_be_a_folder_fails_before_planning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], kind: str
) -> None:
    f = _write(tmp_path, "a_file", "x")
    out = f if kind == "file" else f / "sub"
    t0 = time.perf_counter()
    rc, err = _run(capsys, "solve", str(DOMAINS / "school.yaml"), "--out", str(out))
    assert rc == 2 and str(out) in err
    assert time.perf_counter() - t0 < 10.0


def test_a_used_folder_holds_the_outputs_of_one_run_only(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    for name in ("plan.html", "topview.png", ".plan.123.tmp.json"):  # stale files of an earlier run
        (out / name).write_text("stale")
    rc, _ = _solve_arranged(capsys, tmp_path, out)
    assert rc == 0
    assert sorted(p.name for p in out.iterdir()) == ["plan.json", "report.json", "topview.png"]
    assert (out / "topview.png").read_bytes()[:4] == b"\x89PNG"


def test_a_folder_with_other_files_is_refused_unless_forced(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "thesis.tex").write_text("mine")
    rc, err = _solve_arranged(capsys, tmp_path, out)
    assert rc == 2 and "--force" in err and "thesis.tex" in err
    rc, _ = _solve_arranged(capsys, tmp_path, out, "--force")
    assert rc == 0
    assert (out / "thesis.tex").read_text() == "mine" and (out / "report.json").exists()


def test_the_default_folder_name_cannot_leave_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    text = arranged_tiny(tmp_path).read_text().replace("name: tiny", "name: ../../escaped")
    path = _write(tmp_path, "evil.yaml", text)
    work = tmp_path / "work" / "deep"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    rc, _ = _run(capsys, "solve", str(path), "--no-verify", "--no-html")
    assert rc == 0
    assert (work / "runs" / "escaped-seed0" / "report.json").exists()
    assert (
        not (tmp_path / "escaped-seed0").exists()
        and not (tmp_path / "work" / "escaped-seed0").exists()
    )


def test_a_failed_write_leaves_no_torn_file_and_marks_the_report(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import tamp_chairs.viz.topview as topview

    def full_disk(domain: object, plan: object, path: Path, **kw: object) -> None:
        Path(path).write_bytes(b"\x89PNG half")
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(topview, "draw_topview", full_disk)
    out = tmp_path / "out"
    rc, err = _solve_arranged(capsys, tmp_path, out)
    assert rc == 1 and "No space left on device" in err
    assert sorted(p.name for p in out.iterdir()) == ["plan.json", "report.json"]
    report = json.loads((out / "report.json").read_text())
    assert report["complete"] is False and report["interrupted_in"] == "topview.png"
    assert report["success"] is False
    json.loads((out / "plan.json").read_text())  # whole


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_solve_prints_one_line_and_exits_130(
    tmp_path: Path, sig: signal.Signals
) -> None:
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tamp_chairs.cli",
            "solve",
            str(DOMAINS / "dense.yaml"),
            "--no-verify",
            "--out",
            str(out),
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # the default Ctrl-C in the child even where this test runs in the background (a shell
        # starts background jobs with SIGINT ignored, and Python then installs no handler)
        preexec_fn=_default_sigint,
    )
    deadline = time.monotonic() + 60
    while not out.exists() and time.monotonic() < deadline:  # the folder is made before planning
        time.sleep(0.1)
    time.sleep(1.0)
    assert proc.poll() is None, proc.communicate()
    os.kill(proc.pid, sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "tamp-chairs: interrupted", err
    assert "Traceback" not in err
    assert (
        not (out / "report.json").exists()
        or json.loads((out / "report.json").read_text())["complete"] is False
    )
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_an_interrupt_during_the_first_import_of_ompl_comes_after_the_import() -> None:
    """A SIGTERM that comes while OMPL's compiled modules are first imported (where the
    interrupt it raises aborted the process, exit -6) is delivered once the import is done."""
    from tamp_chairs.cli import _raise_interrupt
    from tamp_chairs.planning.ompl_planner import _signals_deferred

    done: list[str] = []
    previous = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        with pytest.raises(KeyboardInterrupt):
            with _signals_deferred(True):
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(0.05)
                done.append("the import")
            done.append("after it")
    finally:
        signal.signal(signal.SIGTERM, previous)
    assert done == ["the import"]


def test_plugin_errors_from_solve_name_the_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = _write(tmp_path, "bad_plugin.py", "raise RuntimeError('boom')\n")
    rc, err = _run(capsys, "solve", str(DOMAINS / "school.yaml"), "--plugin", str(bad))
    assert rc == 2 and "bad_plugin.py" in err and "boom" in err
    rc, err = _run(capsys, "plugins", "--plugin", "json")
    assert rc == 0


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        (
            "seeds: {start: 0, count: 1000000000}\nlayouts: [LAYOUT]\nplanners: [{name: a}]\n",
            "seeds.count",
        ),
        (
            "seeds: [0]\nlayouts: [{generate: school, chairs: [100000]}]\nplanners: [{name: a}]\n",
            "layouts[0].chairs[0]",
        ),
        (
            "seeds: [0]\nlayouts: [LAYOUT]\nplanners: [{name: a}]\nplugins: [/dev/zero]\n",
            "plugins[0]",
        ),
    ],
    ids=["a billion seeds", "a huge generated room", "a device as plugin"],
)
def test_experiment_files_that_ask_too_much_are_refused_at_once(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, fragment: str
) -> None:
    cfg = _write(tmp_path, "exp.yaml", text.replace("LAYOUT", str(DOMAINS / "school.yaml")))
    t0 = time.perf_counter()
    rc, err = _run(capsys, "experiment", str(cfg), "--out", str(tmp_path / "out"), "--no-progress")
    assert rc == 2 and str(cfg) in err and fragment in err, err
    assert time.perf_counter() - t0 < 10.0


def _experiment(tmp_path: Path) -> Path:
    """A valid experiment file: the school room, one seed, one planner entry."""
    text = f"seeds: [0]\nlayouts: [{DOMAINS / 'school.yaml'}]\nplanners: [{{name: a}}]\n"
    return _write(tmp_path, "exp.yaml", text)


def test_a_summary_of_nothing_is_an_input_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = _experiment(tmp_path)
    rc, err = _run(
        capsys, "experiment", str(cfg), "--out", str(tmp_path / "none"), "--summary-only"
    )
    assert rc == 2 and "no results.jsonl" in err


def test_an_experiment_out_that_is_a_file_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cfg = _experiment(tmp_path)
    f = _write(tmp_path, "a_file", "x")
    rc, err = _run(capsys, "experiment", str(cfg), "--out", str(f), "--no-progress")
    assert rc == 2 and "is a file" in err
