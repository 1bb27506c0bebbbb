"""Vector operations of elementary mechanics.

Every function broadcasts over leading axes: a vector is the last axis of an
array of shape ``(..., d)`` with ``d`` in 1, 2 or 3 (``torque`` needs 2 or 3).
Inputs are checked once here: non-finite values and zero vectors where a
direction is needed raise :class:`ValueError` instead of producing NaN.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "acceleration",
    "angle",
    "component",
    "kinetic_energy",
    "magnitude",
    "momentum",
    "net_force",
    "path_work",
    "power",
    "projection",
    "torque",
    "unit",
    "work",
]

FloatArray = NDArray[np.float64]


def _vec(a: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == 0:
        raise ValueError(f"`{name}` must be a vector (shape (..., d)), got a scalar")
    if arr.shape[-1] == 0:
        raise ValueError(f"`{name}` must have at least one component")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` must contain only finite numbers, got {arr.tolist()}")
    return arr


def _same_dim(a: FloatArray, b: FloatArray, na: str, nb: str) -> None:
    if a.shape[-1] != b.shape[-1]:
        raise ValueError(
            f"`{na}` and `{nb}` must have the same number of components, "
            f"got {a.shape[-1]} and {b.shape[-1]}"
        )


def magnitude(v: ArrayLike) -> FloatArray:
    """Euclidean norm ``|v|``.

    Parameters
    ----------
    v : array_like, shape (..., d)

    Returns
    -------
    ndarray, shape (...)
    """
    return np.asarray(np.linalg.norm(_vec(v, "v"), axis=-1))


def unit(v: ArrayLike) -> FloatArray:
    """Unit vector ``v / |v|``, shape ``(..., d)``.

    Raises
    ------
    ValueError
        If any vector is zero: a zero vector has no direction.
    """
    arr = _vec(v, "v")
    n = np.linalg.norm(arr, axis=-1, keepdims=True)
    if np.any(n == 0.0):
        raise ValueError("cannot take the direction of a zero vector")
    return np.asarray(arr / n)


def net_force(forces: ArrayLike) -> FloatArray:
    """Superposition: the vector sum of several forces.

    Parameters
    ----------
    forces : array_like, shape (k, ..., d)
        ``k`` forces (a list of vectors works), summed over the first axis.

    Returns
    -------
    ndarray, shape (..., d)
    """
    arr = _vec(forces, "forces")
    if arr.ndim < 2:
        raise ValueError("`forces` must be a stack of vectors, shape (k, ..., d)")
    return np.asarray(arr.sum(axis=0))


def acceleration(force: ArrayLike, mass: ArrayLike) -> FloatArray:
    """Newton's second law ``a = F / m``.

    Parameters
    ----------
    force : array_like, shape (..., d)
    mass : array_like, shape (...)
        Positive masses, broadcast against the leading axes of ``force``.

    Returns
    -------
    ndarray, shape (..., d)
    """
    f = _vec(force, "force")
    m = np.asarray(mass, dtype=np.float64)
    if not np.all(np.isfinite(m)) or np.any(m <= 0):
        raise ValueError(f"`mass` must be positive and finite, got {m.tolist()}")
    return np.asarray(f / m[..., None])


def work(force: ArrayLike, displacement: ArrayLike) -> FloatArray:
    """Work of a constant force over a displacement, ``W = F · d``.

    Parameters
    ----------
    force, displacement : array_like, shape (..., d)

    Returns
    -------
    ndarray, shape (...)  (joules for SI inputs)
    """
    f = _vec(force, "force")
    d = _vec(displacement, "displacement")
    _same_dim(f, d, "force", "displacement")
    return np.asarray(np.sum(f * d, axis=-1))


def path_work(force: ArrayLike, path: ArrayLike) -> float:
    """Work done along a path of waypoints.

    Parameters
    ----------
    force : array_like, shape (d,) or (k, d)
        A constant force, or the force sampled at each of the ``k`` waypoints.
        A sampled force is integrated with the trapezoidal rule on each segment:
        ``sum_i (x[i+1] - x[i]) · (F[i] + F[i+1]) / 2``, which is exact for a
        force that varies linearly along each segment.
    path : array_like, shape (k, d)
        Waypoints, at least two.

    Returns
    -------
    float
        For a constant force this equals ``F · (path[-1] - path[0])``.
    """
    p = _vec(path, "path")
    if p.ndim != 2 or p.shape[0] < 2:
        raise ValueError(f"`path` must have shape (k, d) with k >= 2, got {p.shape}")
    f = _vec(force, "force")
    _same_dim(f, p, "force", "path")
    seg = np.diff(p, axis=0)
    if f.ndim == 1:
        return float(np.sum(seg @ f))
    if f.shape != p.shape:
        raise ValueError(
            f"a sampled `force` must have the shape of `path` {p.shape}, got {f.shape}"
        )
    avg = 0.5 * (f[:-1] + f[1:])
    return float(np.sum(seg * avg))


def power(force: ArrayLike, velocity: ArrayLike) -> FloatArray:
    """Power ``P = F · v``, shape ``(...)`` (watts for SI inputs)."""
    f = _vec(force, "force")
    v = _vec(velocity, "velocity")
    _same_dim(f, v, "force", "velocity")
    return np.asarray(np.sum(f * v, axis=-1))


def torque(r: ArrayLike, force: ArrayLike) -> FloatArray:
    """Torque ``τ = r × F`` about the origin of ``r``.

    Parameters
    ----------
    r, force : array_like, shape (..., 3) or (..., 2)

    Returns
    -------
    ndarray
        Shape ``(..., 3)`` for 3-D input. For 2-D input the torque points along
        z, and only its z component is returned, shape ``(...)``: positive is
        counter-clockwise seen from +z.
    """
    rr = _vec(r, "r")
    ff = _vec(force, "force")
    _same_dim(rr, ff, "r", "force")
    d = rr.shape[-1]
    if d == 3:
        return np.asarray(np.cross(rr, ff))
    if d == 2:
        return np.asarray(rr[..., 0] * ff[..., 1] - rr[..., 1] * ff[..., 0])
    raise ValueError(f"torque needs 2-D or 3-D vectors, got {d} components")


def component(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Scalar component of ``a`` along ``b``: ``a · b / |b|``, shape ``(...)``.

    Raises ``ValueError`` if ``b`` is a zero vector.
    """
    aa = _vec(a, "a")
    bb = _vec(b, "b")
    _same_dim(aa, bb, "a", "b")
    return np.asarray(np.sum(aa * unit(bb), axis=-1))


