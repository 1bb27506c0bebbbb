"""The compiled stepper: each fixed-step integrator's own data, interpreted per lane.

``step(METHOD, K1, K2, K3, h, x, y, z, vx, vy, vz, fc, im, P1, P2, P3)`` takes one
step of the method whose code is the literal integer ``METHOD`` (its index in
:func:`vecmech.integrators.integrator_names`). The method's
:attr:`~vecmech.integrators.Integrator.scheme` (a Runge-Kutta
:class:`~vecmech.integrators.Tableau` without first-same-as-last, or any
:class:`~vecmech.integrators.SplittingCoefficients`) is read while the caller is
typed (an :func:`numba.extending.overload` on the literal code) and unrolled into
a chain of small inlined functions, one a stage or a kick-drift pair, with the
coefficients as constants: straight-line code per method, and the numpy
steppers' arithmetic term for term (the same products, sums in the same order,
zero coefficients skipped), so the two executors agree to the last bit where the
forces do.

The forces are the lanes' model (see :mod:`.lanes`): ``F = FC + S1 + S2 + S3``,
``FC`` the gravity force ``fc`` (a 3-tuple) and ``Sk`` the field force of code
``Kk`` with parameters ``Pk`` (:func:`.laws.field_force`), functions of the
velocity only; ``im`` is ``1 / m``. ``step`` returns ``(x1, y1, z1, vx1, vy1,
vz1, w1, w2, w3)``, ``wk`` the work of slot ``k`` over the step by the method's
own quadrature.

``uses_trapezoid(METHOD)`` and ``evaluations(METHOD, K1, K2, K3)`` are the
method's work quadrature and force evaluations per step, as compile-time
constants.
"""

from __future__ import annotations

from typing import Any

from numba import literally, njit, types  # type: ignore[attr-defined]
from numba.core import errors
from numba.extending import overload

from ..forces import FIELD_LAWS
from ..integrators import (
    Integrator,
    SplittingCoefficients,
    Tableau,
    get_integrator,
    integrator_names,
)
from . import stepper_runs
from .laws import field_force, literal_code

__all__ = ["accel", "evaluations", "forces", "step", "trapezoid", "uses_trapezoid"]


@njit(cache=True, error_model="numpy")
def forces(K1, K2, K3, P1, P2, P3, vx, vy, vz):  # type: ignore[no-untyped-def]
    """The three slots' forces at velocity ``v``, as one 9-tuple."""
    K1, K2, K3 = literally(K1), literally(K2), literally(K3)
    a = field_force(K1, P1, vx, vy, vz)
    b = field_force(K2, P2, vx, vy, vz)
    c = field_force(K3, P3, vx, vy, vz)
    return a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]


@njit(cache=True, error_model="numpy")
def accel(K1, K2, K3, fc, im, F):  # type: ignore[no-untyped-def]
    """``(FC + S1 + S2 + S3) / m`` in the driver's order, present slots only."""
    K1, K2, K3 = literally(K1), literally(K2), literally(K3)
    ax, ay, az = fc
    if K1 > 0:
        ax, ay, az = ax + F[0], ay + F[1], az + F[2]
    if K2 > 0:
        ax, ay, az = ax + F[3], ay + F[4], az + F[5]
    if K3 > 0:
        ax, ay, az = ax + F[6], ay + F[7], az + F[8]
    return ax * im, ay * im, az * im


@njit(cache=True, error_model="numpy", forceinline=True)
def _power(F, v):  # type: ignore[no-untyped-def]
    """``F_k · v`` for the three slots (``v`` a 3-tuple)."""
    return (
        F[0] * v[0] + F[1] * v[1] + F[2] * v[2],
        F[3] * v[0] + F[4] * v[1] + F[5] * v[2],
        F[6] * v[0] + F[7] * v[1] + F[8] * v[2],
    )


@njit(cache=True, error_model="numpy")
def trapezoid(F0, F1, dx, dy, dz):  # type: ignore[no-untyped-def]
    """Trapezoid work ``Δx · (F0 + F1) / 2`` for the three slots."""
    return (
        0.5 * (dx * (F0[0] + F1[0]) + dy * (F0[1] + F1[1]) + dz * (F0[2] + F1[2])),
        0.5 * (dx * (F0[3] + F1[3]) + dy * (F0[4] + F1[4]) + dz * (F0[5] + F1[5])),
        0.5 * (dx * (F0[6] + F1[6]) + dy * (F0[7] + F1[7]) + dz * (F0[8] + F1[8])),
    )


@njit(cache=True, error_model="numpy", forceinline=True)
def _axpy(x, s, k):  # type: ignore[no-untyped-def]
    """``x + s k`` for 3-tuples."""
    return x[0] + s * k[0], x[1] + s * k[1], x[2] + s * k[2]


