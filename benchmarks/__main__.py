# ruff: noqa: B023  (each closure is called within the loop iteration that defines it)
"""``python -m benchmarks [--quick] [--json FILE] [--out DIR]``: vecmech side by side with
the chapter's loop, REBOUND and SciPy, and its own scaling. Prints medians, min-max and
ratios. Figures go to ``--out`` (default ``benchmarks/out/``, not tracked); nothing
tracked is rewritten unless ``--out benchmarks/results`` asks for it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

import vecmech as vm

from .chapter_loop import launch_experiment
from .explorer import bench_explorer

G = 9.81
OUT = Path(__file__).parent / "out"  # ignored by git; --out changes it


def timed(fn: Callable[[], Any]) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def pair(
    a: Callable[[], Any], b: Callable[[], Any], repeats: int
) -> tuple[list[float], list[float]]:
    """Round-robin A B A B ..., after one warm-up of each."""
    a()
    b()
    ta, tb = [], []
    for _ in range(repeats):
        ta.append(timed(a))
        tb.append(timed(b))
    return ta, tb


def stats(ts: list[float]) -> dict[str, float]:
    return {"median": statistics.median(ts), "min": min(ts), "max": max(ts)}


ROWS: list[dict[str, Any]] = []


def row(
    name: str,
    a_label: str,
    ta: list[float],
    b_label: str | None = None,
    tb: list[float] | None = None,
    rate: tuple[float, str] | None = None,
    note: str = "",
) -> None:
    r: dict[str, Any] = {"name": name, "a": a_label, "a_s": stats(ta), "note": note}
    if tb is not None:
        r["b"] = b_label
        r["b_s"] = stats(tb)
        ratios = [y / x for x, y in zip(ta, tb, strict=True)]
        r["ratio_b_over_a"] = stats(ratios)
    if rate is not None:
        r["rate"] = {"value": rate[0] / statistics.median(ta), "unit": rate[1]}
    ROWS.append(r)
    line = (
        f"{name:<44} {a_label}: {r['a_s']['median']:.4g} s [{r['a_s']['min']:.3g}-"
        f"{r['a_s']['max']:.3g}]"
    )
    if tb is not None:
        line += (
            f" | {b_label}: {r['b_s']['median']:.4g} s | ratio {r['ratio_b_over_a']['median']:.3g}x"
        )
    if rate is not None:
        line += f" | {r['rate']['value']:.3g} {rate[1]}"
    print(line + (f"  ({note})" if note else ""), flush=True)


def fan_system(n: int, seed: int = 0) -> vm.System:
    rng = np.random.default_rng(seed)
    sp = rng.uniform(5, 25, n)
    an = np.radians(rng.uniform(5, 85, n))
    v = np.stack([sp * np.cos(an), sp * np.sin(an)], axis=1)
    return vm.System.from_arrays(np.zeros((n, 2)), v, np.ones(n))


def bench_chapter(repeats: int) -> None:
    angles = np.linspace(5, 85, 80)

    def ours(engine: str) -> np.ndarray:
        th = np.radians(angles)
        s = vm.System(2)
        s.add_particles(
            np.zeros((80, 2)), 15.0 * np.stack([np.cos(th), np.sin(th)], 1), np.ones(80)
        )
        r = vm.simulate(
            s,
            [vm.UniformGravity([0.0, -G])],
            method="euler-cromer",
            dt=0.02,
            max_steps=2000,
            engine=engine,  # type: ignore[arg-type]
            events=[vm.Plane("ground", "y", 0.0, freeze=True, locate="step")],
        )
        return r.x[-1, :, 0]

    assert np.allclose(ours("auto"), launch_experiment(), rtol=1e-12)
    loop: list[float] = []
    for engine in ("auto", "compiled"):
        ta, tb = pair(lambda: ours(engine), launch_experiment, repeats)
        loop += tb
        row(f"1. chapter launch experiment ({engine})", "vecmech", ta, "chapter loop", tb)
    # The same call repeated back to back, as in a loop of many small runs: on the
    # benchmark machine a call that follows milliseconds of other work runs about
    # twice as slowly (cold caches and branch predictors, fresh pages), which row 1
    # includes by design.
    ts = [timed(lambda: ours("auto")) for _ in range(max(repeats, 1) * 10)]
    ratio = statistics.median(loop) / statistics.median(ts)
    row(
        "1c. the same vecmech call, back to back (auto)",
        "vecmech",
        ts,
        note=f"{ratio:.3g}x the median chapter loop above; informational",
    )


def bench_fan(n: int, repeats: int) -> None:
    s = fan_system(n)
    ev = [vm.Plane("ground", "y", 0.0, "down", freeze=True)]
    for label, forces, method, dt in (
        (
            "2a. fan, gravity, euler-cromer dt 0.02",
            [vm.UniformGravity([0, -G])],
            "euler-cromer",
            0.02,
        ),
        (
            "2b. fan, gravity + quadratic drag, rk4 dt 0.01",
            [vm.UniformGravity([0, -G]), vm.QuadraticDrag(0.005)],
            "rk4",
            0.01,
        ),
    ):
        res: list[Any] = []

        def go(forces: list[Any] = forces, method: str = method, dt: float = dt) -> None:
            res.append(
                vm.simulate(
                    s, forces, method=method, dt=dt, max_steps=100_000, events=ev, record="ends"
                )
            )

        go()
        steps = float(np.sum(res[-1].particle_steps))
        ts = [timed(go) for _ in range(repeats)]
        peak = peak_bytes(go)
        res.clear()
        trajectory = 2 * 8 * n * 2 * (steps / n)  # x and v at every step, (k, n, 2)
        row(
            label,
            f"vecmech {n} launches",
            ts,
            rate=(steps, "particle-steps/s"),
            note=f"{os.cpu_count()} cores, exact landing, summaries only; peak memory "
            f"{peak / 2**20:.0f} MiB (a recorded trajectory would take "
            f"{trajectory / 2**30:.1f} GiB)",
        )


def peak_bytes(fn: Callable[[], Any]) -> int:
    """Peak traced allocation of one (untimed) call; numpy reports its buffers."""
    import tracemalloc

    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def bench_latency(repeats: int) -> None:
    """Import time and first-call latency in fresh processes (kernels load from the
    disk cache, compiled by the warm-up before), against the warm call."""
    import subprocess

    code = (
        "import time; t0 = time.perf_counter(); import vecmech as vm, numpy as np; "
        "t1 = time.perf_counter(); s = vm.System.from_arrays(np.zeros((1000, 2)), "
        "np.full((1000, 2), 10.0), np.ones(1000)); "
        "go = lambda: vm.simulate(s, [vm.UniformGravity([0, -9.81])], "
        "method='euler-cromer', dt=0.02, max_steps=10_000, record='ends', "
        "events=[vm.Plane('ground', 'y', 0.0, freeze=True)], engine='compiled'); "
        "t2 = time.perf_counter(); go(); t3 = time.perf_counter(); go(); "
        "t4 = time.perf_counter(); print(t1 - t0, t3 - t2, t4 - t3)"
    )

    def fresh() -> list[float]:
        out = subprocess.run(
            [sys.executable, "-c", code], check=True, capture_output=True, text=True
        ).stdout
        return [float(w) for w in out.split()]

    fresh()  # compiles the kernel into the disk cache if it is not there yet
    runs = [fresh() for _ in range(repeats)]
    imp, first, warm = ([r[k] for r in runs] for k in range(3))
    row("0a. import vecmech (fresh process)", "import", imp)
    row(
        "0b. first compiled call, 1000 launches",
        "warm call",
        warm,
        "first call in a fresh process",
        first,
        note="kernel loaded from the disk cache",
    )


def bench_gravity(
    repeats: int, sizes: tuple[int, ...], budget: float = 2e8
) -> list[tuple[int, float]]:
    """REBOUND's ``basic`` gravity is one thread; ours runs on one thread, then on all.
    Each run takes about ``budget`` pair evaluations."""
    import numba

    from vecmech.compiled.gravity import gravity_forces

    try:
        import rebound
    except ImportError:
        print("3. direct-sum gravity: REBOUND not installed (pip install '.[bench]'); skipped")
        return []
    out = []
    for n in sizes:
        rng = np.random.default_rng(n)
        x = rng.normal(size=(n, 3))
        v = 0.1 * rng.normal(size=(n, 3))
        m = np.full(n, 1.0 / n)
        eps = 1e-3
        steps = max(10, int(budget / n**2))
        s = vm.System.from_arrays(x, v, m)
        f = [vm.NewtonianGravity(1.0, softening=eps)]

        def ours() -> None:
            vm.simulate(s, f, method="verlet", dt=1e-4, max_steps=steps, record="ends")

        # one REBOUND simulation is built once and copied for each timed run, as our
        # System is built once outside the timing
        base = rebound.Simulation()
        base.G, base.softening, base.integrator, base.gravity, base.dt = (
            1.0,
            eps,
            "leapfrog",
            "basic",
            1e-4,
        )
        for i in range(n):
            base.add(m=m[i], x=x[i, 0], y=x[i, 1], z=x[i, 2], vx=v[i, 0], vy=v[i, 1], vz=v[i, 2])

        def theirs() -> None:
            base.copy().steps(steps)

        # accelerations against REBOUND's at its drift-kick-drift midpoint
        sim = base.copy()
        sim.steps(1)
        a_reb = np.array([[p.ax, p.ay, p.az] for p in sim.particles])
        fmid, _ = gravity_forces(x + 0.5e-4 * v, m, 1.0, eps**2)
        rel = float(np.max(np.abs(fmid / m[:, None] - a_reb)) / np.max(np.abs(a_reb)))
        pairs = n * (n - 1) / 2 * steps
        threads = numba.get_num_threads()
        for nt in sorted({1, threads}):
            numba.set_num_threads(nt)
            try:
                ta, tb = pair(ours, theirs, repeats)
            finally:
                numba.set_num_threads(threads)
            row(
                f"3. direct sum N={n}, verlet, {nt} thread{'s' if nt > 1 else ''}",
                "vecmech",
                ta,
                "REBOUND leapfrog",
                tb,
                rate=(pairs, "pairs/s"),
                note=f"accel rel. diff {rel:.1e}, {steps} steps",
            )
        out.append((n, statistics.median(ta) / steps))
    return out


def bench_busy(repeats: int, sizes: tuple[int, ...]) -> None:
    """Direct-sum gravity while other processes keep every core busy: all threads
    against one. A busy machine should cost about the share of cores it lost, not
    a scheduler time slice a step (vecmech.cpu)."""
    import subprocess

    import numba

    threads = numba.get_num_threads()
    busy = [
        subprocess.Popen(
            [
                sys.executable,
                "-c",
                "import time\nend = time.time() + 600\nwhile time.time() < end: pass",
            ]
        )
        for _ in range(os.cpu_count() or 1)
    ]
    try:
        for n in sizes:
            rng = np.random.default_rng(n)
            s = vm.System.from_arrays(
                rng.normal(size=(n, 3)), 0.1 * rng.normal(size=(n, 3)), np.full(n, 1.0 / n)
            )
            f = [vm.NewtonianGravity(1.0, softening=1e-3)]
            steps = max(20, int(2e7 / n**2))

            def go(nt: int) -> None:
                numba.set_num_threads(nt)
                try:
                    vm.simulate(s, f, method="verlet", dt=1e-4, max_steps=steps, record="ends")
                finally:
                    numba.set_num_threads(threads)

            ta, tb = pair(lambda: go(threads), lambda: go(1), repeats)
            row(
                f"7. busy machine, direct sum N={n}",
                f"{threads} threads",
                [t / steps for t in ta],
                "1 thread",
                [t / steps for t in tb],
                note=f"{len(busy)} busy processes beside; per step",
            )
    finally:
        for p in busy:
            p.kill()
            p.wait()


SCENARIOS = Path(__file__).parent / "scenarios"


def chapter_rate(repeats: int) -> tuple[float, list[float]]:
    """Particle-steps per second of the chapter loop (its 80-angle experiment)."""
    from . import chapter_loop

    steps = [0]
    step = chapter_loop.ChapterParticle.apply_forces

    def counting(self: Any, forces: list[np.ndarray], dt: float) -> None:
        steps[0] += 1
        step(self, forces, dt)

    chapter_loop.ChapterParticle.apply_forces = counting  # type: ignore[method-assign]
    try:
        launch_experiment()
    finally:
        chapter_loop.ChapterParticle.apply_forces = step  # type: ignore[method-assign]
    ts = [timed(launch_experiment) for _ in range(repeats)]
    return steps[0] / statistics.median(ts), ts


def _high_water_mib(pid: int) -> float:
    """A running process's peak resident memory so far (VmHWM, MiB). Its rusage would
    count the parent's memory at the fork that made it, which here is large."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024
    except (OSError, ValueError):
        pass
    return 0.0


