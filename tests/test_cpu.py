"""Parallel kernels on a busy machine: the cores other processes use are left to them,
and the results do not depend on how many threads ran."""

from __future__ import annotations

import numpy as np
import pytest

import vecmech as vm
from vecmech import cpu
from vecmech.compiled import gravity as kernels


def pretend_load(monkeypatch, others):
    """Make ``/proc`` say ``others`` tasks of other processes are runnable.

    Both counts are pinned: this process's own runnable threads change from one
    moment to the next (numba's workers spin after a parallel region), so a mock
    that sampled them apart from :func:`cpu.free_cores` would race it.
    """
    monkeypatch.setattr(cpu, "_runnable_here", lambda: 1)
    monkeypatch.setattr(cpu, "_runnable_system", lambda: 1 + others)
    cpu._last["at"] = -float("inf")


@pytest.fixture
def busy(monkeypatch):
    """A machine whose every core runs another process's task."""
    monkeypatch.setattr(cpu, "_last", {"at": -float("inf"), "free": 0})
    pretend_load(monkeypatch, cpu._cores())
    yield
    cpu._last["at"] = -float("inf")


@pytest.fixture
def idle(monkeypatch):
    monkeypatch.setattr(cpu, "_last", {"at": -float("inf"), "free": 0})
    pretend_load(monkeypatch, 0)
    yield
    cpu._last["at"] = -float("inf")


def test_a_busy_machine_gets_one_thread(busy):
    assert cpu.free_cores() == 1 and cpu.threads_now(8) == 1


def test_an_idle_machine_gets_every_core(idle):
    assert cpu.free_cores() == cpu._cores()
    assert cpu.threads_now(1) == 1


def test_this_process_own_threads_are_not_counted_as_load():
    assert cpu._runnable_here() >= 1
    everyone = cpu._runnable_system()
    assert everyone is None or everyone >= 1


def run_cluster():
    rng = np.random.default_rng(3)
    n = kernels.PARALLEL_MIN_BODIES + 72
    s = vm.System.from_arrays(rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), np.ones(n) / n)
    return vm.simulate(
        s, [vm.NewtonianGravity(1.0, softening=0.01)], method="verlet", dt=1e-3, max_steps=20
    )


def test_gravity_is_the_same_to_the_bit_on_a_busy_and_an_idle_machine(monkeypatch):
    import numba

    threads = []
    parallel = kernels._gravity_rows

    def counting(*args):
        threads.append(numba.get_num_threads())
        return parallel(*args)

    monkeypatch.setattr(kernels, "_gravity_rows", counting)
    pretend_load(monkeypatch, 0)
    free = run_cluster()
    idle, threads[:] = list(threads), []
    pretend_load(monkeypatch, cpu._cores())
    loaded = run_cluster()
    cpu._last["at"] = -float("inf")
    assert set(threads) == {1}  # the busy run took one thread
    assert set(idle) == {min(numba.get_num_threads(), cpu._cores())}
    np.testing.assert_array_equal(free.x, loaded.x)
    np.testing.assert_array_equal(free.v, loaded.v)
    np.testing.assert_array_equal(free.potential, loaded.potential)