def _method(METHOD: Any) -> Integrator:
    if not isinstance(METHOD, types.IntegerLiteral):
        raise errors.RequireLiteralValue("the method code must be a compile-time constant")
    return get_integrator(integrator_names()[int(METHOD.literal_value)])


def _scheme(METHOD: Any) -> object:
    return _method(METHOD).scheme


def _velocity_dependent(*K: Any) -> bool:
    """Whether a slot's law of these literal codes reads the velocity."""
    return any(FIELD_LAWS[c].reads_velocity for c in map(literal_code, K) if c)


def _nonzero(weights: tuple[float, ...]) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """The indices and values of the non-zero weights, in order."""
    terms = [(j, w) for j, w in enumerate(weights) if w != 0.0]
    return tuple(j for j, _ in terms), tuple(w for _, w in terms)


# ----------------------------------------------------------------- Runge-Kutta
# A stage's derivative is one 9-tuple: the stage velocity (the derivative of x),
# the acceleration, and the three slots' power (the work equation).


def _rk_combine(idx: tuple[int, ...], wts: tuple[float, ...], velocity: bool = False) -> Any:
    """``base + Σ (s w_j) k_j`` over the 9-tuples ``k_j`` of ``ks`` (with
    ``velocity``, over their accelerations only, for a 3-tuple ``base``), one term
    at a time in order (a chain of one function a term: straight-line code). With
    ``s = h`` it is the numpy stepper's ``_stage``, with ``s = 1`` its
    ``_weighted`` (``1 w_j`` is ``w_j``)."""
    if not idx:

        @njit(error_model="numpy", forceinline=True)
        def nothing(base, s, ks):  # type: ignore[no-untyped-def]
            return base

        return nothing
    j, w = idx[0], wts[0]
    rest = _rk_combine(idx[1:], wts[1:])
    if velocity:
        rest_v = _rk_combine(idx[1:], wts[1:], velocity=True)

        @njit(error_model="numpy", forceinline=True)
        def term_v(base, s, ks):  # type: ignore[no-untyped-def]
            k = ks[j]
            c = s * w
            return rest_v((base[0] + c * k[3], base[1] + c * k[4], base[2] + c * k[5]), s, ks)

        return term_v

    @njit(error_model="numpy", forceinline=True)
    def term(base, s, ks):  # type: ignore[no-untyped-def]
        k = ks[j]
        c = s * w
        acc = (
            base[0] + c * k[0], base[1] + c * k[1], base[2] + c * k[2],
            base[3] + c * k[3], base[4] + c * k[4], base[5] + c * k[5],
            base[6] + c * k[6], base[7] + c * k[7], base[8] + c * k[8],
        )  # fmt: skip
        return rest(acc, s, ks)

    return term


