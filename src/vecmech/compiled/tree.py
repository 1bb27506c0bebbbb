"""Tree gravity, compiled: a Barnes-Hut octree (Barnes & Hut 1986, Nature 324, 446)
built and walked in numba, with monopole or quadrupole moments.

:func:`build` sorts the bodies along a Morton (Z-order) curve of 21 bits a
coordinate and splits the sorted range level by level into the octants of a
cube; a cell with at most :data:`LEAF` bodies is a leaf, and a cell whose bodies
all sit in one octant is not stored (its cube shrinks to that octant), so every
stored cell but a leaf has at least two children and there are at most ``2 n``
cells. The moments are summed from the leaves up: mass, centre of mass and the
traceless quadrupole ``Q_ij = Σ m (3 s_i s_j - s² δ_ij)`` about it (the children's
moved to the parent by the parallel-axis rule).

:func:`accelerations` walks the tree for each body (in parallel over bodies, in
their Morton order): a cell is taken whole when the body is farther from the
cell's centre of mass than ``side / θ + δ``, ``δ`` the distance from the
centre of mass to the cube's centre (Barnes' modified criterion: a body never
takes a cell it is inside; a leaf too is taken whole when far enough), by its
monopole ``-G M r / r³`` and, with
``order = 2``, its quadrupole ``G (Q r / r⁵ - 5/2 (r·Q r) r / r⁷)``, ``r`` from
the centre of mass to the body; otherwise its children are visited, and a leaf's
bodies are summed directly. Softening is Plummer's, as in the direct sum: ``r²``
is ``r² + ε²`` in every term. :func:`potentials` walks the same way for each
body's potential. Two-dimensional and one-dimensional systems are padded with
zeros (the tree is then a quadtree or a binary tree in effect).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from numpy.typing import NDArray

from .gravity import SUM_FASTMATH

__all__ = ["GROUP", "LEAF", "accelerations", "build", "potentials", "tree_forces", "tree_potential"]

FloatArray = NDArray[np.float64]

#: The most bodies a leaf holds.
LEAF = 8
#: The most bodies that walk the tree together (one interaction list for all).
#: Measured on Plummer spheres at theta 0.5 (1.6e4 to 1e6 bodies): from 32 to 128
#: bodies a group the force error fell by a fifth (a larger group's bounding box
#: opens more cells) and the time by a quarter to a half (fewer walks, longer
#: vectorised loops); 256 gained little more.
GROUP = 128
_BITS = 21
_STACK = 8 * (_BITS + 2)


@njit(cache=True, error_model="numpy")
def _spread(q):  # type: ignore[no-untyped-def]
    """The 21 low bits of ``q`` spread out to every third bit of a 63-bit word."""
    q &= 0x1FFFFF
    q = (q | (q << 32)) & 0x1F00000000FFFF
    q = (q | (q << 16)) & 0x1F0000FF0000FF
    q = (q | (q << 8)) & 0x100F00F00F00F00F
    q = (q | (q << 4)) & 0x10C30C30C30C30C3
    q = (q | (q << 2)) & 0x1249249249249249
    return q


@njit(cache=True, error_model="numpy")
def _keys(x, lo, side):  # type: ignore[no-untyped-def]
    """Each body's Morton key in the cube of corner ``lo (3,)`` and ``side``."""
    n = x.shape[0]
    keys = np.empty(n, np.int64)
    scale = (1 << _BITS) / side
    top = (1 << _BITS) - 1
    for i in range(n):
        key = 0
        for k in range(3):
            q = int((x[i, k] - lo[k]) * scale)
            q = min(max(q, 0), top)
            key |= _spread(q) << (2 - k)
        keys[i] = key
    return keys


@njit(cache=True, error_model="numpy")
def _octant_end(keys, start, end, shift, octant):  # type: ignore[no-untyped-def]
    """The first index in ``[start, end)`` whose key's octant at ``shift`` passes
    ``octant`` (the keys are sorted, so the octants are contiguous runs)."""
    a, b = start, end
    while a < b:
        mid = (a + b) // 2
        if ((keys[mid] >> shift) & 7) <= octant:
            a = mid + 1
        else:
            b = mid
    return a


@njit(cache=True, error_model="numpy")
def _split(keys, start, end, level):  # type: ignore[no-untyped-def]
    """The non-empty octants of the sorted range ``[start, end)`` at ``level``:
    their number, and their octant codes and ranges (arrays of 8)."""
    shift = 3 * (_BITS - 1 - level)
    codes = np.empty(8, np.int64)
    lows = np.empty(8, np.int64)
    highs = np.empty(8, np.int64)
    count = 0
    a = start
    for octant in range(8):
        b = _octant_end(keys, a, end, shift, octant)
        if b > a:
            codes[count], lows[count], highs[count] = octant, a, b
            count += 1
        a = b
    return count, codes, lows, highs


