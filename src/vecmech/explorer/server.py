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
from functools import partial
from typing import TYPE_CHECKING, Literal

from ..errors import ValidationError
from .api import LIMITS, Limits
from .app import LOCAL_HOSTS, create_app

if TYPE_CHECKING:
    import uvicorn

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


def _server(sock: socket.socket, host: str, limits: Limits) -> uvicorn.Server:
    import uvicorn

    hosts = () if host in LOCAL_HOSTS else (host,)
    config = uvicorn.Config(
        create_app(limits, hosts), log_level="warning", access_log=False, lifespan="off"
    )
    return uvicorn.Server(config)


def warm_kernels(part: int = 0, parts: int = 1) -> None:
    """Load (compiling them the first time on a machine) the compiled kernels of the
    pages' runs: one particle under gravity, with or without a wind force and a
    drag, by Verlet with an exact landing or by Euler-Cromer with the chapter's
    stop rule, recorded every step (the projectile page) or at the ends (the
    launch-angle page's sweeps); a ball in a box with exact contacts, by each
    of the bouncing-ball page's methods; and the orbits page's bodies under their
    mutual gravity (one kernel for every method). Once a kernel is loaded, ``engine="auto"`` runs
    such a scenario on it (milliseconds instead of the numpy driver's tenths of
    a second); until then requests run on the numpy driver, with the same
    results. With ``parts``, only every ``parts``-th kernel from the ``part``-th
    (for workers side by side: ``vecmech warm``)."""
    for k, run in enumerate(_warm_runs()):
        if k % parts == part:
            run()


def _warm_runs() -> list[Callable[[], object]]:
    """One small run of each kernel :func:`warm_kernels` loads, not yet made."""
    import vecmech as vm
    from vecmech.engine import Problem, bodies, fan

    s = vm.System.from_arrays([[0.0, 0.0]], [[10.0, 10.0]], [1.0])
    drags: list[list[vm.Force]] = [[], [vm.LinearDrag(0.1)], [vm.QuadraticDrag(0.01)]]
    runs: tuple[tuple[str, Literal["exact", "step"], Literal["steps", "ends"]], ...] = (
        ("verlet", "exact", "steps"),
        ("euler-cromer", "step", "steps"),
        ("verlet", "exact", "ends"),
    )
    out: list[Callable[[], object]] = []
    for method, locate, record in runs:
        ground = [vm.Plane("ground", "y", 0.0, "down", terminal=True, locate=locate)]
        for wind in ([], [vm.Constant([1.0, 0.0], name="wind")]):
            for drag in drags:
                forces = [vm.UniformGravity([0.0, -9.81]), *wind, *drag]
                problem = Problem.build(
                    s, forces, method=method, dt=0.01, max_steps=1000, events=ground, record=record
                )
                out.append(partial(fan.run_fan, problem, parallel=False))
    box = vm.Box([-5.0, 0.0], [5.0, 8.0], restitution=0.85)
    for method in ("verlet", "euler-cromer", "rk4"):
        gravity = [vm.UniformGravity([0.0, -9.81])]
        problem = Problem.build(s, gravity, method=method, dt=0.03, t_end=1.0, boundary=box)
        out.append(partial(fan.run_fan, problem, parallel=False))
    pair = vm.System.from_arrays([[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0], [0.0, 1.0]], [1.0, 0.1])
    problem = Problem.build(pair, [vm.NewtonianGravity(G=1.0)], dt=0.01, max_steps=10)
    out.append(partial(bodies.run_bodies, problem))
    return out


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
    threading.Thread(target=warm_kernels, name="vecmech-warm", daemon=True).start()
    server = _server(sock, host, limits)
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


def start(host: str = "127.0.0.1", port: int = 0, limits: Limits = LIMITS) -> Served:
    """Start the explorer on a thread and return once it accepts connections."""
    sock = bind(host, port)
    server = _server(sock, host, limits)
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
