"""The meshcat server process on 127.0.0.1 (run by :func:`tamp_chairs.viz.server.start_server`).

    python -u -P .../tamp_chairs/viz/_server_main.py PARENT_PID HOST PDEATHSIG WATCHDOG_MS

It is run by path, not as ``-m tamp_chairs...``: it imports meshcat's server only (tornado,
pyzmq), not tamp_chairs, so it starts in about half the time.  ``-P`` keeps this file's folder
off ``sys.path`` (its ``meshcat.py`` would hide the meshcat package); :func:`main` drops that
folder too, in case it is run without ``-P``.  Standard library imports only at the top.

meshcat's own launcher binds the web server on every interface (``app.listen(port)``), so this
one runs meshcat's bridge with a ``listen`` that binds ``HOST`` only, and the ZMQ socket on
``HOST`` at a port the system picks.  It dies with its parent: by ``PR_SET_PDEATHSIG`` on Linux
(when ``PDEATHSIG`` is ``1``: only a parent's main thread lives as long as the process), and on
any POSIX system by a watchdog that stops the server once it has been reparented (checked every
``WATCHDOG_MS`` [ms]).  It reports ``{"zmq_url": ..., "web_url": ...}`` as one JSON line on
stdout, then sends its own output to /dev/null (nobody reads the pipes after start-up, and a
full pipe would block it).
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import sys
import warnings
from typing import Any


def _die_with_parent(parent: int, pdeathsig: bool) -> None:
    """Ask Linux for SIGTERM when the parent's thread that started us ends (if
    ``pdeathsig``); exit at once if ``parent`` [pid] has already died."""
    if pdeathsig and sys.platform.startswith("linux"):
        pr_set_pdeathsig = 1
        ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, signal.SIGTERM, 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the line above
        sys.exit(0)


def _loopback_bridge(host: str) -> Any:
    """meshcat's ZMQ-websocket bridge with its web server and ZMQ socket on ``host`` only, at
    ports the system picks (``zmq_url`` and ``web_url`` set to what was bound)."""
    import tornado.httpserver
    import tornado.netutil
    import zmq
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):  # type: ignore[misc]
        bound_port: int

        def make_app(self) -> Any:
            app = super().make_app()

            def listen(port: int, **kwargs: Any) -> None:
                sockets = tornado.netutil.bind_sockets(port, address=host)
                tornado.httpserver.HTTPServer(app, **kwargs).add_sockets(sockets)
                self.bound_port = sockets[0].getsockname()[1]

            app.listen = listen
            return app

    bridge = LoopbackBridge(zmq_url=f"tcp://{host}:*", host=host, port=0)
    bridge.zmq_url = bridge.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
    bridge.fileserver_port = bridge.bound_port
    bridge.web_url = f"http://{host}:{bridge.bound_port}/static/"
    return bridge


def main(argv: list[str]) -> None:
    """Serve until the parent dies or the process is signalled; ``argv``: PARENT_PID, HOST,
    PDEATHSIG (``1`` or ``0``), WATCHDOG_MS [ms]."""
    parent, host, pdeathsig = int(argv[0]), argv[1], argv[2] == "1"
    _die_with_parent(parent, pdeathsig)
    here = os.path.dirname(os.path.abspath(__file__))  # never import viz/meshcat.py as meshcat
    sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != here]
    warnings.simplefilter("ignore", DeprecationWarning)
    import tornado.ioloop

    bridge = _loopback_bridge(host)

    def watchdog() -> None:
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(watchdog, int(argv[3])).start()
    print(json.dumps({"zmq_url": bridge.zmq_url, "web_url": bridge.web_url}), flush=True)
    null = os.open(os.devnull, os.O_WRONLY)
    os.dup2(null, 1)
    os.dup2(null, 2)
    bridge.run()
    os._exit(0)


if __name__ == "__main__":
    main(sys.argv[1:])
