"""The meshcat server process: started on 127.0.0.1 only, and ended with whatever started it.

:func:`visualizer` gives a ``meshcat.Visualizer`` with a server process of its own, which
listens on 127.0.0.1 only (its web server and its ZMQ socket, at ports the system picks) and is
ended before the context exits.  The process runs :data:`SERVER_MAIN` (see that module for how
it binds and how it dies with its parent).  It also dies with the process that started it:
inside :func:`signals_end_the_server`, SIGTERM and SIGHUP end it before they end the process,
and if that process dies otherwise (SIGKILL, a crash) the server ends itself
(``PR_SET_PDEATHSIG`` on Linux, and a watchdog on its parent's pid).

meshcat is imported inside :func:`visualizer` only.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import os
import signal
import subprocess
import sys
import threading
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from tamp_chairs.errors import TampChairsError

__all__ = [
    "HOST",
    "SERVER_MAIN",
    "signals_end_the_server",
    "start_server",
    "stop_server",
    "visualizer",
]

log = logging.getLogger(__name__)

HOST = "127.0.0.1"
"""The only address the meshcat server listens on (web server and ZMQ socket)."""

SERVER_MAIN = Path(__file__).resolve().with_name("_server_main.py")
"""The program the server process runs, by path (``python -u -P SERVER_MAIN ...``)."""

_SERVER_START_TIMEOUT = 60.0  # how long the server process may take to report its URLs [s]
_WATCHDOG_PERIOD_MS = 250  # how often the server checks that its parent is alive [ms]


# -- signals -----------------------------------------------------------------------------------
class _Terminated(BaseException):
    """SIGTERM (or SIGHUP) turned into an exception, so that the ``finally`` blocks on the way
    out end the meshcat server; :func:`signals_end_the_server` delivers the signal again."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum: int, frame: object) -> None:
    raise _Terminated(signum)


