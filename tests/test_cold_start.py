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
    assert lines[0] == "vecmech: compiling the per-particle kernels, once for this machine ..."
    assert lines[1].startswith("vecmech: compiled in ") and lines[1].endswith(" s")
    again = run(["run", fan], cache)
    assert again.returncode == 0 and again.stderr == ""
    assert again.stdout == first.stdout  # the same run, loaded from the cache
    quiet = run(["run", fan, "--quiet"], tmp_path / "other")
    assert quiet.returncode == 0 and quiet.stderr == ""
