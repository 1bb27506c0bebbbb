"""The explorer's pages in a real browser: Playwright driving the system Chromium.

Chromium comes from the system (Debian's ``chromium``; ``.ci/run`` installs it),
never from Playwright's own download. Without it these tests are skipped, unless
``VECMECH_REQUIRE_BROWSER`` is set (as ``.ci/run`` sets it), when they fail.
Screenshots of each page go to the test's directory, or to
``VECMECH_SCREENSHOTS`` when that names a directory.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from vecmech.explorer.api import LIMITS
from vecmech.explorer.server import start
from vecmech.scenario import Scenario

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None and not os.environ.get("VECMECH_REQUIRE_BROWSER"):
    pytest.skip("no system Chromium (apt-get install chromium)", allow_module_level=True)
sync_api = pytest.importorskip("playwright.sync_api")

FLAGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]


@pytest.fixture(scope="module")
def server():
    # (the pages' first requests in a fresh checkout compile their kernels: on a busy
    # machine one took past the default 30 s a request, and a stopped sweep shows
    # no new answer; the limit itself has tests of its own)
    served = start(limits=dataclasses.replace(LIMITS, seconds=600.0))
    yield served
    served.stop()


@pytest.fixture(scope="module")
def browser():
    assert CHROMIUM is not None, "VECMECH_REQUIRE_BROWSER is set, and there is no chromium"
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
        yield b
        b.close()


@pytest.fixture
def page(browser, server):
    pg = browser.new_page(viewport={"width": 1300, "height": 800})
    # (a page's first request on a fresh checkout compiles its kernels: with the
    # other test worker compiling beside it, the launch page's sweep took past
    # Playwright's default 30 s wait; what a test waits for comes, or fails, later)
    pg.set_default_timeout(180_000)
    problems: list[str] = []
    pg.on("console", lambda m: problems.append(m.text) if m.type == "error" else None)
    pg.on("pageerror", lambda e: problems.append(str(e)))
    pg.problems = problems  # type: ignore[attr-defined]
    pg.base = server.url.rstrip("/")  # type: ignore[attr-defined]
    yield pg
    pg.close()


def shot(page, tmp_path, name):
    where = Path(os.environ.get("VECMECH_SCREENSHOTS") or tmp_path)
    where.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(where / f"{name}.png"))


def landing(page, previous=""):
    """The landing readout's full value, once it differs from ``previous``."""
    page.wait_for_function(
        "p => { const v = document.getElementById('landing-x').dataset.value;"
        " return v !== undefined && v !== '' && v !== p; }",
        arg=previous,
    )
    return page.eval_on_selector("#landing-x", "e => e.dataset.value")


def simulated_landing(toml):
    result = Scenario.from_string(toml).run()
    return result.events[0].position[0]


def warmed_variants(monkeypatch):
    """The compiled kernels the server warms (without compiling them here)."""
    from vecmech.engine import fan
    from vecmech.explorer.server import warm_kernels

    seen = []

    def note(problem, parallel):
        seen.append(fan.kernel_variant(problem))

    monkeypatch.setattr(fan, "run_fan", note)
    warm_kernels()
    monkeypatch.undo()
    return seen


def set_control(page, selector, value):
    page.eval_on_selector(
        selector,
        "(e, v) => { e.value = v; e.dispatchEvent(new Event('input', {bubbles: true})); }",
        str(value),
    )


def test_every_page_loads_without_console_errors(page, tmp_path):
    pages = (
        ("/", "index"),
        ("/projectile", "projectile"),
        ("/launch", "launch"),
        ("/bounce", "bounce"),
        ("/orbits", "orbits"),
        ("/pendulum", "pendulum"),
        ("/ramp", "ramp"),
        ("/charges", "charges"),
        ("/collisions", "collisions"),
        ("/vectors", "vectors"),
    )
    for path, name in (*pages, ("/scenario", "scenario")):
        page.goto(page.base + path)
        page.wait_for_load_state("networkidle")
        shot(page, tmp_path, name)
    assert page.problems == []


