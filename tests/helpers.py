"""Helpers shared by test modules: the vecmech command as a process (run to the
end, or started and signalled), and the smallest system."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import vecmech as vm


def cli(*args, timeout=600, **kw):
    """``vecmech ARGS`` in a fresh process, run to the end."""
    return subprocess.run(
        [sys.executable, "-m", "vecmech", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )


def one():
    """One 1 kg particle at the origin moving at 1 m/s along x."""
    s = vm.System(2)
    s.add_particle("a", 1.0, [0, 0], [1, 0])
    return s


def _default_signals():
    # a child of a background job inherits SIGINT ignored, and Python then keeps
    # it ignored until vecmech installs its handler: give the child the defaults
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, signal.SIG_DFL)


def popen(args, env=None):
    return subprocess.Popen(
        [sys.executable, "-m", "vecmech", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=_default_signals,
        env=env,
    )


def finish(p, timeout=240):
    """The stopped process's stderr; a process still running after ``timeout``
    seconds (the runs would take hours: a stop that does not work) is killed."""
    try:
        return p.communicate(timeout=timeout)[1]
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()


def start(args, out):
    p = popen(args)
    end = time.time() + 120
    while time.time() < end and not (out / ".vecmech.lock").exists():
        time.sleep(0.05)
    time.sleep(1.0)  # into the run
    return p


def catching_sigint(p, timeout=60.0):
    """Wait until the child has its own SIGINT handler (Python installs one as it
    starts; before that the default action kills it), as a user's Ctrl-C finds a
    started program. Linux: the caught-signals mask in /proc."""
    end = time.monotonic() + timeout
    while time.monotonic() < end and p.poll() is None:
        try:
            with open(f"/proc/{p.pid}/status") as f:
                caught = next(int(ln.split()[1], 16) for ln in f if ln.startswith("SigCgt:"))
        except (OSError, StopIteration):
            caught = 0
        if caught & (1 << (signal.SIGINT - 1)):
            return
        time.sleep(0.01)


def wait_for(path_glob, root, timeout=120):
    end = time.time() + timeout
    while time.time() < end:
        if list(Path(root).glob(path_glob)):
            return True
        time.sleep(0.05)
    return False