def fresh(
    args: list[str], repeats: int, peak: list[float] | None = None, cold: bool = False
) -> list[float]:
    """Wall times of fresh ``vecmech`` processes (after one untimed run, which leaves
    the compiled kernels in the disk cache as a user's second run finds them); each
    process's peak memory (MiB, its VmHWM read every 5 ms until it exits) goes to
    ``peak``. With ``cold``, each process gets an empty kernel cache of its own
    (``NUMBA_CACHE_DIR`` a new directory), as on a fresh machine, and no untimed
    run comes first. The processes write Python's bytecode caches, as Python
    does by default on a user's machine, whatever ``PYTHONDONTWRITEBYTECODE`` says
    here (with it, every process compiles vecmech's modules from source again:
    0.1-0.2 s more on the 2-core machine of the tables)."""
    import shutil
    import subprocess
    import tempfile

    user = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}

    def once() -> float:
        out = tempfile.mkdtemp(prefix="vecmech-bench-")
        argv = [a.replace("{out}", f"{out}/o") for a in args]
        env = {**user, "NUMBA_CACHE_DIR": f"{out}/kernels"} if cold else user
        t = time.perf_counter()
        p = subprocess.Popen(
            [sys.executable, "-m", "vecmech", *argv],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=env,
        )
        hwm = 0.0
        while p.poll() is None:
            hwm = max(hwm, _high_water_mib(p.pid))
            time.sleep(0.005)
        dt = time.perf_counter() - t
        shutil.rmtree(out)
        if p.returncode != 0:
            raise RuntimeError(f"vecmech {' '.join(args)} exited {p.returncode}")
        if peak is not None:
            peak.append(hwm)
        return dt

    if not cold:
        once()
    return [once() for _ in range(repeats)]


