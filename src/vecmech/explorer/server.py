"""Serving the explorer: a uvicorn server on a socket of our own, in the foreground
(``vecmech serve``) or on a thread (tests, notebooks).

The socket is bound before the server starts, so ``port=0`` gives a free port
that is known (and printed) before the first request, and a port in use is an
error at once, not a hang.
"""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import ValidationError
from .api import LIMITS, Limits
from .app import LOCAL_HOSTS, create_app
from .warmup import WarmUp, warm_kernels

if TYPE_CHECKING:
    import uvicorn

# (warm_kernels lives in .warmup; it is named here too, where it used to be)
__all__ = ["Served", "bind", "serve", "start", "warm_kernels"]


def bind(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host:port`` (``port`` 0: any free port)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise ValidationError("--port", f"cannot listen on {host}:{port}: {exc.strerror}") from None
    sock.listen(128)
    return sock


def _server(
    sock: socket.socket, host: str, limits: Limits, warm: WarmUp | None = None
) -> uvicorn.Server:
    import uvicorn

    hosts = () if host in LOCAL_HOSTS else (host,)
    config = uvicorn.Config(
        create_app(limits, hosts, warm), log_level="warning", access_log=False, lifespan="off"
    )
    return uvicorn.Server(config)


def url_of(sock: socket.socket) -> str:
    """The address a browser opens for a listening socket."""
    host, port = sock.getsockname()[:2]
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/"


def serve(
    host: str = "127.0.0.1",
    port: int = 8000,
    open_browser: bool = True,
    say: Callable[[str], None] = print,
    limits: Limits = LIMITS,
) -> None:
    """Serve the explorer until interrupted (Ctrl-C)."""
    sock = bind(host, port)
    url = url_of(sock)
    if host not in LOCAL_HOSTS:
        say(
            f"warning: listening on {host}, not only on this machine: anyone who can reach "
            "it can run simulations here"
        )
    say(f"vecmech explorer at {url} (Ctrl-C stops it)")
    if open_browser:
        import webbrowser

        threading.Timer(0.5, webbrowser.open, args=(url,)).start()
    warm = WarmUp()
    warm.start()
    server = _server(sock, host, limits, warm)
    try:
        server.run(sockets=[sock])
    finally:
        sock.close()


@dataclass
class Served:
    """A server running on a thread: its ``url``; :meth:`stop` ends it."""

    url: str
    server: uvicorn.Server
    thread: threading.Thread

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(10)


def start(
    host: str = "127.0.0.1", port: int = 0, limits: Limits = LIMITS, warm: WarmUp | None = None
) -> Served:
    """Start the explorer on a thread and return once it accepts connections (with
    ``warm``, a warm-up whose progress it reports; it warms nothing itself)."""
    sock = bind(host, port)
    server = _server(sock, host, limits, warm)
    thread = threading.Thread(
        target=server.run,
        kwargs={"sockets": [sock]},
        name="vecmech-explorer",
        daemon=True,
    )
    thread.start()
    for _ in range(1000):
        if server.started:
            break
        thread.join(0.01)
    return Served(url_of(sock), server, thread)
