"""Row 16: the explorer's response times. Each page's own first requests, as a
browser sends them, timed against a warmed ``vecmech serve`` process over HTTP.

The requests are the pages' own: the system Chromium (Playwright) opens each page
and the bodies of the ``/api/...`` requests it sends before it settles are kept.
Each page's requests are then sent again, one after the other as the page sends
them, by a plain HTTP client, the answer read and parsed (what a page waits for
before it draws). The server is a fresh process, its kernels warmed (it says when
through ``GET /api/status``).
"""

from __future__ import annotations

import json
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Callable
from typing import Any

#: The pages timed, in the explorer's order.
PAGES = (
    "/projectile", "/launch", "/bounce", "/orbits", "/pendulum", "/ramp", "/charges",
    "/collisions", "/vectors", "/scenario",
)  # fmt: skip

Request = tuple[str, bytes]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _get(url: str) -> Any:
    with urllib.request.urlopen(url, timeout=60) as r:
        return json.loads(r.read())


def _post(base: str, request: Request) -> int:
    """Send one request; the answer's size (bytes), read and parsed."""
    path, body = request
    headers = {"Content-Type": "application/json", "Origin": base}
    req = urllib.request.Request(base + path, data=body, headers=headers, method="POST")
    with urllib.request.urlopen(req, timeout=600) as r:
        data = r.read()
    json.loads(data)
    return len(data)


def serve(wait_s: float = 1200.0) -> tuple[subprocess.Popen[bytes], str]:
    """A ``vecmech serve`` process and its address, once its warm-up is done."""
    port = _free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "vecmech", "serve", "--port", str(port), "--no-browser"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    base = f"http://127.0.0.1:{port}"
    end = time.monotonic() + wait_s
    while time.monotonic() < end:
        try:
            if not _get(base + "/api/status")["compiling"]:
                return proc, base
        except OSError:
            pass
        time.sleep(0.5)
    proc.kill()
    raise RuntimeError(f"the explorer was still warming up after {wait_s:g} s")


def page_requests(base: str) -> dict[str, list[Request]]:
    """Each page's ``POST /api/...`` requests on opening, in the order sent."""
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise RuntimeError("row 16 needs the system Chromium (apt-get install chromium)")
    out: dict[str, list[Request]] = {}
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, headless=True, args=["--no-sandbox"])
        for path in PAGES:
            page = browser.new_page(viewport={"width": 1300, "height": 800})
            sent: list[Request] = []
            page.on("request", lambda r, sent=sent: _keep(r, sent))
            page.goto(base + path)
            page.wait_for_load_state("networkidle")
            page.wait_for_timeout(500)
            out[path] = sent
            page.close()
        browser.close()
    return out


def _keep(request: Any, sent: list[Request]) -> None:
    path = request.url.split("://", 1)[1].split("/", 1)[1]
    if request.method == "POST" and path.startswith("api/"):
        sent.append(("/" + path, request.post_data_buffer or b""))


def bench_explorer(repeats: int, row: Callable[..., None]) -> None:
    """Row 16: each page's first requests, ``repeats`` times round robin (after
    one warm-up of each), on a warmed server."""
    proc, base = serve()
    try:
        asked = page_requests(base)
        pages = [p for p in PAGES if asked[p]]
        size = {p: sum(_post(base, r) for r in asked[p]) for p in pages}  # (warm-up)
        times: dict[str, list[float]] = {p: [] for p in pages}
        for _ in range(repeats):
            for p in pages:
                t = time.perf_counter()
                for r in asked[p]:
                    _post(base, r)
                times[p].append(time.perf_counter() - t)
    finally:
        proc.terminate()
        proc.wait(30)
    for p in pages:
        what = ", ".join(sorted({path for path, _ in asked[p]}))
        row(
            f"16. explorer {p}: its first requests",
            "vecmech serve",
            times[p],
            note=f"{len(asked[p])} x {what}, answers {size[p] / 1e3:.0f} kB",
        )
