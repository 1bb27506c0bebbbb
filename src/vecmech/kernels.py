"""Compiled (numba) kernels for the built-in pieces that dominate run time.

Each kernel has a whole-array numpy twin next to the Python class that uses it;
the tests check that both agree. Kernels are compiled on first use and cached
on disk, with ``error_model="numpy"`` so divisions are not guarded one by one.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@njit(cache=True, error_model="numpy")
def _gravity_pairs(x: FloatArray, m: FloatArray, G: float, eps2: float, out: FloatArray) -> float:
    n, d = x.shape
    rmin2 = np.inf
    for i in range(n):
        for k in range(d):
            out[i, k] = 0.0
    for i in range(n):
        for j in range(i + 1, n):
            r2 = eps2
            for k in range(d):
                dx = x[j, k] - x[i, k]
                r2 += dx * dx
            if r2 < rmin2:
                rmin2 = r2
            if r2 == 0.0:
                continue
            s = G * m[i] * m[j] / (r2 * np.sqrt(r2))
            for k in range(d):
                f = (x[j, k] - x[i, k]) * s
                out[i, k] += f
                out[j, k] -= f
    return rmin2


@njit(cache=True, error_model="numpy", parallel=True, fastmath=True)
def _gravity_rows(xt: FloatArray, m: FloatArray, G: float, eps2: float, out: FloatArray) -> float:
    """Every row in parallel: each body sums over all others (each pair twice, no
    write conflicts). ``xt`` is ``(3, n)`` (2-D and 1-D input padded with zeros) so
    the inner loop runs over contiguous coordinates and vectorises; the self term
    is masked rather than branched on. ``fastmath`` only reorders those sums
    (checked against the pairwise kernel and the numpy reference in the tests)."""
    n = xt.shape[1]
    px, py, pz = xt[0], xt[1], xt[2]
    rmin = np.empty(n)
    for i in prange(n):
        xi, yi, zi = px[i], py[i], pz[i]
        ax = 0.0
        ay = 0.0
        az = 0.0
        best = np.inf
        for j in range(n):
            dx = px[j] - xi
            dy = py[j] - yi
            dz = pz[j] - zi
            r2 = eps2 + dx * dx + dy * dy + dz * dz
            other = j != i
            best = min(best, r2 if other else np.inf)
            s = m[j] / (r2 * np.sqrt(r2)) if (other and r2 > 0.0) else 0.0
            ax += dx * s
            ay += dy * s
            az += dz * s
        out[i, 0] = G * m[i] * ax
        if out.shape[1] > 1:
            out[i, 1] = G * m[i] * ay
        if out.shape[1] > 2:
            out[i, 2] = G * m[i] * az
        rmin[i] = best
    return float(rmin.min())


#: Above this many bodies the parallel all-rows kernel replaces the pairwise one.
PARALLEL_MIN_BODIES = 512


def gravity_forces(x: FloatArray, m: FloatArray, G: float, eps2: float) -> tuple[FloatArray, float]:
    """Direct-sum gravitational forces, shape ``(n, d)``, and the smallest
    softened squared separation (0 means two particles coincide unsoftened).

    Parameters
    ----------
    x : ndarray, shape (n, d), C-contiguous
    m : ndarray, shape (n,)
    """
    out = np.empty_like(x)
    if x.shape[0] < 2:
        out[:] = 0.0
        return out, float("inf")
    if x.shape[0] >= PARALLEL_MIN_BODIES:
        xt = np.zeros((3, x.shape[0]))
        xt[: x.shape[1]] = x.T
        rmin2 = _gravity_rows(xt, np.ascontiguousarray(m), float(G), float(eps2), out)
        if rmin2 == 0.0:
            return out, 0.0
        return out, float(rmin2)
    rmin2 = _gravity_pairs(x, np.ascontiguousarray(m), float(G), float(eps2), out)
    return out, float(rmin2)


@njit(cache=True, error_model="numpy")
def _gravity_energy(x: FloatArray, m: FloatArray, eps2: float) -> float:
    n, d = x.shape
    total = 0.0
    for i in range(n):
        acc = 0.0
        for j in range(i + 1, n):
            r2 = eps2
            for k in range(d):
                dx = x[j, k] - x[i, k]
                r2 += dx * dx
            acc += m[j] / np.sqrt(r2)
        total += m[i] * acc
    return total


def gravity_potential(x: FloatArray, m: FloatArray, G: float, eps2: float) -> float:
    """``-Σ_{i<j} G m_i m_j / sqrt(r² + ε²)`` for ``x (n, d)``, ``m (n,)``."""
    if x.shape[0] < 2:
        return 0.0
    return -G * float(_gravity_energy(np.ascontiguousarray(x), np.ascontiguousarray(m), eps2))