def test_the_angle_control_gives_the_landing_that_simulate_gives(page):
    page.goto(page.base + "/projectile")
    first = landing(page)
    toml = page.text_content("#toml")
    assert float(first) == simulated_landing(toml)
    set_control(page, "#angle", 30)
    second = landing(page, first)
    toml = page.text_content("#toml")
    assert "velocity = [12.99038105676658, 7.499999999999999]" in toml
    assert float(second) == simulated_landing(toml) and float(second) != float(first)
    # a landing at the launch height: gravity's work and ΔKE are rounding, shown as 0
    ledger = {
        row.query_selector("th").text_content(): row.query_selector("td").text_content()
        for row in page.query_selector_all("#ledger tr")
    }
    assert ledger["ΔKE"] == "0 J" and ledger["work by gravity"] == "0 J", ledger
    assert page.problems == []


def test_quadratic_drag_shortens_the_range(page, monkeypatch):
    from vecmech.engine import fan

    warm = warmed_variants(monkeypatch)
    page.goto(page.base + "/projectile")
    without = landing(page)
    tomls = [page.text_content("#toml")]
    page.select_option("#drag", "quadratic")
    with_drag = landing(page, without)
    tomls.append(page.text_content("#toml"))
    assert 'kind = "quadratic_drag"' in tomls[-1]
    assert float(with_drag) < 0.95 * float(without)
    assert float(with_drag) == simulated_landing(tomls[-1])
    set_control(page, "#wind", 1.5)
    page.select_option("#method", "chapter")
    landing(page, with_drag)
    tomls.append(page.text_content("#toml"))
    # every kind of run the page makes is one the server warms the compiled kernel of
    for toml in tomls:
        problem = Scenario.from_string(toml).build().problem
        assert fan.eligible(problem) and fan.kernel_variant(problem) in warm


def test_a_typo_in_a_scenario_names_the_field(page):
    page.goto(page.base + "/scenario")
    page.wait_for_function("document.getElementById('status').textContent.startsWith('valid')")
    text = page.input_value("#text").replace('mass = "1 kg"', 'mas = "1 kg"')
    page.fill("#text", text)
    page.wait_for_function("document.getElementById('status').textContent.includes('mas')")
    status = page.text_content("#status")
    assert status.startswith("particles[0]: unknown key 'mas'; did you mean 'mass'?")


def test_show_as_scenario_opens_the_same_file_and_it_runs(page, tmp_path):
    page.goto(page.base + "/projectile")
    landing(page)
    toml = page.text_content("#toml")
    page.click("#as-scenario")
    page.wait_for_url("**/scenario#*")
    page.wait_for_function("document.getElementById('status').textContent.startsWith('valid')")
    assert page.input_value("#text") == toml
    page.click("#run")
    page.wait_for_function(
        "document.getElementById('message').textContent.startsWith('terminated')"
    )
    assert "terminal event 'ground'" in page.text_content("#message")
    shot(page, tmp_path, "scenario-run")
    assert page.problems == []


def test_the_best_launch_angle_is_the_sweeps_optimum_and_45_degrees_without_drag(page):
    from vecmech.sweep import sweep

    page.goto(page.base + "/launch")
    # (the first sweep in a fresh checkout compiles its kernel: up to a minute)
    page.wait_for_function("document.getElementById('best-angle').dataset.value", timeout=300_000)
    best = float(page.eval_on_selector("#best-angle", "e => e.dataset.value"))
    toml = page.text_content("#toml")
    df = sweep(
        Scenario.from_string(toml),
        {"particles.ball.angle": "1deg:89deg:45"},
        client="serial",
        maximize="range",
    )
    assert best == df.attrs["optimum"]["params"]["particles.ball.angle"]
    assert abs(best - 45.0) < 1e-6  # Verlet is exact under gravity alone
    assert page.text_content("#closed-angle") == "45"
    # quadratic drag lowers the best angle below 45 degrees (the angle shown is read
    # before the change: a quick answer may replace it before a read after it)
    drag_free = page.eval_on_selector("#best-angle", "e => e.dataset.value")
    page.select_option("#drag", "quadratic")
    page.wait_for_function(
        "p => document.getElementById('best-angle').dataset.value !== p",
        arg=drag_free,
        timeout=300_000,
    )
    assert float(page.eval_on_selector("#best-angle", "e => e.dataset.value")) < 44.0
    assert page.problems == []