def bench_first_impression(repeats: int) -> None:
    """The README's main job, as a newcomer runs it: fresh ``vecmech demo`` processes
    with the kernels in the disk cache, and on an empty kernel cache."""
    load = os.getloadavg()[0]
    warm = fresh(["demo", "--out", "{out}", "--quiet"], repeats)
    cold = fresh(["demo", "--out", "{out}", "--quiet"], repeats, cold=True)
    row(
        "14. vecmech demo (fresh process)",
        "kernels cached",
        warm,
        "empty kernel cache",
        cold,
        note=f"install excluded; load average {load:.2f} at the start",
    )


def bench_kernel_compile(repeats: int) -> None:
    """What one per-particle kernel variant costs to compile on a fresh machine: a
    fresh process on an empty kernel cache runs 200 launches (verlet, an exact
    landing) on one thread, then on two, timing each first run."""
    import subprocess
    import tempfile

    code = (
        "import time, numpy as np, vecmech as vm; from vecmech.engine import Problem, fan; "
        "s = vm.System.from_arrays(np.zeros((200, 2)), np.full((200, 2), 10.0), np.ones(200)); "
        "p = Problem.build(s, [vm.UniformGravity([0, -9.81])], method='verlet', dt=0.02, "
        "max_steps=3000, record='ends', events=[vm.Plane('ground', 'y', 0.0, freeze=True)]); "
        "t0 = time.perf_counter(); fan.run_fan(p, parallel=False); t1 = time.perf_counter(); "
        "fan.run_fan(p, parallel=True); t2 = time.perf_counter(); print(t1 - t0, t2 - t1)"
    )
    runs = []
    for _ in range(repeats):
        env = {**os.environ, "NUMBA_CACHE_DIR": tempfile.mkdtemp(prefix="vecmech-bench-")}
        out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True,
                             text=True, env=env).stdout  # fmt: skip
        runs.append([float(w) for w in out.split()])
    row(
        "17. one per-particle kernel variant, empty kernel cache (fresh process)",
        "first run on one thread",
        [r[0] for r in runs],
        "then on two",
        [r[1] for r in runs],
        note="verlet, 200 launches, exact landing; the kernel's other functions compile too",
    )


def bench_cli(repeats: int, quick: bool) -> list[tuple[int, float]]:
    """What a user runs: fresh ``vecmech`` processes on scenario files, beside the
    chapter loop measured in the same run; and the time to build a scenario by size."""
    from vecmech.scenario import Scenario

    rate, loop = chapter_rate(repeats)
    row("8. chapter loop (the baseline of the rows below)", "chapter loop", loop,
        note=f"{rate:.3g} particle-steps/s")  # fmt: skip
    row("8a. vecmech --help (fresh process)", "vecmech", fresh(["--help"], repeats))
    row(
        "8b. vecmech run projectile.toml (fresh process)",
        "vecmech",
        fresh(["run", "projectile"], repeats),
    )
    files = [("8c", "fan-100k-drag.toml", 100_000)]
    if not quick:
        files.append(("8d", "fan-1m-gravity.toml", 1_000_000))
    for tag, name, n in files:
        path = SCENARIOS / name
        r = Scenario.from_file(path).run()
        steps = float(np.sum(r.particle_steps))
        del r
        peaks: list[float] = []
        ts = fresh(["run", str(path), "--out", "{out}", "--quiet"], repeats, peaks)
        cli_rate = steps / statistics.median(ts)
        row(
            f"{tag}. vecmech run {name} --out (fresh process)",
            f"{n} shots",
            ts,
            rate=(steps, "particle-steps/s"),
            note=f"{cli_rate / rate:.0f}x the chapter loop's particle-steps/s, process start "
            f"to exit, tables written; peak memory {statistics.median(peaks):.0f} MiB",
        )
    builds = []
    text = (SCENARIOS / "fan-1m-gravity.toml").read_text()
    for side in (100, 316) if quick else (100, 316, 1000):
        doc = text.replace("count = 1000 }", f"count = {side} }}")
        ts = [timed(lambda: Scenario.from_string(doc).build()) for _ in range(repeats)]
        builds.append((side * side, statistics.median(ts)))
        row(f"8e. build a scenario of {side * side} shots", "load + validate + build", ts)
    return builds


