"""Compiled (numba) kernels for the built-in pieces that dominate run time.

Each kernel has a whole-array numpy twin next to the Python class that uses it;
the tests check that both agree. Kernels are compiled on first use and cached
on disk, with ``error_model="numpy"`` so divisions are not guarded one by one.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from ..cpu import threads_now
from .numba_cache import COUNTED

FloatArray = NDArray[np.float64]

#: The fast-math flags of the row kernels: reassociation (so the sums vectorise) and
#: fused multiply-adds; no assumptions about infinities or NaNs, no approximate
#: reciprocals.
SUM_FASTMATH = {"reassoc", "contract", "nsz"}


@njit(cache=True, error_model="numpy")
def _gravity_pairs(x: FloatArray, m: FloatArray, G: float, eps2: float, out: FloatArray) -> int:
    """Each pair once, ``out[i] += f``, ``out[j] -= f``: momentum is conserved to the
    last bit of each sum. For a few bodies, where the row kernels' setup dominates.
    Returns how many pairs sit at zero softened distance (they are skipped)."""
    n, d = x.shape
    met = 0
    for i in range(n):
        for k in range(d):
            out[i, k] = 0.0
    for i in range(n):
        for j in range(i + 1, n):
            r2 = eps2
            for k in range(d):
                dx = x[j, k] - x[i, k]
                r2 += dx * dx
            if r2 == 0.0:
                met += 1
                continue
            s = G * m[i] * m[j] / (r2 * np.sqrt(r2))
            for k in range(d):
                f = (x[j, k] - x[i, k]) * s
                out[i, k] += f
                out[j, k] -= f
    return met


@njit(inline="always", error_model="numpy")
def _rows(xt: FloatArray, m: FloatArray, G: float, eps2: float, out: FloatArray) -> int:
    """Each body sums over all bodies (each pair twice, no write conflicts), so the
    rows run in parallel. ``xt`` is ``(3, n)`` (2-D and 1-D input padded with zeros)
    and the inner loop is branch-free over contiguous coordinates, so it vectorises
    (a running minimum in it does not; counting zero distances does). The self term
    needs no mask: its offsets are 0, so it adds exactly 0 at any positive softening,
    and with zero softening its distance is 0 and it is skipped like a coincident
    pair. Returns the number of (ordered) zero-distance pairs, self terms included.
    The fast-math flags (``SUM_FASTMATH``) only reorder and fuse the sums (checked against
    the pairwise kernel and the numpy reference in the tests)."""
    n = xt.shape[1]
    px, py, pz = xt[0], xt[1], xt[2]
    zeros = np.empty(n, np.int64)
    for i in prange(n):
        xi, yi, zi = px[i], py[i], pz[i]
        ax = 0.0
        ay = 0.0
        az = 0.0
        nz = 0
        for j in range(n):
            dx = px[j] - xi
            dy = py[j] - yi
            dz = pz[j] - zi
            r2 = eps2 + dx * dx + dy * dy + dz * dz
            inv = 1.0 / (r2 * np.sqrt(r2))
            z = r2 == 0.0
            nz += z
            s = 0.0 if z else m[j] * inv
            ax += dx * s
            ay += dy * s
            az += dz * s
        out[i, 0] = G * m[i] * ax
        if out.shape[1] > 1:
            out[i, 1] = G * m[i] * ay
        if out.shape[1] > 2:
            out[i, 2] = G * m[i] * az
        zeros[i] = nz
    return int(zeros.sum())


#: Reference counting on, said explicitly: the serial row kernel allocates and is
#: called from functions compiled without it (``numba_cache.BARE``).
_COUNTED = COUNTED


# The serial and the parallel kernel are two functions (one body, inlined into each):
# numba's disk cache is keyed by the function, so one function jitted twice with
# different flags would load one variant's machine code for the other.
@njit(cache=True, error_model="numpy", fastmath=SUM_FASTMATH, **_COUNTED)  # type: ignore[untyped-decorator]
def _gravity_rows_serial(
    xt: FloatArray, m: FloatArray, G: float, eps2: float, out: FloatArray
) -> int:
    return _rows(xt, m, G, eps2, out)


@njit(cache=True, error_model="numpy", fastmath=SUM_FASTMATH, parallel=True)
def _gravity_rows(xt: FloatArray, m: FloatArray, G: float, eps2: float, out: FloatArray) -> int:
    return _rows(xt, m, G, eps2, out)


#: From this many bodies the vectorised row kernel replaces the pairwise one.
ROWS_MIN_BODIES = 32
#: From this many bodies the row kernel runs in parallel (on the cores that other
#: processes leave free: see :mod:`vecmech.cpu`).
PARALLEL_MIN_BODIES = 128


def _run_rows(parallel: object, serial: object, n: int, *args: object) -> object:
    """Run a kernel with rows of its own: from PARALLEL_MIN_BODIES bodies the parallel
    twin, on the cores other processes leave free (one on a busy machine: the same
    machine code on fewer threads, so the same bits), else the serial twin."""
    if n < PARALLEL_MIN_BODIES:
        return serial(*args)  # type: ignore[operator]
    threads = numba.get_num_threads()
    use = threads_now(threads)
    if use == threads:
        return parallel(*args)  # type: ignore[operator]
    numba.set_num_threads(use)
    try:
        return parallel(*args)  # type: ignore[operator]
    finally:
        numba.set_num_threads(threads)


def _padded(x: FloatArray) -> FloatArray:
    """``x (n, d)`` as the row kernels' ``(3, n)``, missing components zero."""
    xt = np.zeros((3, x.shape[0]))
    xt[: x.shape[1]] = x.T
    return xt