def test_the_bouncing_ball_beside_the_clamp_rule_and_as_a_scenario(page, monkeypatch):
    from vecmech.engine import fan

    warm = warmed_variants(monkeypatch)
    page.goto(page.base + "/bounce")
    page.wait_for_function("document.getElementById('ledger').dataset.exactContacts")
    contacts = int(page.eval_on_selector("#ledger", "e => e.dataset.exactContacts"))
    residual = float(page.eval_on_selector("#ledger", "e => e.dataset.exactResidual"))
    page.click("#as-scenario")
    page.wait_for_url("**/scenario#*")
    toml = page.input_value("#text")
    assert 'resolve = "exact"' in toml and "restitution = 0.85" in toml
    problem = Scenario.from_string(toml).build().problem
    assert fan.eligible(problem) and fan.kernel_variant(problem) in warm  # warmed by the server
    result = Scenario.from_string(toml).run()
    assert contacts == len(result.contacts) > 10
    assert residual == result.work_residual and abs(residual) < 1e-9  # Verlet: exact on gravity
    assert page.problems == []


def test_orbits_show_each_methods_energy_drift(page):
    page.goto(page.base + "/orbits")
    page.wait_for_function("document.getElementById('drift').dataset.value")
    shown = page.eval_on_selector("#drift", "e => e.dataset.value")
    verlet = float(shown)
    page.click("#as-scenario")
    page.wait_for_url("**/scenario#*")
    result = Scenario.from_string(page.input_value("#text")).run()
    energy = result.total_energy
    assert verlet == (energy[-1] - energy[0]) / abs(energy[0])
    page.go_back()
    page.wait_for_function("document.getElementById('drift').dataset.value")
    page.select_option("#method", "euler")
    page.wait_for_function("p => document.getElementById('drift').dataset.value !== p", arg=shown)
    euler = float(page.eval_on_selector("#drift", "e => e.dataset.value"))
    assert abs(euler) > 100 * abs(verlet) and abs(verlet) < 1e-3
    assert page.problems == []


def test_dragging_a_force_updates_the_work_and_the_torque_as_vecmech_computes_them(page):
    import json

    import numpy as np

    from vecmech import vectors

    page.goto(page.base + "/vectors")
    page.wait_for_function("document.getElementById('numbers').dataset.netWork")
    before = page.eval_on_selector("#numbers", "e => e.dataset.netWork")
    # F1's head is at r + F1 = (1, -1) m; the view maps [-6, 6] x [-4.5, 4.5] onto
    # the 800 x 600 canvas with a 20-pixel margin
    box = page.locator("#canvas").bounding_box()
    s, k = min(760 / 12, 560 / 9), box["width"] / 800

    def client(x, y):
        return box["x"] + (20 + (x + 6) * s) * k, box["y"] + (580 - (y + 4.5) * s) * k

    page.mouse.move(*client(1.0, -1.0))
    page.mouse.down()
    page.mouse.move(*client(3.0, 2.0), steps=5)
    page.mouse.up()
    # the numbers of the last position (earlier replies may come first)
    page.wait_for_function(
        "() => { const f = JSON.parse(document.getElementById('numbers').dataset.vectors).F1;"
        " return Math.abs(f[0] - 5) < 0.2 && Math.abs(f[1] - 4) < 0.2; }"
    )
    assert page.eval_on_selector("#numbers", "e => e.dataset.netWork") != before
    got = page.eval_on_selector(
        "#numbers", "e => [e.dataset.vectors, e.dataset.netWork, e.dataset.netTorque]"
    )
    vecs = {name: np.array(xy) for name, xy in json.loads(got[0]).items()}
    np.testing.assert_allclose(vecs["F1"], [5.0, 4.0], atol=0.2)  # dragged to (3, 2) from r
    net = vectors.net_force([vecs["F1"], vecs["F2"]])
    assert float(got[1]) == float(vectors.work(net, vecs["d"]))
    assert float(got[2]) == float(vectors.torque(vecs["r"], net))
    assert page.problems == []


def test_pages_say_that_the_kernels_compile_and_runs_meanwhile_take_the_numpy_engine(
    browser, warming
):
    warm = warming
    served = start(warm=warm)
    pg = browser.new_page(viewport={"width": 1300, "height": 800})
    try:
        answers = []
        pg.on("response", lambda r: answers.append(r) if r.url.endswith("/api/run") else None)
        pg.goto(served.url.rstrip("/") + "/projectile")
        notice = pg.locator("#warmup")
        notice.wait_for(state="visible")
        text = notice.inner_text()
        assert "1 of 4 parts done after 30 s, about 90 s left" in text and "numpy engine" in text
        landing(pg)
        assert answers and answers[-1].json()["summary"]["engine"] == "numpy"
        assert "busy" not in (pg.eval_on_selector("body", "b => b.className") or "")
        warm.compiling = False
        notice.wait_for(state="hidden", timeout=10_000)
    finally:
        pg.close()
        served.stop()