@njit(cache=True, error_model="numpy")
def _corner(corner, half, code):  # type: ignore[no-untyped-def]
    """The corner of octant ``code`` of a cube with this corner and half side."""
    out = np.empty(3)
    for k in range(3):
        out[k] = corner[k] + (half if (code >> (2 - k)) & 1 else 0.0)
    return out


@njit(cache=True, error_model="numpy")
def build(x, m):  # type: ignore[no-untyped-def]
    """The tree of bodies ``x (n, 3)``, ``m (n,)``: ``order (n,)`` (the bodies in
    Morton order) and the cells' arrays: ``start, end (c,)`` (ranges of ``order``),
    ``first, count (c,)`` (the children, stored together; count 0 for a leaf),
    ``side (c,)``, ``centre (c, 3)`` (of the cube), ``mass (c,)``, ``com (c, 3)``
    and ``quad (c, 6)`` (``Q_xx, Q_yy, Q_zz, Q_xy, Q_xz, Q_yz``). Cell 0 is the root."""
    n = x.shape[0]
    lo = np.empty(3)
    hi = np.empty(3)
    for k in range(3):
        lo[k], hi[k] = x[:, k].min(), x[:, k].max()
    side = max((hi - lo).max(), 1e-300) * (1.0 + 1e-12)
    keys = _keys(x, lo, side)
    order = np.argsort(keys)
    keys = keys[order]
    cap = 2 * n + 8
    start = np.empty(cap, np.int64)
    end = np.empty(cap, np.int64)
    first = np.zeros(cap, np.int64)
    count = np.zeros(cap, np.int64)
    sides = np.empty(cap)
    corners = np.empty((cap, 3))
    levels = np.empty(cap, np.int64)
    start[0], end[0], sides[0], levels[0] = 0, n, side, 0
    corners[0] = lo
    cells = 1
    stack = np.empty(cap, np.int64)
    top = 0
    stack[0] = 0
    top = 1
    while top > 0:
        top -= 1
        c = stack[top]
        if end[c] - start[c] <= LEAF:
            continue
        level = levels[c]
        corner = corners[c].copy()
        half = 0.5 * sides[c]
        k, codes, lows, highs = _split(keys, start[c], end[c], level)
        while k == 1 and level < _BITS - 1:  # one octant: shrink the cube, store nothing
            corner = _corner(corner, half, codes[0])
            level += 1
            half *= 0.5
            k, codes, lows, highs = _split(keys, start[c], end[c], level)
        if k == 1:  # coincident bodies past the keys' resolution: a leaf of them all
            continue
        sides[c], levels[c] = 2.0 * half, level
        corners[c] = corner
        first[c], count[c] = cells, k
        for j in range(k):
            child = cells + j
            start[child], end[child] = lows[j], highs[j]
            sides[child], levels[child] = half, level + 1
            corners[child] = _corner(corner, half, codes[j])
            stack[top] = child
            top += 1
        cells += k
    centre = np.empty((cells, 3))
    for c in range(cells):
        for k in range(3):
            centre[c, k] = corners[c, k] + 0.5 * sides[c]
    mass, com, quad = _moments(x, m, order, start[:cells], end[:cells], first, count, cells)
    return (
        order,
        start[:cells],
        end[:cells],
        first[:cells],
        count[:cells],
        sides[:cells],
        centre,
        mass,
        com,
        quad,
    )


@njit(cache=True, error_model="numpy")
def _moments(x, m, order, start, end, first, count, cells):  # type: ignore[no-untyped-def]
    """Each cell's mass, centre of mass and traceless quadrupole, from the leaves up
    (a cell's children have higher indices than it)."""
    mass = np.zeros(cells)
    com = np.zeros((cells, 3))
    quad = np.zeros((cells, 6))
    for c in range(cells - 1, -1, -1):
        if count[c] == 0:
            for p in range(start[c], end[c]):
                i = order[p]
                mass[c] += m[i]
                for k in range(3):
                    com[c, k] += m[i] * x[i, k]
            for k in range(3):
                com[c, k] /= mass[c]
            for p in range(start[c], end[c]):
                i = order[p]
                dx, dy, dz = x[i, 0] - com[c, 0], x[i, 1] - com[c, 1], x[i, 2] - com[c, 2]
                _add_quad(quad[c], m[i], dx, dy, dz)
        else:
            for j in range(first[c], first[c] + count[c]):
                mass[c] += mass[j]
                for k in range(3):
                    com[c, k] += mass[j] * com[j, k]
            for k in range(3):
                com[c, k] /= mass[c]
            for j in range(first[c], first[c] + count[c]):
                for q in range(6):
                    quad[c, q] += quad[j, q]
                dx, dy, dz = com[j, 0] - com[c, 0], com[j, 1] - com[c, 1], com[j, 2] - com[c, 2]
                _add_quad(quad[c], mass[j], dx, dy, dz)
    return mass, com, quad


