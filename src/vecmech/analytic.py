"""Closed forms, for users who want the exact answer beside a simulation, and for tests."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "best_launch_angle",
    "constant_acceleration",
    "harmonic_oscillator",
    "landing",
]

FloatArray = NDArray[np.float64]


def constant_acceleration(
    t: ArrayLike, x0: ArrayLike, v0: ArrayLike, a: ArrayLike
) -> tuple[FloatArray, FloatArray]:
    """``x(t) = x0 + v0 t + ½ a t²`` and ``v(t) = v0 + a t``.

    Parameters
    ----------
    t : array_like, shape (k,)
    x0, v0, a : array_like, shape (d,)

    Returns
    -------
    x, v : ndarray, shape (k, d)
    """
    tt = np.asarray(t, float)[:, None]
    x0a, v0a, aa = (np.asarray(q, float) for q in (x0, v0, a))
    return x0a + v0a * tt + 0.5 * aa * tt**2, v0a + aa * tt


def landing(y0: float, vy: float, g: float) -> float:
    """Time at which ``y0 + vy t - ½ g t²`` comes down to 0 (``g > 0``, ``y0 >= 0``)."""
    return (vy + math.sqrt(vy * vy + 2.0 * g * y0)) / g


def best_launch_angle(g: float, a_x: float = 0.0) -> float:
    """Launch angle (radians) of greatest range on level ground.

    For gravity ``g`` (downwards) and a constant horizontal acceleration ``a_x``
    (a steady wind force over the mass), the range is
    ``(2 v²/g)(sin θ cos θ + (a_x/g) sin² θ)``, largest where
    ``tan 2θ = -g / a_x``; without wind, 45°.
    """
    return 0.5 * (math.pi - math.atan2(g, a_x))


def harmonic_oscillator(
    t: ArrayLike, x0: float, v0: float, omega: float, gamma: float = 0.0
) -> tuple[FloatArray, FloatArray]:
    """Damped oscillator ``x'' + 2 γ x' + ω² x = 0`` (underdamped, ``γ < ω``).

    Returns ``x(t)`` and ``v(t)``, shape (k,).
    """
    tt = np.asarray(t, float)
    wd = math.sqrt(omega * omega - gamma * gamma)
    A = x0
    B = (v0 + gamma * x0) / wd
    e = np.exp(-gamma * tt)
    c, s = np.cos(wd * tt), np.sin(wd * tt)
    x = e * (A * c + B * s)
    v = e * ((B * wd - gamma * A) * c - (A * wd + gamma * B) * s)
    return x, v