def test_a_run_that_cannot_be_trusted_says_so_until_a_resolved_one_replaces_it(page):
    from test_warnings import PING_PONG

    page.goto(page.base + "/scenario")
    page.wait_for_function("document.getElementById('status').textContent.startsWith('valid')")
    for dt, count in (("100 ms", 3), ("1 ms", 0)):
        toml = PING_PONG.format(dt=dt, speed="10 m/s")
        want = Scenario.from_string(toml).run().warnings
        assert len(want) == count
        page.fill("#text", toml)
        page.wait_for_function("document.getElementById('status').textContent.startsWith('valid')")
        page.click("#run")
        page.wait_for_function("!document.body.classList.contains('busy')")
        page.wait_for_function(
            "document.getElementById('message').textContent.startsWith('completed')"
        )
        shown = page.locator("#warnings li").all_text_contents()
        assert shown == [f"Warning: {w}." for w in want]
        assert page.is_hidden("#warnings") == (count == 0)
    assert page.problems == []


def _page_period(page, previous=""):
    page.wait_for_function(
        "p => { const v = document.getElementById('period').dataset.value; return v && v !== p; }",
        arg=previous,
    )
    return page.eval_on_selector("#period", "e => e.dataset.value")


def test_the_pendulums_period_from_its_events_is_the_elliptic_integrals(page):
    from scipy.special import ellipk

    page.goto(page.base + "/pendulum")
    for degrees, previous in ((60, ""), (170, None)):
        if previous is None:
            previous = page.eval_on_selector("#period", "e => e.dataset.value")
            set_control(page, "#periods", 1)  # (the same crossings, a shorter run)
            set_control(page, "#amplitude", degrees)
        measured = float(_page_period(page, previous))
        exact = 4 * math.sqrt(1.0 / 9.81) * ellipk(math.sin(math.radians(degrees) / 2) ** 2)
        shown = float(page.eval_on_selector("#exact", "e => e.dataset.value"))
        assert shown == pytest.approx(exact, rel=1e-14)  # the page's own closed form
        assert measured == pytest.approx(exact, rel=1e-8)
        shown_error = float(page.text_content("#period-error"))  # (1e-10 once read 1e-1)
        assert shown_error == pytest.approx((measured - exact) / exact, rel=0.01, abs=1e-15)
        # the page's readout is the library's number for the page's own scenario
        events = Scenario.from_string(page.text_content("#toml")).run().events
        assert measured == events[2].t - events[0].t
    assert page.problems == []


def test_a_dragged_slider_asks_once_at_a_time_and_ends_on_its_last_value(page):
    page.goto(page.base + "/projectile")
    first = landing(page)
    runs = []
    page.on("request", lambda r: runs.append(r) if r.url.endswith("/api/run") else None)
    # a drag: ten values in one go, faster than any answer
    page.evaluate(
        """() => { const e = document.getElementById('angle');
                   for (let a = 20; a <= 65; a += 5) {
                     e.value = a; e.dispatchEvent(new Event('input', {bubbles: true})); } }"""
    )
    last = landing(page, first)
    page.wait_for_load_state("networkidle")
    page.wait_for_function("!document.body.classList.contains('busy')")
    last = page.eval_on_selector("#landing-x", "e => e.dataset.value")
    # the first value's request, then one for the value the slider ended on
    assert len(runs) == 2
    toml = page.text_content("#toml")
    assert "velocity = [6.3" in toml  # 15 m/s at 65°: (6.339, 13.59)
    assert float(last) == simulated_landing(toml)
    assert page.problems == []