def _rk_stage(row: tuple[float, ...], nxt: Any) -> Any:
    """Stage ``i`` of a tableau (``row``: its ``a_i0 .. a_i,i-1``): its state from
    the earlier stages, its forces, its derivative appended to ``ks``; then ``nxt``."""
    idx, wts = _nonzero(row)
    combine = _rk_combine(idx, wts, velocity=True)

    @njit(error_model="numpy", forceinline=True)
    def stage(K1, K2, K3, h, x, v, ks, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
        # (the lanes' forces do not read the position: the stage's is not needed)
        vs = combine(v, h, ks)
        F = forces(K1, K2, K3, P1, P2, P3, vs[0], vs[1], vs[2])
        a = accel(K1, K2, K3, fc, im, F)
        p = _power(F, vs)
        k = (vs[0], vs[1], vs[2], a[0], a[1], a[2], p[0], p[1], p[2])
        # (numba builds a longer tuple by concatenation, not by unpacking)
        return nxt(K1, K2, K3, h, x, v, ks + (k,), fc, im, P1, P2, P3)  # noqa: RUF005

    return stage


def _rk_finish(tab: Tableau) -> Any:
    """``y + (h / denominator) Σ b_j k_j``, and the work with the same weights."""
    idx, wts = _nonzero(tab.b)
    j0, w0 = idx[0], wts[0]
    rest = _rk_combine(idx[1:], wts[1:])
    den = tab.denominator

    @njit(error_model="numpy", forceinline=True)
    def finish(K1, K2, K3, h, x, v, ks, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
        k = ks[j0]
        first = (
            w0 * k[0], w0 * k[1], w0 * k[2], w0 * k[3], w0 * k[4], w0 * k[5],
            w0 * k[6], w0 * k[7], w0 * k[8],
        )  # fmt: skip
        t = rest(first, 1.0, ks)
        sc = h / den
        return (
            x[0] + sc * t[0], x[1] + sc * t[1], x[2] + sc * t[2],
            v[0] + sc * t[3], v[1] + sc * t[4], v[2] + sc * t[5],
            sc * t[6], sc * t[7], sc * t[8],
        )  # fmt: skip

    return finish


def _runge_kutta(tab: Tableau) -> Any:
    chain = _rk_finish(tab)
    for i in range(tab.stages - 1, 0, -1):
        chain = _rk_stage(tab.a[i], chain)

    def impl(METHOD, K1, K2, K3, h, x, y, z, vx, vy, vz, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
        F0 = forces(K1, K2, K3, P1, P2, P3, vx, vy, vz)
        a = accel(K1, K2, K3, fc, im, F0)
        p = _power(F0, (vx, vy, vz))
        k0 = (vx, vy, vz, a[0], a[1], a[2], p[0], p[1], p[2])
        return chain(K1, K2, K3, h, (x, y, z), (vx, vy, vz), (k0,), fc, im, P1, P2, P3)

    return impl


# ------------------------------------------------------------------- splitting


# The scheme's branches (a zero kick, the work quadrature, velocity-dependent
# forces) are taken here, in Python, while the chain is built: the compiled
# functions hold no branches of their own.


def _forces_at(refresh: bool, predict: bool, b: float) -> Any:
    """The forces where kick ``b`` acts and their acceleration: those of the kick
    before (not ``refresh``), or new ones at the position and at the velocity
    predicted with the previous acceleration (``predict``) or at the velocity."""
    if not refresh:

        @njit(error_model="numpy", forceinline=True)
        def same(K1, K2, K3, h, v, F, acc, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
            return F, acc

        return same
    if predict:

        @njit(error_model="numpy", forceinline=True)
        def predicted(K1, K2, K3, h, v, F, acc, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
            vk = _axpy(v, b * h, acc)
            Fk = forces(K1, K2, K3, P1, P2, P3, vk[0], vk[1], vk[2])
            return Fk, accel(K1, K2, K3, fc, im, Fk)

        return predicted

    @njit(error_model="numpy", forceinline=True)
    def fresh(K1, K2, K3, h, v, F, acc, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
        Fk = forces(K1, K2, K3, P1, P2, P3, v[0], v[1], v[2])
        return Fk, accel(K1, K2, K3, fc, im, Fk)

    return fresh


def _kick(b: float) -> Any:
    """``v + b h acc``; nothing for a zero kick."""
    if b == 0.0:

        @njit(error_model="numpy", forceinline=True)
        def none(h, v, acc):  # type: ignore[no-untyped-def]
            return v

        return none

    @njit(error_model="numpy", forceinline=True)
    def kick(h, v, acc):  # type: ignore[no-untyped-def]
        return _axpy(v, b * h, acc)

    return kick


def _drift_work(a: float, kick_work: bool) -> Any:
    """The ``"kick"`` quadrature's term of a drift, ``w + (a h) F · v``, or none."""
    if not kick_work:

        @njit(error_model="numpy", forceinline=True)
        def none(h, w, F, v):  # type: ignore[no-untyped-def]
            return w

        return none

    @njit(error_model="numpy", forceinline=True)
    def term(h, w, F, v):  # type: ignore[no-untyped-def]
        return _axpy(w, a * h, _power(F, v))

    return term


def _kick_drift(i: int, b: float, a: float, kick_work: bool, veldep: bool, nxt: Any) -> Any:
    """Kick ``b_i`` then drift ``a_(i+1)`` (the numpy stepper's loop body); the
    state ``(x, v, F, acc, w)`` goes on to ``nxt``."""
    at = _forces_at(i > 0 and b != 0.0, veldep, b)
    kick = _kick(b)
    work = _drift_work(a, kick_work)

    @njit(error_model="numpy", forceinline=True)
    def kd(K1, K2, K3, h, x, v, F, acc, w, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
        Fk, ak = at(K1, K2, K3, h, v, F, acc, fc, im, P1, P2, P3)
        vk = kick(h, v, ak)
        xk = _axpy(x, a * h, vk)
        wk = work(h, w, Fk, vk)
        return nxt(K1, K2, K3, h, xk, vk, Fk, ak, wk, fc, im, P1, P2, P3)

    return kd


def _last_kick(b: float, end_forces: bool, veldep: bool) -> Any:
    """The last kick, with the forces at the step's end; returns ``(x, v, F1, w)``,
    ``F1`` the forces at the end state (for the trapezoid; with a last kick of zero
    they are evaluated only when ``end_forces``)."""
    if b == 0.0:
        at = _forces_at(end_forces, False, 0.0)

        @njit(error_model="numpy", forceinline=True)
        def drifted(K1, K2, K3, h, x, v, F, acc, w, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
            F1, _ = at(K1, K2, K3, h, v, F, acc, fc, im, P1, P2, P3)
            return x, v, F1, w

        return drifted
    if veldep:

        @njit(error_model="numpy", forceinline=True)
        def predicted(K1, K2, K3, h, x, v, F, acc, w, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
            vp = _axpy(v, b * h, acc)  # the end velocity, predicted
            Fp = forces(K1, K2, K3, P1, P2, P3, vp[0], vp[1], vp[2])
            v1 = _axpy(v, b * h, accel(K1, K2, K3, fc, im, Fp))
            # the driver's forces at the end velocity
            return x, v1, forces(K1, K2, K3, P1, P2, P3, v1[0], v1[1], v1[2]), w

        return predicted

    @njit(error_model="numpy", forceinline=True)
    def last(K1, K2, K3, h, x, v, F, acc, w, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
        F1 = forces(K1, K2, K3, P1, P2, P3, v[0], v[1], v[2])  # (the velocity is not read)
        return x, _axpy(v, b * h, accel(K1, K2, K3, fc, im, F1)), F1, w

    return last


def _step_work(kick_work: bool) -> Any:
    """The step's work from the chain's: the ``"kick"`` quadrature's sum as it is,
    or the trapezoid ``Δx · (F0 + F1) / 2`` over the step."""
    if kick_work:

        @njit(error_model="numpy", forceinline=True)
        def summed(F0, F1, x, x1, w):  # type: ignore[no-untyped-def]
            return w

        return summed

    @njit(error_model="numpy", forceinline=True)
    def trap(F0, F1, x, x1, w):  # type: ignore[no-untyped-def]
        return trapezoid(F0, F1, x1[0] - x[0], x1[1] - x[1], x1[2] - x[2])

    return trap


def _splitting(co: SplittingCoefficients, veldep: bool) -> Any:
    kick_work = co.work == "kick"
    chain = _last_kick(co.kicks[-1], not kick_work, veldep)
    for i in range(len(co.drifts) - 1, -1, -1):
        chain = _kick_drift(i, co.kicks[i], co.drifts[i], kick_work, veldep, chain)
    work = _step_work(kick_work)

    def impl(METHOD, K1, K2, K3, h, x, y, z, vx, vy, vz, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
        F0 = forces(K1, K2, K3, P1, P2, P3, vx, vy, vz)
        a0 = accel(K1, K2, K3, fc, im, F0)
        x0 = (x, y, z)
        x1, v1, F1, w = chain(
            K1, K2, K3, h, x0, (vx, vy, vz), F0, a0, (0.0, 0.0, 0.0), fc, im, P1, P2, P3
        )
        w = work(F0, F1, x0, x1, w)
        return x1[0], x1[1], x1[2], v1[0], v1[1], v1[2], w[0], w[1], w[2]

    return impl


# ----------------------------------------------------------- the entry points


def step(
    METHOD: int,
    K1: int,
    K2: int,
    K3: int,
    h: float,
    x: float,
    y: float,
    z: float,
    vx: float,
    vy: float,
    vz: float,
    fc: Any,
    im: float,
    P1: Any,
    P2: Any,
    P3: Any,
) -> tuple[float, float, float, float, float, float, float, float, float]:
    """One step of the method of code ``METHOD`` (compiled code only; see the module)."""
    raise NotImplementedError("step is reached from compiled code only")


def uses_trapezoid(METHOD: int) -> bool:
    """Whether the method's work is the trapezoid over the step (compiled code only)."""
    raise NotImplementedError("uses_trapezoid is reached from compiled code only")


def evaluations(METHOD: int, K1: int, K2: int, K3: int) -> int:
    """Force evaluations per step of the method with these slots (compiled code only)."""
    raise NotImplementedError("evaluations is reached from compiled code only")


# (the typing functions carry no annotations: numba compares their parameters with
# the implementations')
@overload(step, jit_options={"forceinline": True})
def _step(METHOD, K1, K2, K3, h, x, y, z, vx, vy, vz, fc, im, P1, P2, P3):  # type: ignore[no-untyped-def]
    scheme = _scheme(METHOD)
    if isinstance(scheme, SplittingCoefficients):
        return _splitting(scheme, _velocity_dependent(K1, K2, K3))
    if isinstance(scheme, Tableau) and stepper_runs(scheme):
        return _runge_kutta(scheme)
    raise errors.TypingError(f"the compiled stepper does not run {scheme!r}")


@overload(uses_trapezoid, inline="always")
def _uses_trapezoid(METHOD):  # type: ignore[no-untyped-def]
    scheme = _scheme(METHOD)
    flag = isinstance(scheme, SplittingCoefficients) and scheme.work == "trapezoid"

    def impl(METHOD):  # type: ignore[no-untyped-def]
        return flag

    return impl


@overload(evaluations, inline="always")
def _evaluations(METHOD, K1, K2, K3):  # type: ignore[no-untyped-def]
    n = _method(METHOD).evaluations(_velocity_dependent(K1, K2, K3))

    def impl(METHOD, K1, K2, K3):  # type: ignore[no-untyped-def]
        return n

    return impl
