"""The explorer's web application (Starlette): pages, static assets and the JSON API.

The pages and their scripts ship inside the package (``explorer/static``) and
are read into memory when the application is made: a request never reads or
writes a file. The Host header must name this machine (or the address the
server was told to bind; in any case), which keeps other sites' pages from
reaching the API through DNS rebinding. A POST must be JSON
(``Content-Type: application/json``) and come from the explorer's own pages
(an ``Origin`` header, where there is one, naming this server; a
``Sec-Fetch-Site``, where there is one, ``same-origin`` or ``none``): any other
site's page could otherwise make the machine compute with a plain form, which a
browser sends without asking. Those are refused with a 403 before the body is
read. A request body past the size limit is refused with a 413 before it is
read whole, JSON nested too deeply with a 422; a handler that fails answers 500
(its traceback goes to the server's log, not to the page) and the server goes on.
"""

from __future__ import annotations

import json
import os
import sys
import traceback
from collections.abc import Callable
from functools import partial
from importlib import resources
from typing import Any, cast

import anyio
import anyio.to_thread
from starlette.applications import Starlette
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import JSONResponse, Response
from starlette.routing import Route
from starlette.types import ASGIApp, Receive, Scope, Send

from .api import (
    LIMITS,
    Limits,
    Stop,
    handle_run,
    handle_sweep,
    handle_validate,
    handle_vectors,
    limits_dict,
)
from .encode import encode
from .warmup import WarmUp

__all__ = ["PAGES", "create_app"]

#: The pages, by path.
PAGES = {
    "/": "index.html",
    "/projectile": "projectile.html",
    "/launch": "launch.html",
    "/bounce": "bounce.html",
    "/orbits": "orbits.html",
    "/pendulum": "pendulum.html",
    "/ramp": "ramp.html",
    "/charges": "charges.html",
    "/collisions": "collisions.html",
    "/vectors": "vectors.html",
    "/scenario": "scenario.html",
}
_TYPES = {
    ".html": "text/html; charset=utf-8",
    ".js": "text/javascript",
    ".css": "text/css",
    ".svg": "image/svg+xml",
}
#: Host names a local server answers to (its bind address is added).
LOCAL_HOSTS = ("127.0.0.1", "localhost", "::1", "[::1]")


def _assets() -> dict[str, tuple[bytes, str]]:
    """Every file of ``explorer/static`` by name, with its media type."""
    out = {}
    for entry in resources.files(__package__).joinpath("static").iterdir():
        suffix = "." + entry.name.rsplit(".", 1)[-1]
        if suffix in _TYPES:
            out[entry.name] = (entry.read_bytes(), _TYPES[suffix])
    return out


class HostCheck:
    """ASGI middleware: a request whose Host header (without its port) is not one
    of ``allowed`` is answered 400 with a JSON error, and goes no further."""

    def __init__(self, app: ASGIApp, allowed: tuple[str, ...]) -> None:
        self.app, self.allowed = app, tuple(name.lower() for name in allowed)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            headers = dict(scope["headers"])
            host = headers.get(b"host", b"").decode("latin-1")
            name = host.rsplit(":", 1)[0] if not host.endswith("]") else host
            if name.lower() not in self.allowed:
                message = f"Host {host!r} is not this server (allowed: {', '.join(self.allowed)})"
                reply = JSONResponse({"error": {"field": "host", "message": message}}, 400)
                await reply(scope, receive, send)
                return
        await self.app(scope, receive, send)


class _TooLarge(Exception):
    pass


#: ``Sec-Fetch-Site`` values of a request the explorer's own pages (or the user,
#: typing) make.
_SAME_SITE = ("same-origin", "none")


def cross_site(request: Request) -> str | None:
    """Why a POST is refused as another site's (or not JSON), or None: the body
    must be declared JSON (a plain form or text, which any page may send without
    asking the browser, is not), and an ``Origin`` or ``Sec-Fetch-Site`` header,
    where there is one, must say it comes from this server's pages."""
    media = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if media != "application/json":
        return f"the body must be sent as application/json, not {media or 'without a type'!r}"
    origin = request.headers.get("origin")
    own = f"{request.url.scheme}://{request.headers.get('host', '')}".lower()
    if origin is not None and origin.lower() != own:
        return f"requests from {origin!r} are refused: only this server's pages may call it"
    fetch = request.headers.get("sec-fetch-site")
    if fetch is not None and fetch.lower() not in _SAME_SITE:
        return f"a {fetch} request is refused: only this server's pages may call it"
    return None


async def _json_body(request: Request, limit: int) -> Any:
    """The request's JSON body, read up to ``limit`` bytes (past it: _TooLarge)."""
    declared = request.headers.get("content-length")
    if declared is not None and declared.isdigit() and int(declared) > limit:
        raise _TooLarge
    chunks, size = [], 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            raise _TooLarge
        chunks.append(chunk)
    return json.loads(b"".join(chunks) or b"null")


