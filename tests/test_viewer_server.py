"""The meshcat server behind the live viewer: it listens on 127.0.0.1 only, and it dies with
the process that started it (SIGTERM, SIGINT, SIGKILL; also when started from a thread that
has since ended).  Linux only: the tests read /proc."""

from __future__ import annotations

import contextlib
import os
import queue
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tamp_chairs import load_domain, solve
from tamp_chairs.domain import Domain
from tamp_chairs.plan import Plan
from tamp_chairs.viz.server import SERVER_MAIN
from tests.conftest import TINY

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux)")

ROOT = Path(__file__).resolve().parents[1]
SERVER_MARK = os.fsencode(SERVER_MAIN)  # in the server process's command line


@pytest.fixture(scope="module")
def tiny_plan(tmp_path_factory: pytest.TempPathFactory) -> tuple[Domain, Plan, Path]:
    """The tiny room solved once for the module: (domain, plan, plan.json)."""
    root = tmp_path_factory.mktemp("viewer_server")
    (root / "tiny.yaml").write_text(TINY)
    out = root / "run"
    result = solve(root / "tiny.yaml", out_dir=out, html=False)
    assert result.success
    plan = Plan.load(out / "plan.json")
    return load_domain(root / "tiny.yaml", seed=plan.seed), plan, out / "plan.json"


# -- /proc helpers ------------------------------------------------------------------------------
def _stat(pid: int) -> tuple[str, int] | None:
    """(state, ppid) of ``pid``, ``None`` when there is no such process."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return fields[0], int(fields[1])


def _gone(pid: int, timeout: float) -> bool:
    """Whether ``pid`` has ended (no process, or a zombie nobody reaped yet) within
    ``timeout`` [s]."""
    deadline = time.monotonic() + timeout
    while True:
        st = _stat(pid)
        if st is None or st[0] in ("Z", "X"):
            return True
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)


def _servers_of(parent: int) -> list[int]:
    """Pids of meshcat server processes whose parent is ``parent``."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        st = _stat(int(entry.name))
        try:
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        if st is not None and st[1] == parent and SERVER_MARK in cmdline:
            pids.append(int(entry.name))
    return pids


def _address(hex_address: str) -> str:
    """A /proc/net/tcp{,6} address (host-order 32-bit words in hex) as text."""
    words = [int(hex_address[i : i + 8], 16) for i in range(0, len(hex_address), 8)]
    raw = struct.pack(f"={len(words)}I", *words)
    return socket.inet_ntop(socket.AF_INET if len(raw) == 4 else socket.AF_INET6, raw)


def _listening(pid: int) -> list[tuple[str, int]]:
    """(address, port) of every TCP socket (IPv4 and IPv6) that ``pid`` listens on."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        with contextlib.suppress(OSError):
            target = os.readlink(fd)
            if target.startswith("socket:["):
                inodes.add(target[len("socket:[") : -1])
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with contextlib.suppress(FileNotFoundError):
            for row in Path(table).read_text().splitlines()[1:]:
                cols = row.split()
                local, state, inode = cols[1], cols[3], cols[9]
                if state == "0A" and inode in inodes:  # 0A: LISTEN
                    address, port = local.rsplit(":", 1)
                    found.append((_address(address), int(port, 16)))
    return found


def _outside_address() -> str | None:
    """An address of this machine that is not loopback (``None`` if it has none): the
    source address of a route out (a UDP ``connect`` sends nothing)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("10.255.255.255", 1))
            address = str(s.getsockname()[0])
        except OSError:
            return None
    return None if address.startswith("127.") or address == "0.0.0.0" else address


