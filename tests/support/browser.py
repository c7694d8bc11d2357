"""Headless Chromium, driven over the DevTools protocol on a pipe (standard library only), to
look at pages the way a person would: open ``plan.html``, wait for the scene, take
screenshots.  Test support, not part of the package: used by ``tests/test_browser.py`` and
``scripts/screenshot_html.py``.

Chromium is started with ``--remote-debugging-pipe``: it reads protocol commands on file
descriptor 3 and answers on 4, one JSON message per NUL-terminated chunk, so no port and no
websocket client is needed.  The network is off: host names resolve nowhere, every proxy
request goes to a closed port, and the page is emulated offline; :attr:`Page.requests` lists
every URL the page asked for, so a test can check that nothing left the machine.

Typical use::

    with HeadlessChromium() as browser:
        page = browser.open("file:///.../plan.html#t=100", ready="document.body.dataset.tampReady")
        page.screenshot("shot.png")
"""

from __future__ import annotations

import base64
import contextlib
import json
import logging
import os
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

from tamp_chairs.closing import Closing

__all__ = ["BrowserError", "HeadlessChromium", "Page", "find_chromium"]

log = logging.getLogger(__name__)

_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome")

_FLAGS = (
    "--headless",
    "--no-sandbox",  # we may run as root (CI); the page is our own file
    "--disable-gpu",
    "--use-angle=swiftshader",  # WebGL on the CPU
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--no-default-browser-check",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-dev-shm-usage",
    "--mute-audio",
    "--hide-scrollbars",
)
# network off: no name resolves, every connection (loopback included, unless allowed) goes to a
# closed local port
_OFFLINE = ("--proxy-server=127.0.0.1:9",)


class BrowserError(RuntimeError):
    """Chromium could not be started, did not answer, or the page failed."""


def find_chromium() -> str | None:
    """The path of a Chromium (or Chrome) binary: ``$CHROMIUM`` if set, else the first of
    chromium, chromium-browser, google-chrome… on ``PATH``; ``None`` when there is none."""
    env = os.environ.get("CHROMIUM")
    if env:
        return env if Path(env).is_file() else shutil.which(env)
    for name in _CANDIDATES:
        found = shutil.which(name)
        if found:
            return found
    return None