def test_a_pendulum_on_a_string_released_past_90_degrees_falls_until_its_string_is_taut(page):
    page.goto(page.base + "/pendulum")
    previous = _page_period(page)
    set_control(page, "#periods", 1)  # (a shorter run)
    page.select_option("#link", "string")
    set_control(page, "#amplitude", 120)
    page.wait_for_function("document.getElementById('transitions').textContent.startsWith('taut')")
    # released at rest at 120°, the string is slack at once: the bob falls 1 m
    # straight down to where the string is taut again, at t = sqrt(2 (1 m) / g)
    toml = page.text_content("#toml")
    assert 'kind = "string"' in toml and previous
    events = Scenario.from_string(toml).run().events
    (taut, *_) = [e for e in events if e.name == "string"]
    assert taut.direction == "taut" and taut.t == pytest.approx(math.sqrt(2 / 9.81), abs=1e-12)
    assert page.text_content("#transitions").startswith(f"taut at {taut.t:.4f}")
    assert page.problems == []


def _page_value(page, element, previous=""):
    page.wait_for_function(
        "([id, p]) => { const v = document.getElementById(id).dataset.value;"
        " return v && v !== p; }",
        arg=[element, previous],
    )
    return page.eval_on_selector(f"#{element}", "e => e.dataset.value")


def test_the_ramps_block_stops_where_the_closed_form_says_and_its_forces_are_the_runs(page):
    page.goto(page.base + "/ramp")
    measured = float(_page_value(page, "stop"))
    exact = float(page.eval_on_selector("#stop-exact", "e => e.dataset.value"))
    alpha = math.radians(30)
    assert exact == pytest.approx(5 / (9.81 * (math.sin(alpha) + 0.2 * math.cos(alpha))), rel=1e-14)
    assert measured == pytest.approx(exact, rel=1e-9)
    # the readouts are the library's numbers for the page's own scenario
    toml = page.text_content("#toml")
    result = Scenario.from_string(toml).run()
    (stop, *_) = [e for e in result.events if e.direction == "stop"]
    assert measured == stop.t
    heat = float(page.eval_on_selector("#heat", "e => e.dataset.value"))
    assert heat == -result.work["ramp friction"] and heat > 0
    assert page.text_content("#transitions").startswith(f"stop at {stop.t:.5f}"[:14])
    # held at rest where static friction can: no motion, no heat, no events
    set_control(page, "#speed", 0)
    set_control(page, "#mu_s", 0.7)
    page.wait_for_function("document.getElementById('transitions').textContent === 'none'")
    page.wait_for_function("!document.body.classList.contains('busy')")
    assert page.text_content("#heat") == "0"
    assert "velocity = [0, 0]" in page.text_content("#toml")
    assert page.problems == []


def test_the_charges_page_shows_the_coulomb_force_of_its_own_scenario_and_moves_a_dragged_one(
    page,
):
    page.goto(page.base + "/charges")
    page.select_option("#count", "2")
    measured = float(_page_value(page, "force-ab"))
    exact = float(page.eval_on_selector("#force-ab-exact", "e => e.dataset.value"))
    # 2 uC and -2 uC 0.6 m apart, softened by 2 cm: k q² r / (r² + ε²)^(3/2)
    k, q, r, eps = 8.9875517923e9, 2e-6, 0.6, 0.02
    assert exact == pytest.approx(k * q * q * r / (r * r + eps * eps) ** 1.5, rel=1e-14)
    assert measured == pytest.approx(exact, rel=1e-12)
    result = Scenario.from_string(page.text_content("#toml")).run()
    assert measured == float(np.linalg.norm(result.forces(index=0)["A"].forces["coulomb"]))
    # drag A from (-0.3, 0) to (-0.5, 0.2): the scenario starts it there
    where = page.evaluate(
        """([x, y]) => { const c = document.getElementById('canvas'), b = c.getBoundingClientRect();
             const s = Math.min((c.width - 60) / 2, (c.height - 60) / 1.4);
             const px = 30 + (x + 1) * s, py = c.height - 30 - (y + 0.7) * s;
             return [b.left + px * b.width / c.width, b.top + py * b.height / c.height]; }""",
        [-0.3, 0.0],
    )
    to = page.evaluate(
        """([x, y]) => { const c = document.getElementById('canvas'), b = c.getBoundingClientRect();
             const s = Math.min((c.width - 60) / 2, (c.height - 60) / 1.4);
             const px = 30 + (x + 1) * s, py = c.height - 30 - (y + 0.7) * s;
             return [b.left + px * b.width / c.width, b.top + py * b.height / c.height]; }""",
        [-0.5, 0.2],
    )
    page.mouse.move(*where)
    page.mouse.down()
    page.mouse.move(*to, steps=5)
    page.mouse.up()
    moved = "document.getElementById('toml').textContent.includes('position = [-0.5')"
    page.wait_for_function(moved)
    a = Scenario.from_string(page.text_content("#toml")).build().problem.system.x[0]
    assert a == pytest.approx([-0.5, 0.2], abs=0.005)
    assert page.problems == []


