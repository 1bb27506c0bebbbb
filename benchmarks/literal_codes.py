"""``python -m benchmarks.literal_codes``: why the lanes take each force slot's kind as
a compile-time constant.

A stripped-down lane loop (16 lanes, 8 Verlet steps a pass, two force slots, three
field laws) compiled twice: once with the slots' kinds as literals (straight-line
code, as :mod:`vecmech.kernels.lanes` does), once with a runtime branch on each
kind. Prints each variant's compile time and steady time, and their ratio, for
several combinations of kinds. (On a 2-core AMD EPYC, two runs: the runtime
branch ran 1.2x to 5.5x slower, most where the laws are cheapest: it keeps the
compiler from vectorising the lanes; each literal combination costs its compile,
about a second here and 13 s for a whole lane kernel.)
"""

from __future__ import annotations

import math
import time

import numpy as np
from numba import literally, njit  # type: ignore[attr-defined]
from numba.core import types
from numba.extending import overload


@njit(inline="always", error_model="numpy")
def _constant(P, vx, vy):  # type: ignore[no-untyped-def]
    return P[0] * P[1], P[0] * P[2]


@njit(inline="always", error_model="numpy")
def _linear(P, vx, vy):  # type: ignore[no-untyped-def]
    return -P[0] * P[1] * (vx - P[2]), -P[0] * P[1] * (vy - P[3])


@njit(inline="always", error_model="numpy")
def _quadratic(P, vx, vy):  # type: ignore[no-untyped-def]
    ux, uy = vx - P[2], vy - P[3]
    c = -P[0] * P[1] * math.sqrt(ux * ux + uy * uy)
    return c * ux, c * uy


def law(K, P, vx, vy):  # type: ignore[no-untyped-def]
    raise NotImplementedError("compiled code only")


@overload(law, inline="always")
def _law(K, P, vx, vy):  # type: ignore[no-untyped-def]
    if isinstance(K, types.IntegerLiteral):  # straight-line code for this kind
        fn = (None, _constant, _linear, _quadratic)[K.literal_value]
        if fn is None:
            return lambda K, P, vx, vy: (0.0, 0.0)
        return lambda K, P, vx, vy: fn(P, vx, vy)

    def branch(K, P, vx, vy):  # type: ignore[no-untyped-def]
        if K == 1:
            return _constant(P, vx, vy)
        if K == 2:
            return _linear(P, vx, vy)
        if K == 3:
            return _quadratic(P, vx, vy)
        return 0.0, 0.0

    return branch


@njit(error_model="numpy", forceinline=True)
def _accel(K1, K2, P1, P2, vx, vy):  # type: ignore[no-untyped-def]
    a, b = law(K1, P1, vx, vy), law(K2, P2, vx, vy)
    ax, ay = 0.0, -9.81
    if K1 > 0:
        ax, ay = ax + a[0], ay + a[1]
    if K2 > 0:
        ax, ay = ax + b[0], ay + b[1]
    return ax, ay


@njit(error_model="numpy", forceinline=True)
def _verlet(K1, K2, h, st, P1, P2):  # type: ignore[no-untyped-def]
    x, y, vx, vy = st
    a = _accel(K1, K2, P1, P2, vx, vy)
    vx, vy = vx + 0.5 * h * a[0], vy + 0.5 * h * a[1]
    x, y = x + h * vx, y + h * vy
    a = _accel(K1, K2, P1, P2, vx, vy)
    vx, vy = vx + 0.5 * h * a[0], vy + 0.5 * h * a[1]
    go = y > -100.0
    return (x if go else st[0], y if go else st[1], vx if go else st[2], vy if go else st[3])


@njit(error_model="numpy")
def _lanes(K1, K2, T, P1, P2, passes):  # type: ignore[no-untyped-def]
    for _ in range(passes):
        for ln in range(16):
            st = (T[0, ln], T[1, ln], T[2, ln], T[3, ln])
            for _k in range(8):
                st = _verlet(K1, K2, 1e-3, st, P1, P2)
            T[0, ln], T[1, ln], T[2, ln], T[3, ln] = st
    return T


@njit(error_model="numpy")
def literal(K1, K2, T, P1, P2, passes):  # type: ignore[no-untyped-def]
    return _lanes(literally(K1), literally(K2), T, P1, P2, passes)


@njit(error_model="numpy")
def branched(K1, K2, T, P1, P2, passes):  # type: ignore[no-untyped-def]
    return _lanes(K1, K2, T, P1, P2, passes)


def main() -> None:
    P1 = (1.0, 0.5, 0.1, 0.0)
    P2 = (1.0, 0.01, 0.0, 0.0)
    T0 = np.random.default_rng(0).random((4, 16))
    print("kinds    literal: compile, run      branched: compile, run     branched/literal")
    for K in ((0, 0), (1, 0), (3, 0), (1, 3), (2, 3)):
        times = {}
        for name, fn in (("literal", literal), ("branched", branched)):
            t0 = time.perf_counter()
            first = fn(K[0], K[1], T0.copy(), P1, P2, 1)
            compiled = time.perf_counter() - t0
            runs = []
            for _ in range(5):
                T = T0.copy()
                t0 = time.perf_counter()
                out = fn(K[0], K[1], T, P1, P2, 400_000)
                runs.append(time.perf_counter() - t0)
            times[name] = (compiled, min(runs), out)
        (lc, lr, lo), (bc, br, bo) = times["literal"], times["branched"]
        assert np.array_equal(lo, bo) and first is not None  # the same arithmetic
        print(f"{K}   {lc:5.2f} s, {lr:.4f} s        {bc:5.2f} s, {br:.4f} s        {br / lr:.2f}x")


if __name__ == "__main__":
    main()
