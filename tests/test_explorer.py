"""The explorer's server and JSON API, over real HTTP on a free port (no browser)."""

from __future__ import annotations

import json
import socket
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

import vecmech as vm
from vecmech.examples import example_path
from vecmech.explorer.api import Limits
from vecmech.explorer.server import bind, start
from vecmech.scenario import Scenario
from vecmech.summary import summarize
from vecmech.sweep import sweep

PROJECTILE = Path(example_path("projectile")).read_text(encoding="utf-8")
LAUNCH = Path(example_path("launch")).read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def server():
    served = start(limits=Limits(particles=50, steps=20_000, points=2000, runs=30))
    yield served
    served.stop()


def call(server, path, body=None, host=None, raw=None):
    data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
    req = urllib.request.Request(server.url.rstrip("/") + path, data=data)
    req.add_header("Content-Type", "application/json")
    if host is not None:
        req.add_header("Host", host)
    try:
        # (a long limit: a sweep's first run in a fresh checkout compiles its kernel)
        with urllib.request.urlopen(req, timeout=600) as r:
            return r.status, r.headers.get("content-type", ""), r.read()
    except urllib.error.HTTPError as err:
        return err.code, err.headers.get("content-type", ""), err.read()


def post(server, path, body, **kw):
    status, _, payload = call(server, path, body, **kw)
    return status, json.loads(payload)


def test_run_answers_the_command_lines_summary_and_the_trajectory(server):
    status, reply = post(server, "/api/run", {"scenario": PROJECTILE})
    assert status == 200
    result = Scenario.from_string(PROJECTILE).run()
    want = json.loads(json.dumps(summarize(result)))
    assert reply["summary"] == want
    tr = reply["trajectory"]
    assert tr["names"] == ["ball"] and tr["t"] == result.t.tolist()
    assert tr["x"] == result.x.tolist() and tr["v"] == result.v.tolist()
    assert tr["work"]["wind"] == result.work_history[:, 1].tolist()


def test_run_sends_only_the_fields_asked_for(server):
    status, reply = post(server, "/api/run", {"scenario": PROJECTILE, "fields": ["t", "kinetic"]})
    assert status == 200
    result = Scenario.from_string(PROJECTILE).run()
    assert reply["trajectory"] == {
        "names": ["ball"],
        "t": result.t.tolist(),
        "kinetic": result.kinetic.tolist(),
    }
    for bad in (["t", "speed"], "t", [1]):
        status, reply = post(server, "/api/run", {"scenario": PROJECTILE, "fields": bad})
        assert status == 422 and reply["error"]["field"] == "fields"
    assert (
        "'speed'"
        in post(server, "/api/run", {"scenario": PROJECTILE, "fields": ["speed"]})[1]["error"][
            "message"
        ]
    )


def test_run_sends_the_free_body_forces_on_request_for_runs_of_a_few_points(server):
    ramp = Path(example_path("ramp")).read_text(encoding="utf-8")
    status, reply = post(server, "/api/run", {"scenario": ramp, "fields": ["t", "forces"]})
    assert status == 200
    result = Scenario.from_string(ramp).run()
    forces = reply["trajectory"]["forces"]
    assert set(forces) == {"gravity", "ramp", "ramp friction", "net"}
    k = len(result.t) // 2
    body = result.forces(index=k)["block"]
    assert forces["ramp friction"][k][0] == list(body.forces["ramp friction"])
    assert forces["net"][k][0] == list(body.net)
    from vecmech.explorer.api import handle_run

    long = ramp.replace("record_every = 10", "record_every = 1").replace("terminal = true", "")
    long = long.replace('"2 s"', '"21 s"')  # (21,001 points: past the 20,000)
    limits = Limits(steps=40_000, seconds=600)
    status, reply = handle_run({"scenario": long, "fields": ["forces"]}, limits)
    assert status == 422 and reply["error"]["field"] == "fields"
    assert "at most 20,000 recorded points" in reply["error"]["message"]