def test_the_collision_lab_shows_its_own_run_s_contacts_momentum_and_energy(page):
    page.goto(page.base + "/collisions")
    # the default glancing shot: equal masses, elastic, so the energy is kept
    glancing = float(_page_value(page, "ke-after"))
    assert glancing == pytest.approx(0.5, rel=1e-12)
    # head-on on a line, perfectly inelastic: A (1 kg, 1 m/s) and B at rest move on
    # together at 0.5 m/s, and half the kinetic energy goes, at t = (1 - 0.2) / 1 s
    page.select_option("#dims", "1")
    set_control(page, "#e", 0)
    page.wait_for_function(
        "document.getElementById('toml').textContent.includes('restitution = 0\\n')"
    )
    lost = float(_page_value(page, "ke-lost"))
    result = Scenario.from_string(page.text_content("#toml")).run()
    assert float(page.eval_on_selector("#ke-after", "e => e.dataset.value")) == result.kinetic[-1]
    assert lost == -result.collision_work
    assert lost == pytest.approx(0.25, rel=1e-12)
    t = float(page.eval_on_selector("#contacts li", "e => e.dataset.t"))
    assert t == result.collisions[0].t == pytest.approx(0.8, rel=1e-12)
    speeds = page.eval_on_selector_all("#after tr[data-vx]", "rows => rows.map(r => r.dataset.vx)")
    assert [float(v) for v in speeds] == pytest.approx([0.5, 0.5], rel=1e-12)
    assert page.problems == []


def test_an_animation_pauses_steps_one_point_restarts_and_plays_on(page):
    page.goto(page.base + "/bounce")
    page.wait_for_function("Number(document.getElementById('canvas').dataset.k) > 0")
    bar = ".playback"
    page.click(f"{bar} [data-do=play]")
    k = int(page.eval_on_selector("#canvas", "e => e.dataset.k"))
    page.wait_for_timeout(300)
    assert int(page.eval_on_selector("#canvas", "e => e.dataset.k")) == k  # paused
    page.click(f"{bar} [data-do=step]")
    assert int(page.eval_on_selector("#canvas", "e => e.dataset.k")) == k + 1
    page.click(f"{bar} [data-do=restart]")
    assert page.eval_on_selector("#canvas", "e => e.dataset.k") == "0"
    page.select_option(f"{bar} [data-do=rate]", "0.25")
    page.click(f"{bar} [data-do=play]")
    page.wait_for_function("Number(document.getElementById('canvas').dataset.k) > 0")
    assert page.text_content(f"{bar} [data-do=play]") == "pause"
    assert page.problems == []


@pytest.mark.parametrize(
    "path", ["/projectile", "/bounce", "/orbits", "/pendulum", "/ramp", "/charges", "/collisions"]
)
def test_every_picture_has_axes_with_values_in_metres(page, path):
    page.goto(page.base + path)
    page.wait_for_function("document.getElementById('canvas').dataset.axes")
    axes = json.loads(page.eval_on_selector("#canvas", "e => e.dataset.axes"))
    assert axes["unit"] == "m" and len(axes["x"]) >= 2 and len(axes["y"]) >= 2
    steps = {round(b - a, 12) for a, b in zip(axes["x"], axes["x"][1:], strict=False)}
    assert len(steps) == 1 and steps.pop() > 0  # evenly spaced, increasing
    assert page.problems == []


def test_a_shot_fired_at_the_target_says_whether_it_hit_and_the_other_method_lands_apart(
    page, tmp_path
):
    page.goto(page.base + "/projectile")
    first = landing(page)
    # drag-free from the ground at 15 m/s and 45 deg: the range is v²/g = 22.936 m
    set_control(page, "#target", 23)
    page.click("#fire")
    hit = page.text_content("#hit")
    miss = float(page.eval_on_selector("#hit", "e => e.dataset.miss"))
    assert miss == pytest.approx(15.0**2 / 9.81 - 23.0, abs=1e-9) and hit.startswith("Hit!")
    set_control(page, "#target", 30)
    page.click("#fire")
    assert page.text_content("#hit").startswith("Short by 7.06")
    # the other method on demand: the chapter's Euler-Cromer with its stop rule
    page.check("#compare")
    page.wait_for_function("document.getElementById('other-x').dataset.value")
    other = float(page.eval_on_selector("#other-x", "e => e.dataset.value"))
    chapter = Scenario.from_string(
        page.text_content("#toml")
        .replace('"verlet"', '"euler-cromer"')
        .replace('locate = "exact"', 'locate = "step"')
    ).run()
    assert other == chapter.events[0].position[0] and other != float(first)
    shot(page, tmp_path, "projectile-target")
    assert page.problems == []