def gravity_forces(x: FloatArray, m: FloatArray, G: float, eps2: float) -> tuple[FloatArray, bool]:
    """Direct-sum gravitational forces, shape ``(n, d)``, and whether two distinct
    particles sit at zero softened distance (they are left out of the sum; the
    caller raises).

    Parameters
    ----------
    x : ndarray, shape (n, d), C-contiguous
    m : ndarray, shape (n,)
    """
    n = x.shape[0]
    out = np.empty_like(x)
    if n < 2:
        out[:] = 0.0
        return out, False
    m = np.ascontiguousarray(m)
    if n < ROWS_MIN_BODIES:
        return out, _gravity_pairs(x, m, float(G), float(eps2), out) > 0
    xt = _padded(x)
    zeros = _run_rows(_gravity_rows, _gravity_rows_serial, n, xt, m, float(G), float(eps2), out)
    return out, int(zeros) > (n if eps2 == 0.0 else 0)  # type: ignore[call-overload]


@njit(inline="always", error_model="numpy")
def _energy(xt: FloatArray, m: FloatArray, eps2: float, rows: FloatArray) -> int:
    """``rows[i] = m_i Σ_{j>i} m_j / sqrt(r² + ε²)`` over ``xt (3, n)``; the inner loop
    vectorises. The caller sums the rows, so both twins give the same bits."""
    n = xt.shape[1]
    px, py, pz = xt[0], xt[1], xt[2]
    for i in prange(n):
        xi, yi, zi = px[i], py[i], pz[i]
        acc = 0.0
        for j in range(i + 1, n):
            dx = px[j] - xi
            dy = py[j] - yi
            dz = pz[j] - zi
            acc += m[j] / np.sqrt(eps2 + dx * dx + dy * dy + dz * dz)
        rows[i] = m[i] * acc
    return int(n)


@njit(cache=True, error_model="numpy", fastmath=SUM_FASTMATH)
def _gravity_energy_serial(xt: FloatArray, m: FloatArray, eps2: float, rows: FloatArray) -> int:
    return _energy(xt, m, eps2, rows)


@njit(cache=True, error_model="numpy", fastmath=SUM_FASTMATH, parallel=True)
def _gravity_energy(xt: FloatArray, m: FloatArray, eps2: float, rows: FloatArray) -> int:
    return _energy(xt, m, eps2, rows)


def gravity_potential(x: FloatArray, m: FloatArray, G: float, eps2: float) -> float:
    """``-Σ_{i<j} G m_i m_j / sqrt(r² + ε²)`` for ``x (n, d)``, ``m (n,)``."""
    n = x.shape[0]
    if n < 2:
        return 0.0
    xt = _padded(x)
    rows = np.empty(n)
    _run_rows(_gravity_energy, _gravity_energy_serial, n, xt, np.ascontiguousarray(m), eps2, rows)
    return -G * float(rows.sum())