@njit(cache=True, error_model="numpy")
def _add_quad(q, m, dx, dy, dz):  # type: ignore[no-untyped-def]
    """``q += m (3 s s^T - s² I)`` for ``s = (dx, dy, dz)``, as six components."""
    s2 = dx * dx + dy * dy + dz * dz
    q[0] += m * (3.0 * dx * dx - s2)
    q[1] += m * (3.0 * dy * dy - s2)
    q[2] += m * (3.0 * dz * dz - s2)
    q[3] += m * 3.0 * dx * dy
    q[4] += m * 3.0 * dx * dz
    q[5] += m * 3.0 * dy * dz


@njit(cache=True, error_model="numpy")
def _opening(side, centre, com, theta):  # type: ignore[no-untyped-def]
    """Each cell's squared opening distance ``(side / θ + δ)²``."""
    cells = side.shape[0]
    out = np.empty(cells)
    for c in range(cells):
        d2 = 0.0
        for k in range(3):
            d2 += (com[c, k] - centre[c, k]) ** 2
        r = side[c] / theta + np.sqrt(d2)
        out[c] = r * r
    return out


@njit(cache=True, error_model="numpy")
def _groups(start, end, first, count):  # type: ignore[no-untyped-def]
    """The cells that walk the tree together: the largest cells of at most
    :data:`GROUP` bodies (or leaves), in Morton order."""
    cells = start.shape[0]
    out = np.empty(cells, np.int64)
    k = 0
    stack = np.empty(cells, np.int64)
    stack[0] = 0
    top = 1
    while top > 0:
        top -= 1
        c = stack[top]
        if count[c] == 0 or end[c] - start[c] <= GROUP:
            out[k] = c
            k += 1
            continue
        for j in range(first[c] + count[c] - 1, first[c] - 1, -1):
            stack[top] = j
            top += 1
    return out[:k]


@njit(cache=True, error_model="numpy")
def _interactions(x, tree, reach2, g, cells_out, bodies_out):  # type: ignore[no-untyped-def]
    """The interaction lists of group cell ``g``: the cells taken whole (far from
    every body of the group: the distance from the cell's centre of mass to the
    group's bounding box passes the opening distance) into ``cells_out``, and the
    bodies of the leaves that are not, as Morton positions, into ``bodies_out``.
    Returns their lengths (-1, -1 when a list is full: the caller grows it)."""
    perm, start, end, first, count, com = tree[0], tree[1], tree[2], tree[3], tree[4], tree[8]
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for q in range(start[g], end[g]):
        i = perm[q]
        for k in range(3):
            lo[k] = min(lo[k], x[i, k])
            hi[k] = max(hi[k], x[i, k])
    nc, nb = 0, 0
    stack = np.empty(_STACK, np.int64)
    stack[0] = 0
    top = 1
    while top > 0:
        top -= 1
        c = stack[top]
        d2 = 0.0
        for k in range(3):
            d = max(lo[k] - com[c, k], 0.0, com[c, k] - hi[k])
            d2 += d * d
        if d2 > reach2[c]:
            if nc == cells_out.shape[0]:
                return -1, -1
            cells_out[nc] = c
            nc += 1
        elif count[c] > 0:
            for j in range(first[c], first[c] + count[c]):
                stack[top] = j
                top += 1
        else:
            if nb + end[c] - start[c] > bodies_out.shape[0]:
                return -1, -1
            for q in range(start[c], end[c]):
                bodies_out[nb] = q
                nb += 1
    return nc, nb