def test_the_measuring_tape_reads_lengths_in_the_picture_s_metres(page):
    page.goto(page.base + "/bounce")
    page.wait_for_function("document.getElementById('canvas').dataset.axes")
    page.click(".tape-button")
    # from the box's lower left corner (-5, 0) to (3, 6): 10 m, to a pixel or so
    ends = page.evaluate(
        """() => { const c = document.getElementById('canvas'), v = c.vecmechView;
                   const b = c.nextElementSibling.getBoundingClientRect();
                   const at = ([x, y]) => [b.left + v.px(x) * b.width / c.width,
                                           b.top + v.py(y) * b.height / c.height];
                   return [at([-5, 0]), at([3, 6])]; }"""
    )
    page.mouse.move(*ends[0])
    page.mouse.down()
    page.mouse.move(*ends[1], steps=4)
    page.mouse.up()
    length = float(page.eval_on_selector("canvas.tape", "e => e.dataset.tape"))
    scale = page.evaluate("document.getElementById('canvas').vecmechView.s")
    assert length == pytest.approx(10.0, abs=2.0 / scale)
    page.click(".tape-button")  # off: the page's own dragging is back
    assert page.eval_on_selector("canvas.tape", "e => e.style.pointerEvents") == "none"
    assert page.problems == []


def _arrows(page):
    """The arrows of the canvas's latest picture: {(label, part): (dx, dy)}."""
    drawn = page.eval_on_selector("#canvas", "e => e.drawnArrows")
    return {(a["label"], a["part"]): (a["dx"], a["dy"]) for a in drawn}


def test_the_projectile_s_arrows_are_its_velocity_and_the_run_s_forces_with_components(page):
    page.goto(page.base + "/projectile")
    landing(page)
    page.click(".playback [data-do=play]")  # pause, then back to the launch
    page.click(".playback [data-do=restart]")
    arrows = _arrows(page)
    speed = 15.0 / math.sqrt(2.0)  # 15 m/s at 45 degrees, a 1 kg ball, no drag
    assert arrows[("v", "")] == pytest.approx((speed, speed), rel=1e-12)
    # gravity alone: the whole net force, drawn once
    assert arrows[("gravity = net", "")] == pytest.approx((0.0, -9.81), rel=1e-12)
    assert ("net", "") not in arrows
    assert arrows[("a", "")] == pytest.approx((0.0, -9.81), rel=1e-12)  # net / m
    assert ("v", "x") not in arrows  # components only on demand
    page.click(".components-button")
    arrows = _arrows(page)
    assert arrows[("v", "x")] == pytest.approx((speed, 0.0))
    assert arrows[("v", "y")] == pytest.approx((0.0, speed))
    # with linear drag b = 0.05 kg/s: the drag -b v is drawn, and the net force is the sum
    previous = page.eval_on_selector("#landing-x", "e => e.dataset.value")
    page.select_option("#drag", "linear")
    landing(page, previous)
    page.click(".playback [data-do=restart]")
    arrows = _arrows(page)
    assert arrows[("gravity", "")] == pytest.approx((0.0, -9.81), rel=1e-12)
    assert arrows[("drag", "")] == pytest.approx((-0.05 * speed, -0.05 * speed), rel=1e-12)
    assert arrows[("net", "")] == pytest.approx((-0.05 * speed, -9.81 - 0.05 * speed), rel=1e-12)
    assert arrows[("a", "")] == arrows[("net", "")]  # (m = 1 kg)
    assert page.problems == []