#: Threads for the runs and sweeps: heavy requests wait for one of these, so
#: that the light ones (validation, vectors) always find a thread of their own.
RUN_THREADS = max(2, (os.cpu_count() or 2) // 2)
#: Threads for the light requests.
LIGHT_THREADS = 4
#: How often a running request checks whether its client is still there (s).
CLIENT_POLL = 0.1


def _encoded(handler: Callable[..., tuple[int, dict[str, Any]]], *args: Any) -> Response:
    """``handler(*args)``'s answer, encoded as JSON where it is called (a worker
    thread: a large answer is not written on the event loop, and lets it run
    between its blocks, see :mod:`.encode`)."""
    status, payload = handler(*args)
    return Response(encode(payload), status, media_type="application/json")


async def _while_connected(request: Request, stop: Stop, call: Callable[[], Any], pool: Any) -> Any:
    """``call()`` on a thread of ``pool``; meanwhile, every :data:`CLIENT_POLL`
    seconds, whether the client has gone, which tells ``stop`` (the run polls it)."""
    done = anyio.Event()

    async def watch() -> None:
        while not done.is_set():
            if await request.is_disconnected():
                stop.client_gone()
                return
            with anyio.move_on_after(CLIENT_POLL):
                await done.wait()

    async with anyio.create_task_group() as group:
        group.start_soon(watch)
        try:
            return await anyio.to_thread.run_sync(call, limiter=pool)
        finally:
            done.set()


def _endpoint(
    handler: Callable[..., tuple[int, dict[str, Any]]],
    limits: Limits,
    pool: Any,
    engine: Callable[[], str] | None = None,
    stoppable: bool = False,
) -> Any:
    """The endpoint of ``handler(body, limits)``, run on a thread of ``pool``
    (with ``engine``, also the engine its run takes now; ``stoppable``, also a
    :class:`~.api.Stop` that ends the run at :attr:`Limits.seconds` or when its
    client goes: ``handler(body, limits, engine(), stop)``)."""

    async def endpoint(request: Request) -> Response:
        refused = cross_site(request)
        if refused is not None:
            return _error(403, "origin", refused)
        try:
            body = await _json_body(request, limits.body_bytes)
        except _TooLarge:
            message = f"the request body is larger than {limits.body_bytes} bytes"
            return _error(413, "limits.body_bytes", message)
        except RecursionError:
            return _error(422, "", "the body's JSON is nested too deeply")
        except (ValueError, UnicodeDecodeError):
            return _error(400, "", "the body is not JSON")
        stop = Stop(limits.seconds)
        extra = (() if engine is None else (engine(),)) + ((stop,) if stoppable else ())
        try:
            call = partial(_encoded, handler, body, limits, *extra)
            return cast(Response, await _while_connected(request, stop, call, pool))
        except RecursionError:
            return _error(422, "", "the request is nested too deeply")
        except Exception:  # a failing run must not take the server down
            traceback.print_exc(file=sys.stderr)
            return _error(500, "", "internal error: the server's log has the details")

    return endpoint


def _error(status: int, field: str, message: str) -> Response:
    return JSONResponse({"error": {"field": field, "message": message}}, status)


def create_app(
    limits: Limits = LIMITS, hosts: tuple[str, ...] = (), warm: WarmUp | None = None
) -> Starlette:
    """The explorer application; ``hosts``: Host names it answers to beside the
    local ones (the address it is bound to, when that is not local); ``warm``: the
    kernels' warm-up, whose progress ``GET /api/status`` reports and during which
    the runs take the numpy engine."""
    assets = _assets()
    runs, light = anyio.CapacityLimiter(RUN_THREADS), anyio.CapacityLimiter(LIGHT_THREADS)

    def page(name: str) -> Any:
        async def endpoint(request: Request) -> Response:
            body, media = assets[name]
            return Response(body, media_type=media)

        return endpoint

    async def static(request: Request) -> Response:
        found = assets.get(request.path_params["name"])
        if found is None:
            return Response("not found", 404, media_type="text/plain")
        return Response(found[0], media_type=found[1])

    async def get_limits(request: Request) -> Response:
        return JSONResponse(limits_dict(limits))

    async def status(request: Request) -> Response:
        return JSONResponse(warm.status() if warm is not None else {"compiling": False})

    def engine() -> str:
        return warm.engine() if warm is not None else "auto"

    async def icon(request: Request) -> Response:
        return Response(assets["favicon.svg"][0], media_type="image/svg+xml")

    routes = [Route(path, page(name)) for path, name in PAGES.items()]
    routes += [
        Route("/favicon.ico", icon),
        Route("/static/{name}", static),
        Route("/api/limits", get_limits),
        Route("/api/validate", _endpoint(handle_validate, limits, light), methods=["POST"]),
        Route("/api/status", status),
        Route(
            "/api/run",
            _endpoint(handle_run, limits, runs, engine, stoppable=True),
            methods=["POST"],
        ),
        Route(
            "/api/sweep",
            _endpoint(handle_sweep, limits, runs, engine, stoppable=True),
            methods=["POST"],
        ),
        Route("/api/vectors", _endpoint(handle_vectors, limits, light), methods=["POST"]),
    ]
    allowed = tuple(dict.fromkeys([*LOCAL_HOSTS, *hosts]))
    return Starlette(routes=routes, middleware=[Middleware(HostCheck, allowed=allowed)])
