"""Initial states of self-gravitating clusters: a Plummer sphere in equilibrium and
a cold uniform sphere (for tree gravity's tests, benchmarks and demo).

Both return a :class:`~vecmech.system.System` in units where ``G`` and the total
mass are what you pass (1 by default), centred on the origin at rest.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .system import System

FloatArray = NDArray[np.float64]

__all__ = ["cold_sphere", "free_fall_time", "plummer", "plummer_crossing_time"]


def plummer(n: int, seed: int = 0, a: float = 1.0, M: float = 1.0, G: float = 1.0) -> System:
    """``n`` equal masses drawn from Plummer's sphere of scale radius ``a`` and mass
    ``M``, in virial equilibrium, by the method of Aarseth, Hénon & Wielen (1974,
    A&A 37, 183): radii from the cumulative mass ``r = a / sqrt(X^(-2/3) - 1)``,
    isotropic directions, speeds ``q v_esc`` with ``q`` drawn by rejection from
    ``q² (1 - q²)^(7/2)`` and ``v_esc = sqrt(2 G M) (r² + a²)^(-1/4)``. The radii
    are cut at 20 ``a`` (a fraction 1e-4 of the mass lies beyond).

    Returns a 3-D system (positions and velocities shape ``(n, 3)``)."""
    rng = np.random.default_rng(seed)
    r = np.empty(0)
    while r.size < n:
        X = rng.uniform(0.0, 1.0, 2 * n)
        X = X[(X > 0) & (X < 1)]
        rr = a / np.sqrt(X ** (-2.0 / 3.0) - 1.0)
        r = np.concatenate([r, rr[rr < 20 * a]])
    r = r[:n]
    q = np.empty(0)
    while q.size < n:
        x = rng.uniform(0.0, 1.0, 4 * n)
        y = rng.uniform(0.0, 0.1, 4 * n)
        q = np.concatenate([q, x[y < x**2 * (1 - x**2) ** 3.5]])
    speed = q[:n] * np.sqrt(2 * G * M) * (r**2 + a**2) ** -0.25
    x = r[:, None] * _directions(rng, n)
    v = speed[:, None] * _directions(rng, n)
    m = np.full(n, M / n)
    x -= np.average(x, axis=0, weights=m)
    v -= np.average(v, axis=0, weights=m)
    return System.from_arrays(x, v, m)


def plummer_crossing_time(a: float = 1.0, M: float = 1.0, G: float = 1.0) -> float:
    """The crossing time of Plummer's sphere, ``R_v / σ`` with the virial radius
    ``R_v = 16 a / (3 π)`` and the mean-square speed ``σ² = G M / (2 R_v)``."""
    rv = 16 * a / (3 * np.pi)
    return float(rv / np.sqrt(G * M / (2 * rv)))


def cold_sphere(n: int, seed: int = 0, R: float = 1.0, M: float = 1.0) -> System:
    """``n`` equal masses at rest, uniform in a ball of radius ``R`` (3-D)."""
    rng = np.random.default_rng(seed)
    r = R * rng.uniform(0.0, 1.0, n) ** (1.0 / 3.0)
    x = r[:, None] * _directions(rng, n)
    x -= x.mean(axis=0)
    return System.from_arrays(x, np.zeros((n, 3)), np.full(n, M / n))


def free_fall_time(R: float = 1.0, M: float = 1.0, G: float = 1.0) -> float:
    """A uniform sphere's collapse time ``(π / 2) sqrt(R³ / (2 G M))``."""
    return float(np.pi / 2 * np.sqrt(R**3 / (2 * G * M)))


def _directions(rng: np.random.Generator, n: int) -> FloatArray:
    """``n`` isotropic unit vectors, shape ``(n, 3)``."""
    u = rng.normal(size=(n, 3))
    return np.asarray(u / np.linalg.norm(u, axis=1, keepdims=True))