def test_zooming_magnifies_about_the_pointer_and_fit_goes_back(page):
    page.goto(page.base + "/bounce")
    page.wait_for_function("document.getElementById('canvas').dataset.axes")
    page.click(".playback [data-do=play]")  # paused: each zoom redraws the record shown
    span = lambda: (lambda a: a["x"][-1] - a["x"][0])(  # noqa: E731
        json.loads(page.eval_on_selector("#canvas", "e => e.dataset.axes"))
    )
    scale = lambda: page.evaluate("document.getElementById('canvas').vecmechView.s")  # noqa: E731
    before, s0 = span(), scale()
    page.click(".zoom-in")
    assert page.eval_on_selector("#canvas", "e => e.dataset.zoom") == "2"
    assert scale() == pytest.approx(2 * s0) and span() < 0.75 * before
    # the wheel about a point: the world point under the pointer stays under it
    where = page.evaluate(
        """() => { const c = document.getElementById('canvas'), v = c.vecmechView;
                   const b = c.getBoundingClientRect();
                   return [b.left + v.px(1) * b.width / c.width,
                           b.top + v.py(3) * b.height / c.height]; }"""
    )
    page.mouse.move(*where)
    page.mouse.wheel(0, -100)
    page.wait_for_function("document.getElementById('canvas').dataset.zoom === '2.5'")
    at = page.evaluate(
        """() => { const c = document.getElementById('canvas'), b = c.getBoundingClientRect();
                   return [c.vecmechView.px(1) * b.width / c.width + b.left,
                           c.vecmechView.py(3) * b.height / c.height + b.top]; }"""
    )
    # (to a pixel: the pointer's events come in whole pixels)
    assert at == pytest.approx(where, abs=1.0)
    page.click(".zoom-fit")
    assert page.eval_on_selector("#canvas", "e => e.dataset.zoom") == "1"
    assert scale() == s0 and span() == before
    assert page.problems == []


def test_the_charges_page_draws_the_field_of_its_charges_where_they_are(page):
    page.goto(page.base + "/charges")  # three charges
    page.wait_for_function("document.getElementById('canvas').dataset.fieldRecord !== undefined")
    page.click(".playback [data-do=play]")  # paused, at the start
    page.click(".playback [data-do=restart]")
    assert page.eval_on_selector("#canvas", "e => e.dataset.fieldRecord") == "0"
    shown = page.eval_on_selector("#canvas", "e => e.shown.field")
    problem = Scenario.from_string(page.text_content("#toml")).build().problem
    law = problem.forces.forces[0]
    points = page.evaluate(
        "(() => { const g = []; for (let x = -0.9375; x < 1; x += 0.125)"
        " for (let y = -0.625; y < 0.7; y += 0.125) g.push([x, y]); return g; })()"
    )
    E = law.field(problem.system.x, problem.system.m, points)
    assert np.array(shown["values"]["coulomb"][0]) == pytest.approx(E, rel=1e-12)
    # later records: the field of the charges where they have moved to
    last = int(shown["index"][-1])
    result = Scenario.from_string(page.text_content("#toml")).run()
    later = law.field(result.x[last], problem.system.m, points)
    assert np.array(shown["values"]["coulomb"][-1]) == pytest.approx(later, rel=1e-9)
    assert not np.allclose(later, E, rtol=1e-3)
    page.uncheck("#show-field")  # off: the picture is drawn again without it
    assert page.problems == []


def test_a_push_up_the_ramp_is_drawn_its_work_counted_and_the_stop_comes_later(page):
    page.goto(page.base + "/ramp")
    first = _page_value(page, "stop")
    set_control(page, "#push", 3)
    measured = float(_page_value(page, "stop", first))
    alpha = math.radians(30)  # 5 m/s up, mu_k 0.2, 1 kg, pushed up it by 3 N
    assert measured == pytest.approx(
        5 / (9.81 * (math.sin(alpha) + 0.2 * math.cos(alpha)) - 3.0), rel=1e-9
    )
    result = Scenario.from_string(page.text_content("#toml")).run()
    work = float(page.eval_on_selector("#push-work", "e => e.dataset.value"))
    assert work == result.work["push"] and work > 0
    page.click(".playback [data-do=play]")
    page.click(".playback [data-do=restart]")
    drawn = {
        a["label"]: (a["dx"], a["dy"])
        for a in page.eval_on_selector("#canvas", "e => e.drawnArrows")
    }
    assert drawn["P"] == pytest.approx((3 * math.cos(alpha), 3 * math.sin(alpha)), rel=1e-12)
    assert page.problems == []