def test_a_bad_scenario_is_a_422_naming_the_field_as_the_command_line_does(server):
    bad = PROJECTILE.replace("mass = ", "mas = ")
    with pytest.raises(vm.ValidationError) as cli:
        Scenario.from_string(bad, "scenario")
    for path in ("/api/validate", "/api/run"):
        status, reply = post(server, path, {"scenario": bad})
        assert status == 422
        assert reply["error"] == {"field": cli.value.field, "message": cli.value.reason}
        assert reply["error"]["field"] == "particles[0]" and "'mas'" in reply["error"]["message"]
    status, reply = post(server, "/api/validate", {"scenario": PROJECTILE})
    assert status == 200 and reply == {"ok": True, "particles": 1, "dimensions": 2}
    status, reply = post(server, "/api/run", {"nothing": 1})
    assert status == 422 and reply["error"]["field"] == "scenario"
    status, _, payload = call(server, "/api/run", raw=b"{not json")
    assert status == 400 and json.loads(payload)["error"]["message"] == "the body is not JSON"


@pytest.mark.parametrize(
    ("change", "limit"),
    [
        (("max_steps = 120", "max_steps = 100000"), "limits.steps"),
        (("max_steps = 120", "max_steps = 4000\nrecord_every = 1"), "limits.points"),
    ],
)
def test_requests_past_a_limit_are_refused_naming_it(server, change, limit):
    status, reply = post(server, "/api/run", {"scenario": PROJECTILE.replace(*change)})
    assert status == 413 and reply["error"]["field"] == limit


def test_too_many_particles_and_too_large_a_body_are_refused(server):
    many = LAUNCH + "".join(
        f'\n[[particles]]\nname = "b{i}"\nmass = "1 kg"\nposition = [0, 0]\nvelocity = [1, 1]\n'
        for i in range(60)
    )
    status, reply = post(server, "/api/validate", {"scenario": many})
    assert status == 413 and reply["error"]["field"] == "limits.particles"
    status, reply = post(server, "/api/run", {"scenario": "#" * 300_000})
    assert status == 413 and reply["error"]["field"] == "limits.body_bytes"


def test_the_host_header_must_name_this_machine(server):
    status, reply = post(server, "/api/run", {"scenario": PROJECTILE}, host="attacker.example")
    assert status == 400 and reply["error"]["field"] == "host"
    port = server.url.rsplit(":", 1)[1].strip("/")
    status, _ = post(server, "/api/validate", {"scenario": PROJECTILE}, host=f"localhost:{port}")
    assert status == 200


def test_a_failing_run_answers_and_the_server_goes_on(server):
    # a spring that blows up: the run fails (non-finite state) and says so
    blow = """
[simulation]
dimensions = 1
method = "euler"
dt = "1 s"
max_steps = 1000

[[particles]]
name = "a"
mass = "1 kg"
position = [1.0]
velocity = [0.0]

[[forces]]
kind = "spring"
name = "spring"
k = "1e6 N/m"
particle = "a"
anchor = [0.0]
"""
    status, reply = post(server, "/api/run", {"scenario": blow})
    assert status == 200 and reply["summary"]["status"] == "failed"
    assert "no longer finite" in reply["summary"]["message"]
    status, _ = post(server, "/api/validate", {"scenario": PROJECTILE})
    assert status == 200


def test_sweep_gives_one_row_per_run(server):
    body = {"scenario": LAUNCH, "parameters": {"particles.ball.angle": "20deg:70deg:6"}}
    status, reply = post(server, "/api/sweep", body)
    assert status == 200 and len(reply["rows"]) == 6
    col = reply["columns"].index("range")
    ranges = [row[col] for row in reply["rows"]]
    want = sweep(Scenario.from_string(LAUNCH), body["parameters"], client="serial")
    assert ranges == want["range"].tolist()
    status, reply = post(server, "/api/sweep", {**body, "parameters": {"x": "0:1:100"}})
    assert status == 413 and reply["error"]["field"] == "limits.runs"