# -- a viewer in a child process -----------------------------------------------------------------
class _Child:
    """A child process and the lines it writes (stdout and stderr together)."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        self.proc, self.pid = proc, proc.pid
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        with self.proc.stdout as stdout:  # closed at the end of the output
            for line in stdout:
                self.lines.put(line)

    def wait_for(self, text: str, timeout: float) -> None:
        """Wait until a line containing ``text`` has come (fails after ``timeout`` [s])."""
        deadline = time.monotonic() + timeout
        while not any(text in x for x in self.seen):
            try:
                self.seen.append(self.lines.get(timeout=max(0.0, deadline - time.monotonic())))
            except queue.Empty:
                pytest.fail(f"no {text!r} within {timeout} s; output: {''.join(self.seen)}")


@contextlib.contextmanager
def _process(args: list[str], ready: str, timeout: float = 15.0) -> Iterator[_Child]:
    """Run ``python ARGS`` (SIGINT at its default, so Python turns it into KeyboardInterrupt)
    until it writes a line containing ``ready``; the process is killed on the way out if it
    is still running."""
    proc = subprocess.Popen(
        [sys.executable, *args],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        child = _Child(proc)
        child.wait_for(ready, timeout)
        yield child
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()


def _view_command(plan_json: Path) -> list[str]:
    return ["-m", "tamp_chairs.cli", "-v", "view", str(plan_json), "--duration", "60"]


def _the_server(parent: int) -> int:
    servers = _servers_of(parent)
    assert len(servers) == 1, servers
    assert len(_listening(servers[0])) == 2  # the web server and the ZMQ socket
    return servers[0]


# -- tests ---------------------------------------------------------------------------------------
def test_server_listens_on_loopback_only(tiny_plan: tuple[Domain, Plan, Path]) -> None:
    """Every socket the server listens on is bound to 127.0.0.1 (none on 0.0.0.0 or ::), the
    web server and the ZMQ socket among them; from an outside address nothing answers."""
    from tamp_chairs.viz import LiveViewer

    domain, plan, _ = tiny_plan
    with LiveViewer(domain, plan) as viewer:
        sockets = _listening(viewer.server.pid)
        web_port = int(viewer.url.split(":")[2].split("/")[0])
        zmq_port = int(viewer.vis.window.zmq_url.rsplit(":", 1)[1])
        assert sorted(port for _, port in sockets) == sorted([web_port, zmq_port])
        assert {address for address, _ in sockets} == {"127.0.0.1"}
        outside = _outside_address()
        if outside is not None:
            for port in (web_port, zmq_port):
                with pytest.raises(OSError), socket.create_connection((outside, port), 2):
                    pass


def test_view_leaves_the_signal_handlers_as_they_were(
    tiny_plan: tuple[Domain, Plan, Path],
) -> None:
    from tamp_chairs.viz import view

    domain, plan, _ = tiny_plan
    before = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)}
    view(domain, plan, block=True, duration=0.1)
    assert {s: signal.getsignal(s) for s in before} == before


_VIEW = """
import logging, sys
from tamp_chairs.viz.meshcat import view_file
logging.basicConfig(level=logging.INFO)
view_file(sys.argv[1], duration=60)
"""


def test_sigterm_to_view_ends_the_server_then_the_process(
    tiny_plan: tuple[Domain, Plan, Path],
) -> None:
    """SIGTERM (at its default) to a process in :func:`view`: the server is ended first, then
    the signal ends the process as it would have (its status says so)."""
    with _process(["-c", _VIEW, str(tiny_plan[2])], ready="closing in 60 s") as child:
        server = _the_server(child.pid)
        child.proc.send_signal(signal.SIGTERM)
        assert child.proc.wait(timeout=10) == -signal.SIGTERM
        assert _gone(server, timeout=3)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_signal_to_the_view_command_ends_the_server(
    tiny_plan: tuple[Domain, Plan, Path], signum: signal.Signals
) -> None:
    """SIGTERM or SIGINT (Ctrl-C) to ``tamp-chairs view``: the command ends (its exit status
    is the CLI's business) and the server with it."""
    with _process(_view_command(tiny_plan[2]), ready="closing in 60 s") as child:
        server = _the_server(child.pid)
        child.proc.send_signal(signum)
        child.proc.wait(timeout=10)
        assert _gone(server, timeout=3)


def test_sigkill_to_view_ends_the_server(tiny_plan: tuple[Domain, Plan, Path]) -> None:
    """A parent that dies without cleaning up (SIGKILL, a crash) takes the server along."""
    with _process(_view_command(tiny_plan[2]), ready="closing in 60 s") as child:
        server = _the_server(child.pid)
        child.proc.kill()
        child.proc.wait(timeout=10)
        assert _gone(server, timeout=3)


_FROM_A_THREAD = """
import sys, threading, time
from tamp_chairs import load_domain
from tamp_chairs.plan import Plan
from tamp_chairs.viz import LiveViewer
plan = Plan.load(sys.argv[1])
domain = load_domain(plan.domain_file, seed=plan.seed)
viewers = []
starter = threading.Thread(target=lambda: viewers.append(LiveViewer(domain, plan)))
starter.start()
starter.join()
print("server", viewers[0].server.pid, flush=True)
time.sleep(60)
"""


def test_server_started_from_a_thread_outlives_it_and_dies_with_the_process(
    tiny_plan: tuple[Domain, Plan, Path],
) -> None:
    """Started from a thread that then ends, the server stays up (the parent-death signal
    follows the thread, so it is not used there); when the process is killed, the server's
    watchdog ends it."""
    with _process(["-c", _FROM_A_THREAD, str(tiny_plan[2])], ready="server ") as child:
        server = _the_server(child.pid)
        time.sleep(1.0)  # the starting thread has ended
        assert not _gone(server, timeout=0)
        child.proc.kill()
        child.proc.wait(timeout=10)
        assert _gone(server, timeout=3)
