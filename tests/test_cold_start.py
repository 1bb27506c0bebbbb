"""The first run on a machine: a kernel that must compile says so, once."""

from __future__ import annotations

import os
import subprocess
import sys


def run(args, cache):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    return subprocess.run(
        [sys.executable, "-m", "vecmech", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )


def test_a_kernel_that_compiles_says_so_and_a_cached_one_does_not(tmp_path, example):
    cache = tmp_path / "kernels"
    fan = example("launch-fan")
    first = run(["run", fan], cache)
    assert first.returncode == 0, first.stderr
    lines = first.stderr.splitlines()
    # (the chapter's Euler-Cromer at dt = 20 ms: a 1.7 % energy error)
    warned = [w for w in lines if w.startswith("vecmech: warning: ")]
    notes = [n for n in lines if n not in warned]
    assert warned and notes[0] == (
        "vecmech: compiling the per-particle kernels, once for this machine ..."
    )
    # each compile that lasts past a second is told, then its end (on a busy machine
    # the lanes' smaller functions can take that long too)
    assert len(notes) % 2 == 0
    assert all(n.startswith("vecmech: compiling ") for n in notes[::2])
    assert all(n.startswith("vecmech: compiled in ") and n.endswith(" s") for n in notes[1::2])
    again = run(["run", fan], cache)
    assert again.returncode == 0 and again.stderr.splitlines() == warned
    assert again.stdout == first.stdout  # the same run, loaded from the cache
    quiet = run(["run", fan, "--quiet"], tmp_path / "other")
    assert quiet.returncode == 0 and quiet.stderr.splitlines() == warned


def test_the_explorer_warm_up_shared_out_runs_each_kernel_once(monkeypatch):
    """`vecmech warm` runs the explorer's warm-up in parts side by side: together
    they make the same runs as the whole, each once."""
    from collections import Counter

    from vecmech.engine import bodies, fan
    from vecmech.explorer.warmup import warm_kernels

    seen = []
    monkeypatch.setattr(
        fan, "run_fan", lambda p, parallel: seen.append(("fan", fan.kernel_variant(p)))
    )
    monkeypatch.setattr(bodies, "run_bodies", lambda p: seen.append(("bodies", p.system.n)))
    warm_kernels()
    whole = Counter(seen)
    seen.clear()
    for part in range(4):
        warm_kernels(part, 4)
    # (one run a kernel: the pages' runs that share a kernel variant are made once)
    assert Counter(seen) == whole and sum(whole.values()) == 16 and len(whole) == 16


def test_warm_lists_the_demo_sections_and_the_explorer_parts():
    from vecmech.cli.warm import tasks
    from vecmech.demo.sections import READS_EARLIER, SECTIONS
    from vecmech.explorer.warmup import PARTS

    demo = [label for label, _ in tasks("demo")]
    assert demo == [f"demo: {label}" for key, label, _ in SECTIONS if key not in READS_EARLIER]
    assert len(tasks("explorer")) == PARTS
    assert len(tasks()) == len(demo) + PARTS


def test_the_numba_attributes_the_kernels_rely_on_are_there():
    # (vecmech.compiled.numba_cache is the one module that reads them: a numba
    # release that renames one fails here, not in a run)
    import numpy as np
    from numba import njit

    from vecmech.compiled import numba_cache
    from vecmech.compiled.pair_search import overlapping_boxes

    assert numba_cache.cache_folder(overlapping_boxes) is not None
    assert numba_cache.cache_folder(len) is None

    @njit(**numba_cache.BARE)
    def twice(a):  # (compiled without reference counting)
        return 2.0 * a[0]

    @njit(**numba_cache.COUNTED)
    def made(n):
        return np.zeros(n)

    assert twice(np.ones(1)) == 2.0 and made(3).shape == (3,)
    entry = numba_cache.entry_point(twice, lambda signature: True)
    assert entry is not None and entry(np.full(1, 4.0)) == 8.0
    assert numba_cache.entry_point(twice, lambda signature: False) is None