def test_pages_and_assets_are_served_from_the_package(server):
    for path in ("/", "/projectile", "/launch", "/bounce", "/orbits", "/vectors", "/scenario"):
        status, kind, body = call(server, path)
        assert status == 200 and kind.startswith("text/html") and b"<html" in body
    status, kind, body = call(server, "/static/explorer.js")
    assert status == 200 and kind.startswith("text/javascript") and b"export" in body
    assert call(server, "/static/../api.py")[0] == 404
    assert call(server, "/static/missing.js")[0] == 404
    # nothing on a page comes from the internet
    for path in ("/", "/projectile", "/launch", "/bounce", "/orbits", "/vectors", "/scenario"):
        assert b"http://" not in call(server, path)[2] and b"https://" not in call(server, path)[2]


def test_a_port_in_use_is_a_clear_error():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(vm.ValidationError, match="cannot listen"):
            bind("127.0.0.1", port)


def test_serve_command_says_where_and_warns_off_loopback(monkeypatch, capsys):
    from vecmech.cli import main
    from vecmech.explorer import server as srv

    ran = []
    monkeypatch.setattr(srv, "_server", lambda sock, host, limits, warm: _Fake(ran))
    monkeypatch.setattr(srv.WarmUp, "start", lambda self: None)  # (compiles nothing here)
    assert main(["serve", "--port", "0", "--no-browser"]) == 0
    err = capsys.readouterr().err
    assert "vecmech explorer at http://127.0.0.1:" in err and "warning" not in err
    assert main(["serve", "--port", "0", "--no-browser", "--host", "0.0.0.0"]) == 0
    assert "warning: listening on 0.0.0.0" in capsys.readouterr().err
    assert len(ran) == 2


class _Fake:
    def __init__(self, ran):
        self.ran = ran

    def run(self, sockets):
        self.ran.append(sockets[0].getsockname())


def test_vectors_are_the_libraries_operations(server):
    body = {"forces": [[3.0, 0.0], [0.0, 4.0]], "displacement": [2.0, 0.0], "r": [0.0, 1.0]}
    status, reply = post(server, "/api/vectors", body)
    assert status == 200
    assert reply["net"] == [3.0, 4.0] and reply["magnitude"] == 5.0
    assert reply["work"] == [6.0, 0.0] and reply["net_work"] == 6.0
    assert reply["projection"] == [3.0, 0.0] and reply["component"] == 3.0
    assert reply["torque"] == [-3.0, 0.0] and reply["net_torque"] == -3.0  # r x F, z
    still = {**body, "displacement": [0.0, 0.0]}
    status, reply = post(server, "/api/vectors", still)
    assert status == 200 and reply["projection"] is None and reply["net_work"] == 0.0
    for bad, field in (({**body, "r": [1.0]}, "r"), ({**body, "forces": []}, "forces")):
        status, reply = post(server, "/api/vectors", bad)
        assert status == 422 and reply["error"]["field"] == field


def test_while_the_kernels_compile_runs_take_the_numpy_engine_with_the_same_answer(warming):
    """300 launches, which the compiled engine takes once its kernels are warm: while
    the warm-up compiles, the numpy engine answers, to the bit the same."""
    fan = Path(example_path("launch-fan")).read_text(encoding="utf-8")
    fan = fan.replace("count = 80", "count = 300")
    # (the stand-in warm-up compiles nothing: the compiled run below may compile its
    # kernel itself, which on a busy machine with an empty cache took past the
    # default 30 s limit, and a stopped run is the numpy driver's)
    limits = Limits(particles=300, points=10**6, seconds=600.0)
    served = start(limits=limits, warm=warming)
    try:
        assert json.loads(call(served, "/api/status")[2])["compiling"] is True
        status, during = post(served, "/api/run", {"scenario": fan, "fields": ["x"]})
        assert status == 200 and during["summary"]["engine"] == "numpy"
        warming.compiling = False
        status, after = post(served, "/api/run", {"scenario": fan, "fields": ["x"]})
        assert status == 200 and after["summary"]["engine"] == "compiled"
        assert during["trajectory"]["x"] == after["trajectory"]["x"]
        assert json.loads(call(served, "/api/status")[2])["compiling"] is False
    finally:
        served.stop()