@njit(cache=True, error_model="numpy", parallel=True)
def accelerations(x, m, tree, theta, order, G, eps2, out):  # type: ignore[no-untyped-def]
    """Each body's acceleration into ``out (n, 3)``, by walking ``tree`` (from
    :func:`build`) with opening angle ``theta`` and multipoles up to ``order`` (0 or
    2): a group of bodies (:func:`_groups`) walks once, gathers its interaction
    lists into contiguous arrays, and each of its bodies sums them in vectorised
    loops. Returns the number of pairs of distinct bodies met at zero softened
    distance (left out of the sums)."""
    perm, start, end, first, count, side, centre, mass, com, quad = tree
    reach2 = _opening(side, centre, com, theta)
    groups = _groups(start, end, first, count)
    met = np.zeros(groups.shape[0], np.int64)
    for gi in prange(groups.shape[0]):
        g = groups[gi]
        nc, nb, cells_out, bodies_out = _lists(x, tree, reach2, g)
        far = _gather_cells(com, mass, quad, cells_out, nc)
        near = _gather_bodies(x, m, perm, bodies_out, nb)
        for p in range(start[g], end[g]):
            i = perm[p]
            xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
            ax, ay, az = _far(xi, yi, zi, far, order, eps2)
            bx, by, bz, zeros = _near(xi, yi, zi, near, eps2)
            out[i, 0], out[i, 1], out[i, 2] = G * (ax + bx), G * (ay + by), G * (az + bz)
            met[gi] += zeros - 1 if eps2 == 0.0 else zeros  # (itself, at zero distance)
    return met.sum() // 2


@njit(cache=True, error_model="numpy")
def _lists(x, tree, reach2, g):  # type: ignore[no-untyped-def]
    """:func:`_interactions` with lists that grow until they hold it all."""
    size = 4096
    while True:
        cells_out = np.empty(size, np.int64)
        bodies_out = np.empty(size, np.int64)
        nc, nb = _interactions(x, tree, reach2, g, cells_out, bodies_out)
        if nc >= 0:
            return nc, nb, cells_out, bodies_out
        size *= 4


@njit(cache=True, error_model="numpy")
def _gather_cells(com, mass, quad, cells, nc):  # type: ignore[no-untyped-def]
    """The listed cells' centres of mass, masses and quadrupoles, shape ``(10, nc)``."""
    out = np.empty((10, nc))
    for t in range(nc):
        c = cells[t]
        out[0, t], out[1, t], out[2, t], out[3, t] = com[c, 0], com[c, 1], com[c, 2], mass[c]
        for q in range(6):
            out[4 + q, t] = quad[c, q]
    return out


@njit(cache=True, error_model="numpy")
def _gather_bodies(x, m, perm, bodies, nb):  # type: ignore[no-untyped-def]
    """The listed bodies' positions and masses, shape ``(4, nb)``."""
    out = np.empty((4, nb))
    for t in range(nb):
        j = perm[bodies[t]]
        out[0, t], out[1, t], out[2, t], out[3, t] = x[j, 0], x[j, 1], x[j, 2], m[j]
    return out


@njit(cache=True, error_model="numpy", fastmath=SUM_FASTMATH)
def _far(xi, yi, zi, far, order, eps2):  # type: ignore[no-untyped-def]
    """The acceleration (over G) at a point from the cells taken whole, ``far``
    as :func:`_gather_cells` lays them out."""
    ax, ay, az = 0.0, 0.0, 0.0
    cx, cy, cz, cm = far[0], far[1], far[2], far[3]
    if order >= 2:
        qxx, qyy, qzz, qxy, qxz, qyz = far[4], far[5], far[6], far[7], far[8], far[9]
        for t in range(far.shape[1]):
            rx, ry, rz = xi - cx[t], yi - cy[t], zi - cz[t]
            s2 = rx * rx + ry * ry + rz * rz + eps2
            inv2 = 1.0 / s2
            inv3 = inv2 / np.sqrt(s2)
            inv5 = inv3 * inv2
            qx = qxx[t] * rx + qxy[t] * ry + qxz[t] * rz
            qy = qxy[t] * rx + qyy[t] * ry + qyz[t] * rz
            qz = qxz[t] * rx + qyz[t] * ry + qzz[t] * rz
            f = -cm[t] * inv3 - 2.5 * (rx * qx + ry * qy + rz * qz) * inv5 * inv2
            ax += f * rx + qx * inv5
            ay += f * ry + qy * inv5
            az += f * rz + qz * inv5
        return ax, ay, az
    for t in range(far.shape[1]):
        rx, ry, rz = xi - cx[t], yi - cy[t], zi - cz[t]
        s2 = rx * rx + ry * ry + rz * rz + eps2
        f = -cm[t] / (s2 * np.sqrt(s2))
        ax += f * rx
        ay += f * ry
        az += f * rz
    return ax, ay, az


