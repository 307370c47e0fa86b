"""Serve the explorer on 127.0.0.1 (never another interface), in the foreground or a thread."""

from __future__ import annotations

import socket
import threading
import time
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from waveabsorb.beam.description import Beam

HOST = "127.0.0.1"
"""The only address the explorer listens on: the page is for this machine's user."""
DEFAULT_PORT = 8765


def bind(port: int) -> socket.socket:
    """A listening socket on 127.0.0.1:``port`` (0: a free port).

    Raises
    ------
    ValueError
        ``port`` outside 0–65535.
    OSError
        The port is taken.
    """
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"port must be in 0..65535 (got {port!r})")
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((HOST, port))
    except OSError:
        sock.close()
        raise
    sock.listen(128)
    return sock


def make_server(beam: Beam, sock: socket.socket):
    """A uvicorn server of the explorer for ``beam`` on the bound ``sock``."""
    import uvicorn

    from waveabsorb.explore.app import create_app

    port = sock.getsockname()[1]
    config = uvicorn.Config(
        create_app(beam, port), log_level="warning", access_log=False, lifespan="off"
    )
    return uvicorn.Server(config)


class BackgroundServer:
    """The explorer in a daemon thread (tests, notebooks): ``with BackgroundServer(beam) as
    url: ...``; the server is stopped on exit."""

    def __init__(self, beam: Beam, port: int = 0) -> None:
        self.sock = bind(port)
        self.port = self.sock.getsockname()[1]
        self.url = f"http://{HOST}:{self.port}"
        self.server = make_server(beam, self.sock)
        self.thread = threading.Thread(
            target=self.server.run, kwargs={"sockets": [self.sock]}, daemon=True
        )

    def __enter__(self) -> str:
        self.thread.start()
        deadline = time.monotonic() + 30
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError("the explorer's server did not start")
            time.sleep(0.02)
        return self.url

    def __exit__(self, *exc) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=10)
        self.sock.close()


def serve(
    beam: Beam, port: int = DEFAULT_PORT, *, open_browser: bool = True, announce=print
) -> None:
    """Serve the explorer on 127.0.0.1:``port`` until interrupted, opening a browser tab;
    ``announce`` is called with the page's URL once the port is bound."""
    sock = bind(port)
    url = f"http://{HOST}:{sock.getsockname()[1]}/"
    server = make_server(beam, sock)
    announce(url)
    if open_browser:
        import webbrowser

        threading.Timer(0.5, webbrowser.open, args=(url,)).start()
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()