def projection(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Vector projection of ``a`` on ``b``: ``(a · b̂) b̂``, shape ``(..., d)``."""
    bh = unit(b)
    return np.asarray(component(a, b)[..., None] * bh)


def angle(a: ArrayLike, b: ArrayLike, *, degrees: bool = False) -> FloatArray:
    """Angle between two vectors, in radians (or degrees), shape ``(...)``.

    Computed with ``atan2(|a × b|, a · b)``, accurate for nearly parallel vectors
    where ``arccos`` loses half the digits. Zero vectors raise ``ValueError``.
    """
    ah = unit(_vec(a, "a"))
    bh = unit(_vec(b, "b"))
    _same_dim(ah, bh, "a", "b")
    dot = np.sum(ah * bh, axis=-1)
    cross = np.linalg.norm(
        ah[..., :, None] * bh[..., None, :] - bh[..., :, None] * ah[..., None, :], axis=(-2, -1)
    ) / np.sqrt(2.0)
    out = np.arctan2(cross, dot)
    return np.asarray(np.degrees(out) if degrees else out)


def kinetic_energy(mass: ArrayLike, velocity: ArrayLike) -> FloatArray:
    """Kinetic energy ``½ m |v|²``; mass shape ``(...)``, velocity ``(..., d)``."""
    v = _vec(velocity, "velocity")
    m = np.asarray(mass, dtype=np.float64)
    return np.asarray(0.5 * m * np.sum(v * v, axis=-1))


def momentum(mass: ArrayLike, velocity: ArrayLike) -> FloatArray:
    """Linear momentum ``p = m v``; mass shape ``(...)``, velocity ``(..., d)``."""
    v = _vec(velocity, "velocity")
    m = np.asarray(mass, dtype=np.float64)
    return np.asarray(m[..., None] * v)