@njit(cache=True, error_model="numpy", fastmath=SUM_FASTMATH)
def _near(xi, yi, zi, near, eps2):  # type: ignore[no-untyped-def]
    """The acceleration (over G) at a point from the listed bodies one by one, and
    how many sit at zero softened distance (itself among them with no softening:
    those add nothing)."""
    px, py, pz, pm = near[0], near[1], near[2], near[3]
    ax, ay, az = 0.0, 0.0, 0.0
    zeros = 0
    for t in range(near.shape[1]):
        dx, dy, dz = px[t] - xi, py[t] - yi, pz[t] - zi
        s2 = eps2 + dx * dx + dy * dy + dz * dz
        z = s2 == 0.0
        zeros += z
        f = 0.0 if z else pm[t] / (s2 * np.sqrt(s2))
        ax += f * dx
        ay += f * dy
        az += f * dz
    return ax, ay, az, zeros


@njit(cache=True, error_model="numpy", parallel=True)
def potentials(x, m, tree, theta, order, G, eps2, out):  # type: ignore[no-untyped-def]
    """Each body's potential (J/kg) into ``out (n,)``, from the interaction lists
    of :func:`accelerations`: ``-G M / r - G (r·Q r) / (2 r⁵)`` for a cell taken
    whole (the quadrupole term with ``order`` 2), ``-G m_j / r`` for the others."""
    perm, start, end, first, count, side, centre, mass, com, quad = tree
    reach2 = _opening(side, centre, com, theta)
    groups = _groups(start, end, first, count)
    for gi in prange(groups.shape[0]):
        g = groups[gi]
        nc, nb, cells_out, bodies_out = _lists(x, tree, reach2, g)
        for p in range(start[g], end[g]):
            i = perm[p]
            xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
            phi = 0.0
            for t in range(nc):
                c = cells_out[t]
                rx, ry, rz = xi - com[c, 0], yi - com[c, 1], zi - com[c, 2]
                inv = 1.0 / np.sqrt(rx * rx + ry * ry + rz * rz + eps2)
                phi -= mass[c] * inv
                if order >= 2:
                    qx = quad[c, 0] * rx + quad[c, 3] * ry + quad[c, 4] * rz
                    qy = quad[c, 3] * rx + quad[c, 1] * ry + quad[c, 5] * rz
                    qz = quad[c, 4] * rx + quad[c, 5] * ry + quad[c, 2] * rz
                    phi -= 0.5 * (rx * qx + ry * qy + rz * qz) * inv**5
            for t in range(nb):
                j = perm[bodies_out[t]]
                if j == i:
                    continue
                dx, dy, dz = x[j, 0] - xi, x[j, 1] - yi, x[j, 2] - zi
                s2 = eps2 + dx * dx + dy * dy + dz * dz
                if s2 > 0.0:
                    phi -= m[j] / np.sqrt(s2)
            out[i] = G * phi


def _padded(x: FloatArray) -> FloatArray:
    """``x (n, d)`` as ``(n, 3)``, missing components zero."""
    if x.shape[1] == 3:
        return np.ascontiguousarray(x)
    out = np.zeros((x.shape[0], 3))
    out[:, : x.shape[1]] = x
    return out


def tree_forces(
    x: FloatArray, m: FloatArray, G: float, eps2: float, theta: float, order: int
) -> tuple[FloatArray, bool]:
    """Gravitational forces by the tree, shape ``(n, d)`` for ``x (n, d)``, ``m
    (n,)``; and whether two distinct bodies sit at zero softened distance (left
    out; the caller raises)."""
    n, d = x.shape
    if n < 2:
        return np.zeros_like(x), False
    x3 = _padded(x)
    m = np.ascontiguousarray(m, dtype=float)
    acc = np.empty((n, 3))
    met = accelerations(x3, m, build(x3, m), float(theta), int(order), float(G), float(eps2), acc)
    return acc[:, :d] * m[:, None], int(met) > 0


def tree_potential(
    x: FloatArray, m: FloatArray, G: float, eps2: float, theta: float, order: int
) -> float:
    """The potential energy by the tree, ``½ Σ m_i φ_i`` (J)."""
    n = x.shape[0]
    if n < 2:
        return 0.0
    x3 = _padded(x)
    m = np.ascontiguousarray(m, dtype=float)
    phi = np.empty(n)
    potentials(x3, m, build(x3, m), float(theta), int(order), float(G), float(eps2), phi)
    return 0.5 * float(np.dot(m, phi))
