"""Compiled (numba) kernels for the built-in pieces that dominate run time.

Each kernel has a whole-array numpy twin next to the Python class that uses it;
the tests check that both agree. Kernels are compiled on first use and cached
on disk, with ``error_model="numpy"`` so divisions are not guarded one by one.
"""

from __future__ import annotations

import numpy as np
from numba import njit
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
    rmin2 = _gravity_pairs(x, np.ascontiguousarray(m), float(G), float(eps2), out)
    return out, float(rmin2)