def bench_solve_ivp(n: int, repeats: int) -> None:
    from scipy.integrate import solve_ivp

    rng = np.random.default_rng(4)
    sp = rng.uniform(5, 25, n)
    an = np.radians(rng.uniform(5, 85, n))
    v0 = np.stack([sp * np.cos(an), sp * np.sin(an)], 1)
    c = 0.005

    def rhs(t: float, y: np.ndarray) -> list[float]:
        vx, vy = y[2], y[3]
        s = math.hypot(vx, vy)
        return [vx, vy, -c * s * vx, -G - c * s * vy]

    def ground(t: float, y: np.ndarray) -> float:
        return y[1]

    ground.terminal, ground.direction = True, -1  # type: ignore[attr-defined]
    sub = min(n, 300)

    def theirs(rtol: float = 1e-6, k: int = sub) -> np.ndarray:
        out = []
        for i in range(k):
            r = solve_ivp(
                rhs,
                (0, 100),
                [0, 0, *v0[i]],
                rtol=rtol,
                atol=rtol * 1e-3,
                events=ground,
                first_step=1e-3,
            )
            out.append(r.y_events[0][0][0] if r.y_events[0].size else r.y[0, -1])
        return np.asarray(out)

    s = vm.System.from_arrays(np.zeros((n, 2)), v0, np.ones(n))
    forces = [vm.UniformGravity([0, -G]), vm.QuadraticDrag(c)]
    ev = [vm.Plane("ground", "y", 0.0, "down", freeze=True)]

    def ours() -> np.ndarray:
        r = vm.simulate(
            s,
            forces,
            method="rk4",
            dt=0.01,
            max_steps=100_000,
            events=ev,
            record="ends",
            engine="compiled",
        )
        return r.x[-1, :sub, 0]

    ref = theirs(1e-12)
    err_ours = float(np.max(np.abs(ours() - ref)))
    err_theirs = float(np.max(np.abs(theirs() - ref)))
    ta, tb = pair(ours, theirs, repeats)
    tb_scaled = [t * n / sub for t in tb]
    row(
        f"4. quadratic drag, {n} trajectories",
        "vecmech rk4 dt 0.01",
        ta,
        "solve_ivp RK45 rtol 1e-6",
        tb_scaled,
        note=f"landing error vs rtol 1e-12 reference: ours {err_ours:.1e} m, "
        f"solve_ivp {err_theirs:.1e} m; solve_ivp timed on {sub} and scaled",
    )


def bench_scaling(
    grav: list[tuple[int, float]],
    repeats: int,
    quick: bool,
    builds: list[tuple[int, float]] | None = None,
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fan = []
    for n in (10_000, 100_000) if quick else (10_000, 100_000, 1_000_000):
        s = fan_system(n, 1)
        ev = [vm.Plane("ground", "y", 0.0, "down", freeze=True)]

        def go(s: vm.System = s) -> None:
            vm.simulate(
                s,
                [vm.UniformGravity([0, -G])],
                method="euler-cromer",
                dt=0.02,
                max_steps=100,
                events=ev,
                record="ends",
                engine="compiled",
            )

        go()
        fan.append((n, statistics.median([timed(go) for _ in range(repeats)]) / 100))
    tree = _tree_times(repeats, quick)
    fig, axs = plt.subplots(1, 3 if builds else 2, figsize=(16 if builds else 11, 4.2),
                            layout="constrained")  # fmt: skip
    _loglog(axs[0], grav, 2, "vecmech direct sum", "bodies N", "time per step (s)",
            "Direct-sum and tree gravity")  # fmt: skip
    _loglog(axs[0], tree, 3, "vecmech tree (theta 0.5, quadrupoles)", "bodies N",
            "time per step (s)", "Direct-sum and tree gravity")  # fmt: skip
    _loglog(axs[1], fan, 1, "vecmech fan", "particles n", "time per step (s)",
            "Independent particles (euler-cromer, exact landing)")  # fmt: skip
    if builds:
        _loglog(axs[2], builds, 1, "vecmech: load, validate, build",
                "shots in the [[launches]] grid", "time (s)", "Building a scenario")  # fmt: skip
    OUT.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT / "scaling.png", dpi=100)
    plt.close(fig)
    print(f"5. scaling: fan {fan}, direct sum {grav}, tree {tree} -> {OUT / 'scaling.png'}")


def _tree_times(repeats: int, quick: bool) -> list[tuple[int, float]]:
    """The median time of one tree force evaluation of a Plummer sphere of N bodies."""
    from vecmech.clusters import plummer
    from vecmech.compiled.tree import tree_forces

    out = []
    for n in (4000, 16000, 64000) if quick else (4000, 16000, 64000, 256000, 1_000_000):
        s = plummer(n, seed=5)
        x, m = np.ascontiguousarray(s.x), s.m
        tree_forces(x, m, 1.0, 1e-4, 0.5, 2)
        out.append((n, statistics.median([timed(lambda: tree_forces(x, m, 1.0, 1e-4, 0.5, 2))
                                          for _ in range(repeats)])))  # fmt: skip
    return out


def _loglog(
    ax: Any,
    points: list[tuple[int, float]],
    power: int,
    label: str,
    xlabel: str,
    ylabel: str,
    title: str,
) -> None:
    """Measured ``(size, time)`` points on log axes beside the line ``∝ size**power``
    (``power`` 3: ``∝ N log N``)."""
    if points:
        n, t = (np.asarray(c, dtype=float) for c in zip(*points, strict=True))
        ax.loglog(n, t, "o-", label=label)
        if power == 3:
            ax.loglog(n, t[0] * (n * np.log(n)) / (n[0] * np.log(n[0])), "k--", label="∝ N log N")
        else:
            ax.loglog(n, t[0] * (n / n[0]) ** power, "k:", label="∝ N²" if power == 2 else "∝ n")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend()


def bench_sweeps(repeats: int, quick: bool) -> None:
    from dask.distributed import Client, LocalCluster

    from vecmech.sweep import sweep

    spring = {
        "simulation": {
            "dimensions": 1,
            "method": "rk4",
            "dt": 0.01,
            "t_end": 10.0,
            "record": "ends",
        },
        "particles": [{"name": "bob", "mass": 1.0, "position": [1.0]}],
        "forces": [
            {
                "kind": "spring",
                "name": "spring",
                "particle": "bob",
                "anchor": [0.0],
                "k": 4.0,
                "damping": 0.1,
            }
        ],
    }
    runs = 40 if quick else 2000
    times = {}
    for workers in (1, 2):
        with (
            LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            ) as cl,
            Client(cl) as client,
        ):
            sweep(spring, {"forces.spring.damping": [0.1, 0.2]}, client=client)  # warm up
            times[workers] = [
                timed(
                    lambda: sweep(
                        spring,
                        {"forces.spring.damping": f"0:1:{runs}"},
                        client=client,
                    )
                )
                for _ in range(repeats)
            ]
    row(f"6a. sweep, {runs} damped-spring runs", "2 workers", times[2], "1 worker", times[1])
    launch = {
        "simulation": {"dimensions": 2, "method": "verlet", "dt": 0.02, "max_steps": 10000},
        "particles": [{"name": "ball", "mass": 1.0, "speed": "15 m/s", "angle": "45 deg"}],
        "forces": [{"kind": "uniform_gravity", "name": "gravity", "g": [0.0, -G]}],
        "events": [{"name": "ground", "axis": "y", "terminal": True}],
    }
    n = 100 if quick else 1000
    with (
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cl,
        Client(cl) as client,
    ):
        spec = {"particles.ball.angle": f"5deg:85deg:{n}"}
        ta, tb = pair(
            lambda: sweep(launch, spec),
            lambda: sweep(launch, spec, client=client, batch=False, chunk_size=1),
            repeats,
        )
    row(f"6b. launch sweep, {n} angles", "one compiled batch", ta, "one Dask task per run", tb)