def test_the_warm_up_counts_its_parts_and_hands_the_runs_back_when_done(monkeypatch):
    import threading

    from vecmech.explorer import warmup

    gate = threading.Event()
    calls = []
    monkeypatch.setattr(
        warmup, "warm_kernels", lambda part, parts: calls.append((part, parts)) or gate.wait(30)
    )
    warm = warmup.WarmUp(processes=1)  # (the parts one after the other, on its thread)
    assert warm.engine() == "auto" and warm.status()["compiling"] is False
    warm.start()
    first = warm.status()
    assert warm.engine() == "numpy" and first["compiling"] is True
    assert first["parts_done"] == 0 and first["remaining_s"] is None
    gate.set()
    deadline = time.monotonic() + 30
    while warm.busy and time.monotonic() < deadline:
        time.sleep(0.01)
    last = warm.status()
    assert last["compiling"] is False and last["parts_done"] == warmup.PARTS
    assert warm.engine() == "auto" and last["failed"] == ""
    # the parts (in the workers), then all of it loaded in the server's own process
    assert sorted(calls[:-1]) == [(k, warmup.PARTS) for k in range(warmup.PARTS)]
    assert calls[-1] == (0, 1)


def _raw_post(server, path, data, headers):
    req = urllib.request.Request(server.url.rstrip("/") + path, data=data, method="POST")
    for key, value in headers.items():
        req.add_header(key, value)
    try:
        with urllib.request.urlopen(req, timeout=600) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as err:
        return err.code, json.loads(err.read())


def test_another_sites_page_cannot_make_the_machine_compute(server):
    # what a hidden form on any site sends: a "simple" request the browser does not
    # ask about, which the server used to run in full
    body = json.dumps({"scenario": PROJECTILE}).encode()
    evil = {"Origin": "http://evil.example", "Sec-Fetch-Site": "cross-site"}
    for media in ("text/plain", "application/x-www-form-urlencoded", "multipart/form-data"):
        status, reply = _raw_post(server, "/api/run", body, {"Content-Type": media, **evil})
        assert status == 403 and "application/json" in reply["error"]["message"]
    status, reply = _raw_post(
        server, "/api/run", body, {"Content-Type": "application/json", **evil}
    )
    assert status == 403 and "'http://evil.example'" in reply["error"]["message"]
    status, _ = _raw_post(server, "/api/run", body, {"Content-Type": "text/plain"})
    assert status == 403
    cross = {"Content-Type": "application/json", "Sec-Fetch-Site": "same-site"}
    assert _raw_post(server, "/api/run", body, cross)[0] == 403
    own = {"Content-Type": "application/json; charset=utf-8", "Origin": server.url.rstrip("/"),
           "Sec-Fetch-Site": "same-origin"}  # fmt: skip
    assert _raw_post(server, "/api/run", body, own)[0] == 200


def test_bad_input_is_a_422_never_an_internal_error(server):
    deep = b"[" * 5000 + b"]" * 5000
    status, _, payload = call(server, "/api/run", raw=deep)
    assert status == 422 and "nested too deeply" in json.loads(payload)["error"]["message"]
    for vectors, field in (
        ({"forces": [[1e-320, 0.0]], "displacement": [1e-320, 0.0], "r": [0.0, 0.0]},
         "displacement"),
        ({"forces": [[1.0, 1.0]], "displacement": [1e308, 1e308], "r": [0.0, 0.0]}, ""),
    ):  # fmt: skip
        status, reply = post(server, "/api/vectors", vectors)
        assert status == 422 and reply["error"]["field"] == field
        assert "Error" not in reply["error"]["message"]