@contextlib.contextmanager
def signals_end_the_server() -> Iterator[None]:
    """Within this context, SIGTERM and SIGHUP (where left at their default, which would end
    the process without running ``finally`` blocks) raise :class:`_Terminated`.  On the way
    out the previous handlers are restored and a signal that arrived is raised again, so the
    process still ends by it (and its exit status says so).  Outside the main thread, where
    Python cannot set handlers, it does nothing (the server still dies with the process)."""
    installed: dict[int, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for name in ("SIGTERM", "SIGHUP"):
            signum = getattr(signal, name, None)
            if signum is not None and signal.getsignal(signum) == signal.SIG_DFL:
                installed[signum] = signal.signal(signum, _raise_terminated)
    received: _Terminated | None = None
    try:
        yield
    except _Terminated as exc:
        received = exc
    finally:
        for signum, previous in installed.items():
            signal.signal(signum, previous)
    if received is not None:
        log.info("meshcat server ended on signal %d", received.signum)
        signal.raise_signal(received.signum)
        raise received  # only if the restored handler did not end the process


# -- the process -------------------------------------------------------------------------------
def start_server() -> tuple[subprocess.Popen[bytes], str]:
    """Start a meshcat server process on 127.0.0.1 (:data:`SERVER_MAIN`) and wait until it
    reports its URLs; returns the process and its ZMQ URL.

    Raises:
        TampChairsError: the server exited or did not report within
            ``_SERVER_START_TIMEOUT`` [s] (the message carries its stderr).
    """
    import meshcat

    root = os.path.dirname(os.path.dirname(os.path.abspath(meshcat.__file__)))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (root, env.get("PYTHONPATH")) if p)
    in_main_thread = threading.current_thread() is threading.main_thread()
    args = [str(os.getpid()), HOST, "1" if in_main_thread else "0", str(_WATCHDOG_PERIOD_MS)]
    proc = subprocess.Popen(
        # -P: neither the cwd nor viz/ (whose meshcat.py would hide meshcat) on sys.path
        [sys.executable, "-u", "-P", str(SERVER_MAIN), *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        start_new_session=True,  # Ctrl-C in the terminal reaches the parent only
    )
    try:
        line = _read_line(proc, _SERVER_START_TIMEOUT)
        urls = json.loads(line) if line else None
        if not isinstance(urls, dict) or not isinstance(urls.get("zmq_url"), str):
            raise TampChairsError(_server_failure(proc, line))
    except BaseException:
        stop_server(None, proc)
        raise
    log.debug("meshcat server pid %d: zmq %s, web %s", proc.pid, urls["zmq_url"], urls["web_url"])
    return proc, str(urls["zmq_url"])


def _read_line(proc: subprocess.Popen[bytes], timeout: float) -> bytes:
    """The first line ``proc`` writes on stdout (``b""`` if it closes stdout or ``timeout``
    [s] passes first).  Read in a thread: a blocking read on a pipe has no portable timeout."""
    assert proc.stdout is not None
    stdout = proc.stdout
    lines: list[bytes] = []
    reader = threading.Thread(target=lambda: lines.append(stdout.readline()), daemon=True)
    reader.start()
    reader.join(timeout)
    return lines[0] if lines else b""


def _server_failure(proc: subprocess.Popen[bytes], line: bytes) -> str:
    """Why the server did not start, in one message (ends the process to read its stderr)."""
    if proc.poll() is None:
        proc.kill()
        what = f"did not report its URLs within {_SERVER_START_TIMEOUT:g} s"
    else:
        what = f"exited with status {proc.returncode}"
    assert proc.stderr is not None
    proc.wait()
    err = proc.stderr.read().decode("utf-8", "replace").strip().splitlines()
    said = line.decode("utf-8", "replace").strip()
    detail = "; ".join(x for x in (said, *err[-3:]) if x)
    return f"the meshcat server {what}" + (f": {detail}" if detail else "")


def stop_server(vis: Any, proc: subprocess.Popen[bytes]) -> None:
    """Close the ZMQ socket (if ``vis``) and end the server process group (the server was
    started in a session of its own): SIGTERM, then SIGKILL after 5 s; wait for it so that no
    zombie is left."""
    if vis is not None:
        with contextlib.suppress(Exception):
            vis.window.zmq_socket.close(linger=0)
    if proc.poll() is None:
        _signal_group(proc, signal.SIGTERM)
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            _signal_group(proc, getattr(signal, "SIGKILL", signal.SIGTERM))
            proc.wait(timeout=5)
    for stream in (proc.stdout, proc.stderr):
        if stream is not None:
            stream.close()
    log.debug("meshcat server pid %d ended (%s)", proc.pid, proc.returncode)


def _signal_group(proc: subprocess.Popen[bytes], signum: int) -> None:
    """Send ``signum`` to the process group ``proc`` leads (to ``proc`` where there are no
    process groups)."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        if hasattr(os, "killpg"):
            os.killpg(proc.pid, signum)
        else:  # pragma: no cover - Windows
            proc.send_signal(signum)


# -- the visualiser ----------------------------------------------------------------------------
@contextlib.contextmanager
def visualizer(*, handle_signals: bool = True) -> Iterator[Any]:
    """A ``meshcat.Visualizer`` with its own server process on 127.0.0.1 only (web server and
    ZMQ socket); the process is ended (and waited for) when the context exits, whatever
    happened inside.  With ``handle_signals``, SIGTERM and SIGHUP inside the context end the
    server before the process ends (:func:`signals_end_the_server`; a caller whose context
    is not lexical, as :class:`~tamp_chairs.viz.live.LiveViewer`, passes ``False``).  If the
    process dies anyway (SIGKILL, a crash), the server ends itself (see :data:`SERVER_MAIN`).

    Raises:
        ImportError: meshcat is not installed.
        TampChairsError: the server did not start (:func:`start_server`).
    """
    try:
        with warnings.catch_warnings():  # its server module imports a deprecated pyzmq module
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
    except ImportError as exc:  # pragma: no cover - meshcat is a dependency
        raise ImportError(f"the meshcat viewer needs the meshcat package: {exc}") from exc
    signals = signals_end_the_server() if handle_signals else contextlib.nullcontext()
    with signals:
        proc, zmq_url = start_server()
        vis: Any = None
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL
                vis = meshcat.Visualizer(zmq_url=zmq_url)
            vis.window.server_proc = proc
            log.debug("meshcat server pid %d at %s", proc.pid, vis.url())
            yield vis
        finally:
            stop_server(vis, proc)