def fresh_row(label: str, path: Path, what: str, rate: tuple[float, str], repeats: int) -> None:
    """The row of fresh ``vecmech run FILE --out`` processes on a scenario file."""
    peaks: list[float] = []
    ft = fresh(["run", str(path), "--out", "{out}", "--quiet"], repeats, peaks)
    row(
        f"{label}. vecmech run {path.name} --out (fresh process)",
        what,
        ft,
        rate=rate,
        note=f"process start to exit, tables written; peak memory "
        f"{statistics.median(peaks):.0f} MiB",
    )


def bench_box(repeats: int) -> None:
    """Balls bouncing in a box (restitution 0.9, 10 s): the compiled executor takes
    each ball through its own contacts (O(1) a contact); the numpy driver re-steps
    the whole system at every contact, so it is timed on a hundred of the balls,
    beside the compiled executor on the same hundred."""
    from vecmech.scenario import Scenario

    path = SCENARIOS / "box-10k.toml"
    setup = Scenario.from_file(path).build()
    problem = setup.problem
    kw: dict[str, Any] = dict(
        method="verlet", dt=problem.dt, t_end=problem.t_end, boundary=problem.boundary,
        record="ends",
    )  # fmt: skip
    forces = problem.forces.forces
    sysm = problem.system
    res: list[Any] = []

    def run(s: vm.System, engine: str) -> None:
        res.append(vm.simulate(s, forces, engine=engine, **kw))

    run(sysm, "compiled")
    contacts = len(res[-1].contacts)
    ts = [timed(lambda: run(sysm, "compiled")) for _ in range(repeats)]
    row(
        "9a. 10,000 balls in a box, e = 0.9, 10 s, verlet dt 0.01",
        "compiled",
        ts,
        rate=(contacts, "contacts/s"),
        note=f"{contacts} contacts, each at its exact time; {os.cpu_count()} cores",
    )
    idx = np.arange(0, sysm.n, sysm.n // 100)
    small = vm.System.from_arrays(sysm.x[idx], sysm.v[idx], sysm.m[idx])
    res.clear()
    tc, tn = pair(lambda: run(small, "compiled"), lambda: run(small, "numpy"), repeats)
    a, b = res[-2], res[-1]
    # (the driver splits every ball's step at each contact; verlet is exact under
    # gravity, so the two differ by rounding only)
    dx = float(np.abs(a.x[-1] - b.x[-1]).max())
    row(
        "9b. 100 of those balls: compiled vs the numpy driver",
        "compiled",
        tc,
        "numpy driver",
        tn,
        rate=(len(a.contacts), "contacts/s"),
        note=f"{len(a.contacts)} and {len(b.contacts)} contacts; final positions within {dx:.1g} m",
    )
    fresh_row("9c", path, "10,000 balls", (contacts, "contacts/s"), repeats)


def bench_bodies(repeats: int, quick: bool) -> None:
    """A few bodies stepped together: the compiled whole-system executor against the
    numpy driver and REBOUND's leapfrog on the same steps (three bodies, one force
    evaluation a step each); a fresh ``vecmech run`` of a million steps; and one
    ball in a box by the chapter's clamp rule."""
    from vecmech.scenario import Scenario

    path = SCENARIOS / "three-body-1m.toml"
    problem = Scenario.from_file(path).build().problem
    sysm, forces = problem.system, problem.forces.forces
    steps = 5_000 if quick else 20_000
    kw: dict[str, Any] = dict(method="verlet", dt=problem.dt, max_steps=steps, record_every=100)
    res: list[Any] = []

    def ours(engine: str) -> None:
        res.append(vm.simulate(sysm, forces, engine=engine, **kw))

    tc, tn = pair(lambda: ours("compiled"), lambda: ours("numpy"), repeats)
    same = np.array_equal(res[-2].x, res[-1].x)
    row(
        f"10a. 3 bodies, {steps} verlet steps",
        "compiled",
        tc,
        "numpy driver",
        tn,
        rate=(steps, "steps/s"),
        note=f"states {'equal to the bit' if same else 'DIFFER'}",
    )
    try:
        import rebound
    except ImportError:
        print("10a. REBOUND not installed (pip install '.[bench]'); its row skipped")
    else:
        base = rebound.Simulation()
        base.G, base.integrator, base.gravity, base.dt = 1.0, "leapfrog", "basic", problem.dt
        for i in range(sysm.n):
            (x, y), (vx, vy) = sysm.x[i], sysm.v[i]
            base.add(m=float(sysm.m[i]), x=x, y=y, vx=vx, vy=vy)
        tc, tr = pair(lambda: ours("compiled"), lambda: base.copy().steps(steps), repeats)
        row(
            f"10b. 3 bodies, {steps} steps: vecmech vs REBOUND leapfrog",
            "vecmech compiled",
            tc,
            "REBOUND",
            tr,
            rate=(steps, "steps/s"),
            note="REBOUND records nothing; vecmech every 100th step",
        )
    fresh_row("10c", path, "1e6 steps", (1e6, "steps/s"), repeats)
    ball = vm.System.from_arrays([[0.0, 4.0]], [[3.0, 5.0]], [1.0])
    box = vm.Box([-5.0, 0.0], [5.0, 8.0], restitution=0.85, resolve="clamp")
    gravity = [vm.UniformGravity([0.0, -9.81])]
    cl: list[Any] = []

    def clamp(engine: str) -> None:
        cl.append(vm.simulate(ball, gravity, dt=0.01, t_end=10.0, boundary=box, engine=engine))

    tc, tn = pair(lambda: clamp("compiled"), lambda: clamp("numpy"), repeats)
    row(
        "10d. a ball in a box by the clamp rule, 1000 steps",
        "compiled",
        tc,
        "numpy driver",
        tn,
        note=f"{len(cl[-1].contacts)} contacts in both"
        if len(cl[-1].contacts) == len(cl[-2].contacts)
        else "contact counts DIFFER",
    )


def bench_tree(repeats: int, quick: bool) -> None:
    """Tree gravity: one force evaluation of a Plummer sphere (the tree built and
    walked) against pytreegrav's at the same opening angle, both on all cores,
    with each one's RMS relative force error on 1,000 bodies against the direct
    sum; and the crossover against our direct sum."""
    from vecmech.clusters import plummer
    from vecmech.compiled.gravity import gravity_forces
    from vecmech.compiled.tree import tree_forces

    try:
        from pytreegrav import Accel
    except ImportError:
        print("11. tree gravity: pytreegrav not installed (pip install '.[bench]'); skipped")
        Accel = None
    for n in (100_000,) if quick else (100_000, 1_000_000):
        s = plummer(n, seed=11)
        x, m = np.ascontiguousarray(s.x), s.m
        probe = np.random.default_rng(0).choice(n, 1000, replace=False)
        ref = _direct_on(x, m, probe)
        for order in (0, 2):
            out: list[Any] = []

            def ours() -> None:
                out.append(tree_forces(x, m, 1.0, 0.0, 0.5, order)[0] / m[:, None])

            if Accel is None:
                ta = [timed(ours) for _ in range(repeats)]
                row(f"11. tree N={n}, theta 0.5, order {order}", "vecmech", ta)
                continue
            quad = order == 2
            eps = np.zeros(n)

            def theirs() -> None:
                out.append(Accel(x, m, softening=eps, theta=0.5, quadrupole=quad, parallel=True))

            ta, tb = pair(ours, theirs, repeats)
            e_ours, e_theirs = (_rms(a[probe], ref) for a in out[-2:])
            row(
                f"11. tree N={n:.0e}, theta 0.5, {'quadrupoles' if quad else 'monopoles'}",
                "vecmech",
                ta,
                "pytreegrav",
                tb,
                note=f"RMS force error {e_ours:.2g} ours, {e_theirs:.2g} theirs",
            )
    for n in (1000, 4000, 16000):
        s = plummer(n, seed=12)
        x, m = np.ascontiguousarray(s.x), s.m
        td, tt = pair(
            lambda: gravity_forces(x, m, 1.0, 1e-4), lambda: tree_forces(x, m, 1.0, 1e-4, 0.5, 2),
            repeats,
        )  # fmt: skip
        row(f"11c. N={n}: tree (theta 0.5, quadrupoles) vs direct", "direct", td, "tree", tt)


def _rebound_ias15(system: vm.System, mode: str) -> Any:
    """A REBOUND simulation of ``system`` (G = 1) by its IAS15 with the step-size
    rule ``mode`` (``"global"``: Rein & Spiegel 2015, ours; ``"prs23"``: its
    default since 2024), 2-D systems in the plane."""
    import rebound

    sim = rebound.Simulation()
    sim.G, sim.integrator, sim.dt = 1.0, "ias15", 1e-3
    sim.integrator.adaptive_mode = mode
    for i in range(system.n):
        (x, y), (vx, vy) = system.x[i], system.v[i]
        sim.add(m=float(system.m[i]), x=x, y=y, vx=vx, vy=vy)
    return sim


def bench_ias15(repeats: int, quick: bool) -> None:
    """IAS15 against REBOUND's IAS15 on a Kepler orbit of eccentricity 0.9 and on
    the Pythagorean three-body problem, both by each step-size rule (the 2024
    timescale rule and the 2015 one) and each by its default (ours: the longer
    step of the two): time, steps and the relative energy error at the end,
    each; and a fresh ``vecmech run`` of the Pythagorean problem."""
    from vecmech.scenario import Scenario

    e, orbits = 0.9, 100 if quick else 1000
    kepler = vm.System(dimensions=2)
    kepler.add_particle("sun", mass=1.0, position=[0, 0], velocity=[0, 0])
    kepler.add_particle("planet", mass=1e-12, position=[1 - e, 0],
                        velocity=[0, math.sqrt((1 + e) / (1 - e))])  # fmt: skip
    path = SCENARIOS / "pythagorean.toml"
    pyth = Scenario.from_file(path).build().problem.system
    try:
        import rebound
    except ImportError:
        rebound = None
        print("12. REBOUND not installed (pip install '.[bench]'); its rows skipped")
    for label, system, t_end in (
        (f"12a. Kepler e = 0.9, {orbits} orbits", kepler, orbits * 2 * math.pi),
        ("12b. Pythagorean problem to t = 70", pyth, 70.0),
    ):
        ours: list[Any] = []
        theirs: list[Any] = []

        def run_ours(mode: str, system: vm.System = system, t_end: float = t_end) -> None:
            gravity = [vm.NewtonianGravity(G=1.0)]
            ours.append(vm.simulate(system, gravity, method=vm.IAS15(rule=mode), dt=1e-3,
                                    t_end=t_end, record="ends", engine="compiled"))  # fmt: skip

        def run_theirs(mode: str, system: vm.System = system, t_end: float = t_end) -> None:
            sim = _rebound_ias15(system, mode)
            e0 = sim.energy()
            sim.integrate(t_end, exact_finish_time=1)
            theirs.append((sim.steps_done, abs((sim.energy() - e0) / e0)))

        if rebound is None:
            row(label, "vecmech", [timed(lambda: run_ours("prs23")) for _ in range(repeats)])
            continue
        for mode, theirs_mode, rule in (
            ("prs23", "prs23", "both by the 2024 rule"),
            ("global", "global", "both by the 2015 rule"),
            ("auto", "prs23", "each by its default rule"),
        ):
            ta, tb = pair(lambda mode=mode: run_ours(mode),
                          lambda mode=theirs_mode: run_theirs(mode), repeats)  # fmt: skip
            r = ours[-1]
            E = r.kinetic + r.potential
            row(f"{label}, {rule}", f"vecmech {mode}", ta, f"REBOUND {theirs_mode}", tb,
                note=f"steps {r.steps} vs {theirs[-1][0]}; |dE/E| at the end "
                     f"{abs((E[-1] - E[0]) / E[0]):.2g} vs {theirs[-1][1]:.2g}")  # fmt: skip
    fresh_row("12c", path, "to t = 70", (1.0, "runs/s"), repeats)


def _rebound_gas(system: vm.System, dt: float, search: str = "tree") -> Any:
    """A REBOUND simulation of a 2-D disk gas in the unit square: no gravity, a
    periodic box (REBOUND has no hard walls), its collision ``search`` (``tree``:
    overlaps at the end of a drift; ``linetree``: the straight paths over the
    step) and hard-sphere resolution, leapfrog at ``dt``, the disks in the plane
    z = 0."""
    import rebound

    sim = rebound.Simulation()
    sim.G, sim.gravity = 0.0, "none"
    sim.root_size, sim.N_root_x, sim.N_root_y, sim.N_root_z = 1.0, 1, 1, 1
    sim.boundary, sim.collision, sim.collision_resolve = "periodic", search, "hardsphere"
    sim.integrator, sim.dt = "leapfrog", dt
    for i in range(system.n):
        (x, y), (vx, vy) = system.x[i], system.v[i]
        sim.add(m=float(system.m[i]), r=float(system.r[i]), x=x - 0.5, y=y - 0.5, vx=vx, vy=vy)
    return sim


def bench_gas(repeats: int, quick: bool) -> None:
    """A gas of 10,000 hard disks at packing 0.3 in the unit square for 0.2 s: our
    compiled gas (every contact at its time, walls) against REBOUND's tree search
    with hard spheres (a periodic box; contacts seen only as overlaps at the end of
    a drift, so fewer at a larger step): time and the contacts each found; and a
    fresh ``vecmech run`` of ``gas-10k.toml`` (0.5 s)."""
    from vecmech import spheres

    n = 2000 if quick else 10_000
    gas = spheres.disk_gas(n, 0.3, seed=2)
    box = vm.Box([0, 0], [1, 1])
    t_end = 0.2
    ours: list[Any] = []

    def run_ours() -> None:
        ours.append(vm.simulate(gas, [], dt=0.01, t_end=t_end, boundary=box,
                                collisions=vm.Collisions(1.0), record="ends"))  # fmt: skip

    try:
        import rebound  # noqa: F401
    except ImportError:
        ts = [timed(run_ours) for _ in range(repeats)]
        row(f"13a. {n} disks, packing 0.3, 0.2 s", "vecmech gas", ts,
            rate=(len(ours[-1].collisions), "contacts/s"))  # fmt: skip
        print("13. REBOUND not installed (pip install '.[bench]'); its rows skipped")
    else:
        runs = [("tree", 0.01), ("tree", 0.001), ("tree", 0.0003), ("linetree", 0.01),
                ("linetree", 0.001)]  # fmt: skip
        for search, dt in runs:
            found: list[int] = []
            ta, tb = [timed(run_ours)], []
            for _ in range(repeats):  # (REBOUND's setup, adding the disks, is not timed)
                sim = _rebound_gas(gas, dt, search)
                tb.append(timed(lambda sim=sim: sim.integrate(t_end)))
                found.append(int(sim.collisions_log_n))
                ta.append(timed(run_ours))
            ta = ta[1:]
            row(f"13a. {n} disks, packing 0.3, 0.2 s, REBOUND dt {dt:g}", "vecmech gas", ta,
                f"REBOUND {search}", tb, rate=(len(ours[-1].collisions), "contacts/s"),
                note=f"contacts found {len(ours[-1].collisions)} vs {found[-1]}")  # fmt: skip
    if not quick:
        fresh_row("13b", SCENARIOS / "gas-10k.toml", "10,000 disks, 0.5 s",
                  (float(_gas_contacts()), "contacts/s"), repeats)  # fmt: skip
    bench_pair_search(repeats)


def bench_pair_search(repeats: int) -> None:
    """Where the numpy driver's pair search (``collisions.overlapping_boxes``)
    should change from numpy over all pairs to the compiled sweep and prune: a
    call of each on ``m`` boxes of a gas at packing 0.3 (warm, the median of
    100 calls), and what loading the sweep costs a fresh process."""
    from vecmech import spheres
    from vecmech.collisions import SMALL
    from vecmech.compiled.pair_search import overlapping_boxes as sweep

    def all_pairs(lo: np.ndarray, hi: np.ndarray) -> None:
        a, b = np.triu_indices(lo.shape[0], 1)
        np.any((lo[b] > hi[a]) | (lo[a] > hi[b]), axis=1)

    for m in (32, 64, 128, 256, 512):
        g = spheres.disk_gas(m, 0.3, seed=1)
        lo, hi = g.x - g.r[:, None], g.x + g.r[:, None]
        sweep(lo, hi)
        ta, tb = pair(lambda lo=lo, hi=hi: [all_pairs(lo, hi) for _ in range(100)],
                      lambda lo=lo, hi=hi: [sweep(lo, hi) for _ in range(100)],
                      repeats)  # fmt: skip
        row(f"13c. pair search, {m} spheres, 100 calls", "numpy all pairs", ta,
            "compiled sweep", tb, note=f"numpy below {SMALL + 1} spheres today")  # fmt: skip
    code = ("import numpy as np, time; t = time.perf_counter(); "
            "from vecmech.compiled.pair_search import overlapping_boxes as s; "
            "s(np.zeros((200, 2)), np.ones((200, 2))); print(time.perf_counter() - t)")  # fmt: skip
    loads = [float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                  check=True).stdout) for _ in range(repeats)]  # fmt: skip
    row("13c. loading the compiled sweep in a fresh process (import and first call)", "load", loads)