def test_host_names_are_case_insensitive(server):
    port = server.url.rstrip("/").rsplit(":", 1)[1]
    status, _, _ = call(server, "/api/limits", host=f"LOCALHOST:{port}")
    assert status == 200
    status, _, _ = call(server, "/api/limits", host=f"evil.example:{port}")
    assert status == 400


TWO_CHARGES = """
[simulation]
dimensions = 2
dt = "1 ms"
t_end = "0.1 s"

[[particles]]
name = "A"
mass = "10 g"
charge = "2 uC"
position = [-0.3, 0.0]
velocity = [0.0, 0.0]

[[particles]]
name = "B"
mass = "10 g"
charge = "-2 uC"
position = [0.3, 0.0]
velocity = [0.0, 0.0]

[[forces]]
kind = "coulomb"
name = "coulomb"
softening = "2 cm"
"""


def test_run_sends_the_coulomb_field_at_the_points_asked_for(server):
    points = [[0.0, 0.0], [0.0, 0.5], [0.3, 0.0]]
    field = {"points": points, "records": 5}
    body = {"scenario": TWO_CHARGES, "fields": ["t", "x"], "field": field}
    status, reply = post(server, "/api/run", body)
    assert status == 200
    field = reply["trajectory"]["field"]
    assert field["index"] == [0, 25, 50, 75, 100]
    values = field["values"]["coulomb"]  # (records, points, 2)
    # at the midpoint between +2 and -2 uC, 0.3 m from each: 2 k q r / (r² + ε²)^{3/2}, toward B
    k, q, r, eps = 8.9875517923e9, 2e-6, 0.3, 0.02
    midpoint = 2 * k * q * r / (r * r + eps * eps) ** 1.5
    assert values[0][0] == pytest.approx([midpoint, 0.0], rel=1e-13)
    # at every record it is the field of the charges where they then are
    x = reply["trajectory"]["x"]
    for row, at in zip(values, field["index"], strict=True):
        a, b = (np.array(p) for p in x[int(at)])
        for p, E in zip(points, row, strict=True):
            u, w = np.array(p) - a, np.array(p) - b  # (A has +q, B -q)
            want = k * q * (u / (u @ u + eps * eps) ** 1.5 - w / (w @ w + eps * eps) ** 1.5)
            assert E == pytest.approx(want, rel=1e-12, abs=1e-6)


@pytest.mark.parametrize(
    ("field", "where"),
    [
        ({"points": [[0.0, 0.0, 0.0]]}, "field.points"),
        ({"points": []}, "field.points"),
        ({"points": [["x", 1.0]]}, "field.points"),
        ({"points": [[0.0, 0.0]], "records": 0}, "field.records"),
        ({"points": [[0.0, 0.0]], "records": 1.5}, "field.records"),
        ({"points": [[0.0, 0.0]], "where": 1}, "field"),
        ([1, 2], "field"),
    ],
)
def test_a_bad_field_request_is_a_422_naming_it(server, field, where):
    status, reply = post(server, "/api/run", {"scenario": TWO_CHARGES, "field": field})
    assert status == 422 and reply["error"]["field"] == where


def test_a_field_that_would_cost_too_much_is_refused_before_the_run(server):
    fan = Path(example_path("launch-fan")).read_text(encoding="utf-8")  # 80 shots
    field = {"points": [[float(k), 1.0] for k in range(2000)], "records": 100}
    status, reply = post(server, "/api/run", {"scenario": fan, "field": field})
    assert status == 422 and reply["error"]["field"] == "field"
    assert "16,000,000" in reply["error"]["message"]