class HeadlessChromium(Closing):
    """One headless Chromium process with a fresh, empty profile; a context manager (closing
    ends the process and removes the profile).

    Args:
        binary: the browser binary (default: :func:`find_chromium`).
        timeout: how long to wait for any one answer [s].
        allow_loopback: let pages reach servers on 127.0.0.1 (a live viewer); every other
            address stays unreachable.
    """

    def __init__(
        self, binary: str | None = None, *, timeout: float = 30.0, allow_loopback: bool = False
    ) -> None:
        binary = binary or find_chromium()
        if binary is None:
            raise BrowserError("no chromium binary found (install Debian's chromium package)")
        self.timeout = timeout
        self._profile = tempfile.mkdtemp(prefix="tamp-chromium-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()

        def child_fds() -> None:  # runs in the child: the pipe ends become fds 3 and 4
            # (through fresh copies, so that neither end is overwritten or left close-on-exec)
            read_end, write_end = os.dup(to_browser_r), os.dup(from_browser_w)
            os.dup2(read_end, 3)
            os.dup2(write_end, 4)

        if allow_loopback:
            offline = ["--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1"]
            offline.append("--proxy-bypass-list=127.0.0.1")
        else:
            offline = ["--host-resolver-rules=MAP * ~NOTFOUND", "--proxy-bypass-list=<-loopback>"]
        self.offline = not allow_loopback
        args = [
            binary,
            *_FLAGS,
            *_OFFLINE,
            *offline,
            f"--user-data-dir={self._profile}",
            "--remote-debugging-pipe",
        ]
        try:
            self.proc = subprocess.Popen(
                [*args, "about:blank"],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                preexec_fn=child_fds,  # only dup2, before exec
                close_fds=False,  # (closing runs after preexec_fn); Python's fds are not inherited
                start_new_session=True,
            )
        except OSError as exc:
            shutil.rmtree(self._profile, ignore_errors=True)
            raise BrowserError(f"cannot start {binary}: {exc}") from exc
        finally:
            os.close(to_browser_r)
            os.close(from_browser_w)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict[str, Any]] = []
        log.debug("chromium pid %d (%s)", self.proc.pid, binary)

    # -- protocol ------------------------------------------------------------------------------
    def send(
        self, method: str, params: dict[str, Any] | None = None, session: str | None = None
    ) -> Any:
        """Send one protocol command and return its ``result``; events that arrive meanwhile
        are kept in :attr:`events`.

        Raises:
            BrowserError: the command failed, or no answer within ``timeout``.
        """
        self._next_id += 1
        msg: dict[str, Any] = {"id": self._next_id, "method": method, "params": params or {}}
        if session is not None:
            msg["sessionId"] = session
        os.write(self._to_browser, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._read(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise BrowserError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def _read(self, deadline: float) -> dict[str, Any]:
        import select

        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError(f"chromium did not answer within {self.timeout:g} s")
            ready, _, _ = select.select([self._from_browser], [], [], left)
            if not ready:
                continue
            chunk = os.read(self._from_browser, 1 << 20)
            if not chunk:
                raise BrowserError(f"chromium exited (status {self.proc.poll()})")
            self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        data: dict[str, Any] = json.loads(raw)
        return data

    # -- pages ---------------------------------------------------------------------------------
    def open(
        self,
        url: str,
        *,
        width: int = 1280,
        height: int = 800,
        ready: str | None = None,
        ready_timeout: float = 30.0,
    ) -> Page:
        """Open ``url`` in a new tab of ``width`` x ``height`` CSS pixels (offline) and wait
        until the JavaScript expression ``ready`` is truthy (default: the load event).

        Raises:
            BrowserError: ``ready`` did not become true within ``ready_timeout`` [s].
        """
        target = self.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.send("Target.attachToTarget", {"targetId": target, "flatten": True})[
            "sessionId"
        ]
        page = Page(self, session, target)
        for method in ("Page.enable", "Runtime.enable", "Network.enable"):
            self.send(method, session=session)
        if self.offline:
            self.send(
                "Network.emulateNetworkConditions",
                {"offline": True, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1},
                session=session,
            )
        self.send(
            "Emulation.setDeviceMetricsOverride",
            {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
            session=session,
        )
        self.send("Page.navigate", {"url": url}, session=session)
        page.wait_for(ready or "document.readyState === 'complete'", ready_timeout)
        return page

    def close(self) -> None:
        """End the browser and remove its profile (idempotent)."""
        if self.proc.poll() is None:
            with contextlib.suppress(BrowserError, OSError):
                os.write(
                    self._to_browser,
                    json.dumps({"id": 0, "method": "Browser.close"}).encode() + b"\0",
                )
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(self.proc.pid, 9)
                self.proc.wait(timeout=5)
        for fd in (self._to_browser, self._from_browser):
            with contextlib.suppress(OSError):
                os.close(fd)
        self._to_browser = self._from_browser = -1
        shutil.rmtree(self._profile, ignore_errors=True)


class Page:
    """A tab of a :class:`HeadlessChromium`."""

    def __init__(self, browser: HeadlessChromium, session: str, target: str) -> None:
        self.browser, self.session, self.target = browser, session, target

    def evaluate(self, expression: str) -> Any:
        """The value of the JavaScript ``expression`` (awaited if it is a promise).

        Raises:
            BrowserError: the expression threw.
        """
        result = self.browser.send(
            "Runtime.evaluate",
            {"expression": expression, "returnByValue": True, "awaitPromise": True},
            session=self.session,
        )
        if "exceptionDetails" in result:
            details = result["exceptionDetails"]
            text = details.get("exception", {}).get("description") or details.get("text")
            raise BrowserError(f"{expression!r} threw: {text}")
        return result.get("result", {}).get("value")

    def wait_for(self, expression: str, timeout: float = 30.0, poll: float = 0.1) -> Any:
        """Poll the JavaScript ``expression`` until it is truthy; return its value.

        Raises:
            BrowserError: still falsy after ``timeout`` [s] (the message carries the page's
                console errors and exceptions, if any).
        """
        deadline = time.monotonic() + timeout
        while True:
            with contextlib.suppress(BrowserError):
                value = self.evaluate(
                    f"(() => {{ try {{ return {expression}; }} catch (e) {{ return null; }} }})()"
                )
                if value:
                    return value
            if time.monotonic() > deadline:
                raise BrowserError(
                    f"{expression!r} not true after {timeout:g} s; page errors: {self.errors()}"
                )
            time.sleep(poll)

    def screenshot(self, path: str | Path | None = None) -> bytes:
        """A PNG of the viewport (written to ``path`` too when given)."""
        data = self.browser.send("Page.captureScreenshot", {"format": "png"}, session=self.session)[
            "data"
        ]
        png = base64.b64decode(data)
        if path is not None:
            Path(path).write_bytes(png)
        return png

    @property
    def requests(self) -> list[str]:
        """Every URL this page requested so far (from ``Network.requestWillBeSent``)."""
        return [
            e["params"]["request"]["url"]
            for e in self.browser.events
            if e.get("method") == "Network.requestWillBeSent" and e.get("sessionId") == self.session
        ]

    def errors(self) -> list[str]:
        """Uncaught exceptions and console errors of this page so far."""
        out: list[str] = []
        for e in self.browser.events:
            if e.get("sessionId") != self.session:
                continue
            if e.get("method") == "Runtime.exceptionThrown":
                d = e["params"]["exceptionDetails"]
                out.append(str(d.get("exception", {}).get("description") or d.get("text")))
            elif (
                e.get("method") == "Runtime.consoleAPICalled" and e["params"].get("type") == "error"
            ):
                out.append(
                    " ".join(str(a.get("value", a.get("description"))) for a in e["params"]["args"])
                )
        return out