def _gas_contacts() -> int:
    """The contacts of ``gas-10k.toml``'s run (for the fresh row's rate)."""
    from vecmech.scenario import Scenario

    return len(Scenario.from_file(SCENARIOS / "gas-10k.toml").run().collisions)


def _direct_on(x: np.ndarray, m: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The direct-sum accelerations (G = 1, no softening) of the bodies ``rows``."""
    out = np.empty((rows.size, 3))
    for k, i in enumerate(rows):
        d = x - x[i]
        r2 = np.einsum("nd,nd->n", d, d)
        r2[i] = np.inf
        out[k] = (m / (r2 * np.sqrt(r2))) @ d
    return out


def _rms(a: np.ndarray, ref: np.ndarray) -> float:
    rel = np.linalg.norm(a - ref, axis=1) / np.linalg.norm(ref, axis=1)
    return float(np.sqrt(np.mean(rel**2)))


def _chain_start(n: int, link: float) -> tuple[np.ndarray, np.ndarray]:
    """A chain hanging straight down from the origin, turning about it as one rigid
    body with its lowest particle at 1 m/s: positions and velocities ``(n, 2)``
    (on every rod, so it starts on the constraints)."""
    depth = link * np.arange(1, n + 1)
    x = np.column_stack([np.zeros(n), -depth])
    v = np.column_stack([depth / depth[-1], np.zeros(n)])
    return x, v


def _chain_system(n: int, link: float) -> tuple[vm.System, list[vm.Rod]]:
    s = vm.System(2)
    x, v = _chain_start(n, link)
    for i in range(n):
        s.add_particle(f"p{i}", 1.0, x[i], v[i])
    rods = [vm.Rod("p0", [0.0, 0.0], name="pin")]
    rods += [vm.Rod(between=[f"p{i}", f"p{i + 1}"], name=f"link{i}") for i in range(n - 1)]
    return s, rods


def _pymunk_chain(n: int, link: float) -> tuple[Any, list[Any]]:
    import pymunk

    space = pymunk.Space()
    space.gravity = (0.0, -G)
    bodies, prev = [], space.static_body
    x, v = _chain_start(n, link)
    for i in range(n):
        body = pymunk.Body(1.0, float("inf"))  # a point mass: it does not turn
        body.position = (float(x[i, 0]), float(x[i, 1]))
        body.velocity = (float(v[i, 0]), float(v[i, 1]))
        joint = pymunk.PinJoint(prev, body, (0.0, 0.0), (0.0, 0.0))
        space.add(body, joint)
        bodies.append(body)
        prev = body
    return space, bodies


def _chain_energy(x: np.ndarray, v: np.ndarray) -> float:
    return 0.5 * float(np.sum(v * v)) + G * float(np.sum(x[:, 1]))


def _chain_errors(x: np.ndarray, v: np.ndarray, link: float, e0: float) -> tuple[float, float]:
    """The largest link-length error (m) and the energy change (J) from ``e0`` of a
    chain's state ``x, v (n, 2)`` (1 kg each, pinned at the origin)."""
    ends = np.vstack([np.zeros((1, 2)), x])
    lengths = np.linalg.norm(np.diff(ends, axis=0), axis=1)
    return float(np.max(np.abs(lengths - link))), _chain_energy(x, v) - e0


def bench_chain(repeats: int, quick: bool, sizes: tuple[int, ...] = (100,)) -> None:
    """Row 15: a hanging chain of rods (point masses of 1 kg, 0.1 m links, pinned at
    the top, swinging from hanging straight with its lowest particle at 1 m/s)
    against pymunk's PinJoints at the same dt: time per step, then the largest
    length error and the energy change after 10,000 steps (2,000 with --quick),
    each run once; a chain of each of ``sizes`` rods (the step of one of more than
    100 rods is timed over 50 steps: it takes a tenth of a second here)."""
    try:
        import pymunk
    except ImportError:
        print("15. chain of rods                           (skipped: pip install pymunk)")
        return
    dt, link = 1e-3, 0.1
    for n in (30,) if quick else sizes:
        timing, long = (200, 2000) if quick else ((1000 if n <= 100 else 50), 10_000)
        system, rods = _chain_system(n, link)
        gravity = [vm.UniformGravity([0.0, -G])]

        def ours(steps: int = timing) -> vm.Result:
            return vm.simulate(system, gravity, method="verlet", dt=dt, max_steps=steps,
                               constraints=rods, record="ends")  # fmt: skip

        def theirs(steps: int = timing) -> list[Any]:
            space, bodies = _pymunk_chain(n, link)
            for _ in range(steps):
                space.step(dt)
            return bodies

        ta, tb = pair(ours, theirs, repeats)
        e0 = _chain_energy(*_chain_start(n, link))
        r = ours(long)
        our_err = _chain_errors(r.x[-1], r.v[-1], link, e0)
        bodies = theirs(long)
        xs = np.array([tuple(b.position) for b in bodies])
        vs = np.array([tuple(b.velocity) for b in bodies])
        their_err = _chain_errors(xs, vs, link, e0)
        per_step = [t / timing for t in ta], [t / timing for t in tb]
        row(
            f"15. chain of {n} rods, verlet dt {dt}, per step",
            "vecmech",
            per_step[0],
            f"pymunk {pymunk.version} PinJoints",
            per_step[1],
            note=f"after {long} steps: largest length error {our_err[0]:.1e} m ours, "
            f"{their_err[0]:.1e} m theirs; energy change {our_err[1]:.2e} J ours, "
            f"{their_err[1]:.2e} J theirs",
        )


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks")
    p.add_argument("--quick", action="store_true", help="smaller problems")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--json", metavar="FILE")
    p.add_argument("--only", nargs="*", help="run only these comparisons (0 to 17)")
    p.add_argument("--out", metavar="DIR", help="where figures go (default benchmarks/out)")
    p.add_argument("--chains", nargs="*", type=int, default=[100], help="row 15's chain sizes")
    a = p.parse_args(argv)
    global OUT
    if a.out:
        OUT = Path(a.out)
    import numba
    import scipy

    machine = {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "processor": cpu_model(),
        "cores": os.cpu_count(),
        "numba_threads": numba.get_num_threads(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "vecmech": vm.__version__,
    }
    try:
        import rebound

        machine["rebound"] = rebound.__version__
    except ImportError:
        pass
    for name in ("pytreegrav", "pymunk"):
        try:
            machine[name] = version(name)
        except PackageNotFoundError:
            pass
    print("machine:", json.dumps(machine))
    only = set(a.only or [str(k) for k in range(18)])
    r = a.repeats
    if "0" in only:
        bench_latency(r)
    if "1" in only:
        bench_chapter(r)
    if "2" in only:
        bench_fan(100_000 if a.quick else 1_000_000, r)
    grav: list[tuple[int, float]] = []
    if "3" in only or "5" in only:
        grav = (
            bench_gravity(r, (250, 500, 1000), budget=2e7)
            if a.quick
            else bench_gravity(r, (500, 1000, 2000, 4000))
        )
    if "4" in only:
        bench_solve_ivp(1000 if a.quick else 10_000, r)
    builds = bench_cli(r, a.quick) if "8" in only else None
    if "5" in only:
        bench_scaling(grav, r, a.quick, builds)
    if "6" in only:
        bench_sweeps(r, a.quick)
    if "7" in only:
        bench_busy(r, (250, 1000))
    if "9" in only:
        bench_box(r)
    if "10" in only:
        bench_bodies(r, a.quick)
    if "11" in only:
        bench_tree(r, a.quick)
    if "12" in only:
        bench_ias15(r, a.quick)
    if "13" in only:
        bench_gas(r, a.quick)
    if "14" in only:
        bench_first_impression(r)
    if "15" in only:
        bench_chain(r, a.quick, tuple(a.chains))
    if "16" in only:
        bench_explorer(max(r, 15), row)
    if "17" in only:
        bench_kernel_compile(r)
    if a.json:
        Path(a.json).write_text(json.dumps({"machine": machine, "rows": ROWS}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
