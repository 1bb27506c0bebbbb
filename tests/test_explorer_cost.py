"""The explorer bounds what a request costs: the work it asks for, its wall-clock
time, a client that goes away, and the threads the heavy requests may take."""

from __future__ import annotations

import json
from pathlib import Path

import anyio
import pytest

from vecmech.examples import example_names, example_path
from vecmech.explorer import app as explorer_app
from vecmech.explorer.api import LIMITS, Limits, Stop, _check_size, handle_run, run_terms
from vecmech.scenario import Scenario

PENDULUM = Path(example_path("spring-pendulum")).read_text(encoding="utf-8")
#: The spring pendulum for 150 s on the numpy driver: a run of seconds, far from
#: its end when the tests below stop it.
LONG = PENDULUM.replace('t_end = "10 s"', 't_end = "150 s"').replace(
    "record_every = 10", 'record = "ends"'
)
STEPS = 150_000


def _bodies(n: int, steps: int) -> str:
    rows = "".join(
        f'[[particles]]\nname = "b{i}"\nmass = 1.0\nposition = [{i}.0, {i % 7}.0]\n'
        "velocity = [0.0, 0.0]\n"
        for i in range(n)
    )
    return (
        f'[simulation]\ndimensions = 2\nmethod = "verlet"\ndt = 0.001\nmax_steps = {steps}\n'
        f'record = "ends"\n{rows}[[forces]]\nkind = "newtonian_gravity"\nG = 1.0\n'
        "softening = 0.1\n"
    )


def test_the_work_a_request_asks_for_is_bounded_not_only_its_counts():
    # 2,000 bodies under direct gravity for 200,000 steps passed every count: an
    # hour of computing. The estimate is pairs × evaluations × steps.
    status, reply = handle_run({"scenario": _bodies(2000, 200_000)})
    assert status == 413 and reply["error"]["field"] == "limits.terms"
    assert "4e+11 force terms" in reply["error"]["message"]
    problem = Scenario.from_string(_bodies(2000, 1000)).build().problem
    # verlet evaluates the forces once a step (the end's are the next step's start)
    assert run_terms(problem) == 1000 * 1 * (2000 * 1999 / 2)
    assert _check_size(problem, LIMITS) is None  # a thousand steps of it are allowed


@pytest.mark.parametrize("name", example_names())
def test_every_example_fits_the_explorers_limits(name):
    problem = Scenario.from_file(example_path(name)).build().problem
    assert _check_size(problem, LIMITS) is None


def test_a_run_past_its_time_stops_and_says_why():
    status, reply = handle_run({"scenario": LONG}, Limits(seconds=0.3), engine="numpy")
    summary = reply["summary"]
    assert status == 200 and summary["status"] == "interrupted"
    assert summary["message"].startswith(
        "stopped at the limit of 0.3 s a request (limits.seconds): interrupted at t ="
    )
    assert 0 < summary["steps"] < STEPS
    # a compiled run polls the same stop (here already due: it keeps the initial state)
    launch = Path(example_path("launch-fan")).read_text(encoding="utf-8")
    status, reply = handle_run({"scenario": launch}, engine="auto", stop=Stop(0.0))
    assert reply["summary"]["status"] == "interrupted"
    assert "limits.seconds" in reply["summary"]["message"]


async def _post(app, path, body, gone=None, sent=None):
    """POST ``body`` to the ASGI ``app``; the client goes away when ``gone`` is set."""
    data, delivered, messages = json.dumps(body).encode(), [], []

    async def receive():
        if not delivered:
            delivered.append(True)
            return {"type": "http.request", "body": data, "more_body": False}
        while gone is None or not gone.is_set():  # (as a server's: no wait once gone)
            await (gone.wait() if gone is not None else anyio.sleep_forever())
        return {"type": "http.disconnect"}

    async def send(message):
        messages.append(message)

    scope = {
        "type": "http", "asgi": {"version": "3.0"}, "http_version": "1.1", "method": "POST",
        "scheme": "http", "path": path, "raw_path": path.encode(), "query_string": b"",
        "root_path": "", "server": ("localhost", 8000), "client": ("127.0.0.1", 5000),
        "headers": [(b"host", b"localhost:8000"), (b"content-type", b"application/json")],
    }  # fmt: skip
    await app(scope, receive, send)
    reply = (messages[0]["status"], json.loads(b"".join(m.get("body", b"") for m in messages)))
    if sent is not None:
        sent.append(reply)
    return reply


def test_a_run_whose_page_goes_away_stops():
    app = explorer_app.create_app()

    async def scenario():
        gone = anyio.Event()
        replies = []
        async with anyio.create_task_group() as group:
            group.start_soon(_post, app, "/api/run", {"scenario": LONG}, gone, replies)
            await anyio.sleep(0.5)
            gone.set()
        return replies[0]

    status, reply = anyio.run(scenario)
    summary = reply["summary"]
    assert status == 200 and summary["status"] == "interrupted"
    assert summary["message"].startswith("stopped at the page that asked for it went away")
    assert summary["steps"] < STEPS


def test_light_requests_find_a_thread_while_the_runs_take_theirs(monkeypatch):
    monkeypatch.setattr(explorer_app, "RUN_THREADS", 2)
    app = explorer_app.create_app()
    vectors = {"forces": [[3.0, 1.0], [-1.0, 2.5]], "displacement": [3.0, 0.5], "r": [1.0, 0.0]}

    async def scenario():
        gone = anyio.Event()
        runs: list = []
        async with anyio.create_task_group() as group:
            for _ in range(4):  # two run, two wait for a thread
                group.start_soon(_post, app, "/api/run", {"scenario": LONG}, gone, runs)
            await anyio.sleep(0.2)
            light = await _post(app, "/api/vectors", vectors)
            running = len(runs)
            gone.set()
        return light, running, runs

    (status, _), running, runs = anyio.run(scenario)
    assert status == 200 and running == 0  # answered while every run still ran or waited
    assert len(runs) == 4 and all(r[1]["summary"]["status"] == "interrupted" for r in runs)


def test_a_sweep_past_its_time_stops_and_says_why():
    from vecmech.explorer.api import handle_sweep

    body = {"scenario": LONG, "parameters": {"particles.bob.mass": "1:2:4"}}
    status, reply = handle_sweep(body, Limits(seconds=0.3, runs=10), engine="numpy")
    assert status == 503 and reply["error"]["field"] == "limits.seconds"
    assert reply["error"]["message"] == (
        "the sweep stopped at the limit of 0.3 s a request (limits.seconds)"
    )


def test_a_sweep_whose_page_goes_away_stops():
    app = explorer_app.create_app()
    body = {"scenario": LONG, "parameters": {"particles.bob.mass": "1:2:4"}}

    async def scenario():
        gone = anyio.Event()
        replies = []
        async with anyio.create_task_group() as group:
            group.start_soon(_post, app, "/api/sweep", body, gone, replies)
            await anyio.sleep(0.5)
            gone.set()
        return replies[0]

    status, reply = anyio.run(scenario)
    assert status == 503
    assert reply["error"]["message"] == "the sweep stopped at the page that asked for it went away"
