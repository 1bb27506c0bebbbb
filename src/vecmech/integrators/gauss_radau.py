"""IAS15: a 15th-order Gauss-Radau predictor-corrector with adaptive steps, as data
and element-wise rules, and its numpy stepper.

After Everhart (1985, "An efficient integrator that uses Gauss-Radau spacings",
IAU Colloq. 83, 185) and Rein & Spiegel (2015, MNRAS 446, 1424), written from the
papers. Over a step of size ``h`` from ``(x0, v0)`` the acceleration is the
polynomial ``a(s) = a0 + b0 s + b1 s^2 + .. + b6 s^7`` of the fraction
``s in [0, 1]``; integrated twice it gives the position and the velocity at any
``s`` (the step's dense output). The coefficients ``b`` are found by iterating:
predict the state at the seven Gauss-Radau nodes ``H[1..7]``, evaluate the
forces there, update the Newton form ``g`` of the acceleration's interpolant by
divided differences and ``b`` from it, until the change of ``b6`` is at the
round-off level (``PC_TOLERANCE``). Velocities are predicted too, so
velocity-dependent forces need nothing else.

The next step follows the shortest of the particles' timescales from the
acceleration, jerk and snap at the step's end (Pham, Rein & Spiegel 2024, "A
new timestep criterion for N-body simulations", OJAp; :func:`timescale2`), or
``h (epsilon / b~6)^(1/7)`` with ``b~6 = max|b6| / max|a|`` (Rein & Spiegel,
section 3.5), or the longer of the two (:class:`RadauControl`); a step whose
next one would be smaller than a quarter of it is taken again with that size.
The end state is added with compensated (Kahan) summation, and the next step
starts from this step's ``b`` extrapolated to it (Everhart's predictor), so a
converged step usually costs two iterations.

Every rule on the state (the position and velocity at ``s``, a divided
difference, the update of ``b``, the compensated sum, the predictor) is a plain
function of one element's values: the numpy stepper calls them on whole arrays
(``B`` of shape ``(7, n, d)``: ``B[k]`` is one coefficient of every component),
and the compiled whole-system executor (:mod:`vecmech.kernels.radau`) calls the
same functions on one component at a time (``B`` a ``(7,)`` view). The sweeps
over the nodes are one function too (:func:`corrector`), made by each executor
with its own operations. The constants are arrays here, computed once from the
nodes in plain floating point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ValidationError
from .base import Dynamics, FloatArray, Integrator, StepResult

__all__ = ["IAS15", "RADAU_NODES", "RadauControl", "RadauDense", "RadauScheme", "corrector"]

#: The Gauss-Radau nodes on [0, 1] with the start included: 0 and the roots of
#: ``P_7 + P_8`` at ``2 s - 1`` over ``1 + (2 s - 1)`` (Everhart 1985, Table 1).
RADAU_NODES = (
    0.0,
    0.0562625605369221464656521910318,
    0.180240691736892364987579942780,
    0.352624717113169637373907769648,
    0.547153626330555383001448554766,
    0.734210177215410531523210605558,
    0.885320946839095768090359771030,
    0.977520613561287501891174488626,
)
#: The change of ``b6`` (over ``max|a|``) at which the corrector stops.
PC_TOLERANCE = 1e-16
#: The most corrector iterations of one step.
MAX_ITERATIONS = 12


def _newton_to_power() -> list[list[float]]:
    """``C[j][k]``: ``s (s - H1) .. (s - Hj) = Σ_k C[j][k] s^(k+1)``, j = 0 .. 6."""
    rows: list[list[float]] = []
    poly = [1.0]  # coefficients of s^1, s^2, ..
    for j in range(7):
        if j:
            hj = RADAU_NODES[j]
            poly = [
                (poly[k - 1] if k else 0.0) - hj * (poly[k] if k < len(poly) else 0.0)
                for k in range(len(poly) + 1)
            ]
        rows.append(poly + [0.0] * (7 - len(poly)))
    return rows


def _inverse_lower(c: list[list[float]]) -> list[list[float]]:
    """``D`` with ``g_j = Σ_k D[k][j] b_k`` where ``b_k = Σ_j C[j][k] g_j``: the
    inverse of the triangular ``C``, by substitution."""
    # b = M g with M[k][j] = C[j][k] (upper triangular, unit diagonal); g = M^-1 b
    M = [[c[j][k] for j in range(7)] for k in range(7)]
    inv = [[0.0] * 7 for _ in range(7)]
    for col in range(7):
        for row in range(col, -1, -1):
            acc = 1.0 if row == col else 0.0
            for j in range(row + 1, col + 1):
                acc -= M[row][j] * inv[j][col]
            inv[row][col] = acc / M[row][row]
    # g_j = Σ_k inv[j][k] b_k  ->  D[k][j] = inv[j][k]
    return [[inv[j][k] for j in range(7)] for k in range(7)]


def _radau_weights() -> list[float]:
    """The quadrature weights of the eight nodes on [0, 1] (exact to degree 14)."""
    n = 8

    def legendre(m: int, x: float) -> float:
        p0, p1 = 1.0, x
        for k in range(1, m):
            p0, p1 = p1, ((2 * k + 1) * x * p1 - k * p0) / (k + 1)
        return p1 if m else p0

    out = [1.0 / n**2]
    for h in RADAU_NODES[1:]:
        x = 2.0 * h - 1.0
        out.append((1.0 - x) / (2.0 * n**2 * legendre(n - 1, x) ** 2))
    return out


_C = _newton_to_power()
#: ``C[j, k]``: the Newton basis in powers of ``s`` (a change of ``g_j`` changes
#: ``b_k`` by ``C[j, k]`` times it).
C = np.array(_C)
#: ``D[k, j]``: ``g_j = Σ_k D[k, j] b_k``.
D = np.array(_inverse_lower(_C))
#: ``R[n, j] = 1 / (H[n] - H[j])`` for ``j < n``: the divided differences' factors.
R = np.array(
    [
        [1.0 / (hn - hj) if j < n else 0.0 for j, hj in enumerate(RADAU_NODES)]
        for n, hn in enumerate(RADAU_NODES)
    ]
)
#: The position's weights of ``b_k``: ``1 / ((k + 2)(k + 3))``; the velocity's: ``1 / (k + 2)``.
X_WEIGHTS = np.array([1.0 / ((k + 2) * (k + 3)) for k in range(7)])
V_WEIGHTS = np.array([1.0 / (k + 2) for k in range(7)])
#: ``BINOMIAL[m, j] = m choose j``, for the predictor.
BINOMIAL = np.array([[float(math.comb(m, j)) for j in range(8)] for m in range(8)])
#: The nodes as an array, and their quadrature weights (for the work of each force).
H = np.array(RADAU_NODES)
QUADRATURE = np.array(_radau_weights())


# -- the element-wise rules (numpy arrays or one component's floats) ----------------------
def displacement(v0: Any, a0: Any, B: Any, h: float, s: float) -> Any:
    """``x(s) - x0`` over a step of size ``h``: ``h s v0 + (h s)^2 (a0 / 2 + Σ_k
    b_k s^(k+1) / ((k+2)(k+3)))``, by Horner's rule from ``b6``."""
    acc = B[6] * X_WEIGHTS[6]
    for k in range(5, -1, -1):
        acc = B[k] * X_WEIGHTS[k] + s * acc
    hs = h * s
    return hs * (v0 + hs * (a0 * 0.5 + s * acc))


def velocity_change(a0: Any, B: Any, h: float, s: float) -> Any:
    """``v(s) - v0``: ``h s (a0 + Σ_k b_k s^(k+1) / (k+2))``."""
    acc = B[6] * V_WEIGHTS[6]
    for k in range(5, -1, -1):
        acc = B[k] * V_WEIGHTS[k] + s * acc
    return (h * s) * (a0 + s * acc)


def newton_coefficient(node: int, a: Any, a0: Any, G: Any) -> Any:
    """The divided difference ``g_(node-1)`` of the accelerations at nodes 0 .. node,
    from ``a`` at ``node``, ``a0`` at the start and ``G[0 .. node-2]``."""
    g = (a - a0) * R[node, 0]
    for j in range(1, node):
        g = (g - G[j - 1]) * R[node, j]
    return g


def update_b(node: int, dg: Any, B: Any) -> None:
    """``b_k += C[node-1, k] dg`` for ``k < node``: ``g_(node-1)`` changed by ``dg``."""
    for k in range(node):
        B[k] = B[k] + C[node - 1, k] * dg


def newton_from_b(B: Any, G: Any) -> None:
    """``G`` from ``B``: ``g_j = Σ_k D[k, j] b_k`` (summed from ``b6`` down)."""
    for j in range(7):
        acc = D[6, j] * B[6]
        for k in range(5, j - 1, -1):
            acc = acc + D[k, j] * B[k]
        G[j] = acc


def predict(B: Any, q: float, out: Any) -> None:
    """The next step's ``b`` from this step's (Everhart's predictor): the polynomial
    continued past ``s = 1`` and rescaled to a step ``q`` times as long,
    ``b'_j = q^(j+1) Σ_(k>=j) C(k+1, j+1) b_k``."""
    qp = q
    for j in range(7):
        acc = BINOMIAL[7, j + 1] * B[6]
        for k in range(5, j - 1, -1):
            acc = acc + BINOMIAL[k + 1, j + 1] * B[k]
        out[j] = qp * acc
        qp = qp * q


def corrector_done(change: float, previous: float) -> bool:
    """Whether the corrector stops after an iteration that changed ``b6`` by
    ``change`` (over ``max|a|``; ``previous`` the iteration before's): at the
    round-off level, or no longer shrinking (round-off noise)."""
    return change < PC_TOLERANCE or change >= previous


def corrector(at_node: Any, update: Any, sizes: Any) -> Any:
    """The one corrector of IAS15, over an executor's operations: the numpy
    stepper makes it with whole-array ones (below), the compiled whole-system
    executor compiles it with loops over the components
    (:mod:`vecmech.kernels.radau`).

    - ``at_node(model, node, t, h)``: the state at ``node`` (1 to 7) of the step
      of ``h`` from time ``t``, its forces and acceleration; True when the forces
      cannot be evaluated there (two bodies met);
    - ``update(model, node)``: the divided difference ``g`` of that node, its
      change, and ``b`` from it (:func:`newton_coefficient`, :func:`update_b`);
    - ``sizes(model)``: the largest change of the last node's ``g`` and the
      largest acceleration there, ``(max |Δg|, max |a|)``.

    ``sweeps(model, t, h)`` sweeps the nodes until :func:`corrector_done` (at
    most :data:`MAX_ITERATIONS` sweeps) and returns (evaluations, met).
    """

    def sweeps(model, t, h):  # type: ignore[no-untyped-def]
        evals, met = 0, False
        previous = math.inf
        for _ in range(MAX_ITERATIONS):
            for node in range(1, 8):
                met |= at_node(model, node, t, h)
                evals += 1
                update(model, node)
            dg, a = sizes(model)
            change = dg / max(a, 1e-300)
            if corrector_done(change, previous):
                break
            previous = change
        return evals, met

    return sweeps


def compensated_sum(x: Any, cs: Any, dx: Any) -> Any:
    """``x + dx`` for a value ``x`` whose compensation is ``cs`` (its lost low part
    is ``-cs``), without a new compensation: the state at a node."""
    return x + (dx - cs)


def compensated_add(x: Any, cs: Any, dx: Any) -> tuple[Any, Any]:
    """``x + dx`` with Kahan's compensation ``cs`` (the rounding error carried from
    the sums before); returns the sum and the new compensation."""
    y = dx - cs
    t = x + y
    return t, (t - x) - y


def scaled_error(b6: float, accel: float, epsilon: float, safety: float) -> float:
    """A step's scaled error from ``max|b6|`` and ``max|a|``: ``(b~6 / epsilon)
    safety^7``, at most 1 when the next step would be at least ``safety`` times
    this one."""
    if accel == 0.0 or b6 == 0.0:
        return 0.0
    return (b6 / accel) / epsilon * safety**7


def end_derivatives(a0: Any, B: Any) -> tuple[Any, Any, Any]:
    """The acceleration and its first two derivatives in the step's fraction at
    its end (``s = 1``): ``a0 + Σ_k b_k``, ``Σ_k (k+1) b_k``, ``Σ_k (k+1) k b_k``
    (each summed from ``b6`` down). Over the step's size ``h`` they are the
    acceleration, ``h`` times the jerk and ``h^2`` times the snap."""
    acc, jerk, snap = B[6], B[6] * 7.0, B[6] * 42.0
    for k in range(5, -1, -1):
        acc = acc + B[k]
        jerk = jerk + B[k] * float(k + 1)
        if k:
            snap = snap + B[k] * float((k + 1) * k)
    return a0 + acc, jerk, snap


def timescale2(y2: Any, y3: Any, y4: Any) -> Any:
    """Pham, Rein & Spiegel's (2024) dynamical timescale squared, ``2 y2 / (y3 +
    sqrt(y2 y4))``, from one particle's ``|a|^2``, ``|jerk|^2`` and ``|snap|^2``
    (here in the step's fraction, so the timescale is in units of the step). For
    a circular orbit it is ``1 / omega^2``; for any two-body orbit it follows the
    period and the pericentre's passage. Zero, infinite or NaN where a particle
    has no timescale (no acceleration, or none that changes)."""
    return 2.0 * y2 / (y3 + np.sqrt(y2 * y4))


def timescale_error(tau2: float, epsilon: float, safety: float) -> float:
    """A step's scaled error by Pham, Rein & Spiegel's rule from the shortest
    timescale ``tau2`` (squared, in units of the step; ``inf``: none): the
    step that suits it is ``(7! epsilon)^(1/7) tau`` (an error of ``epsilon`` in
    the seventh Taylor term of the acceleration over ``tau``), and the scaled
    error is ``(safety h / that step)^7``, so that :func:`next_step` gives that
    step and a step more than ``1 / safety`` times it is taken again."""
    if not tau2 < math.inf:
        return 0.0
    return safety**7 / (5040.0 * epsilon) / (tau2 * tau2 * tau2 * math.sqrt(tau2))


def next_step(h: float, error: float, safety: float, max_growth: float) -> float:
    """The step to try after a step of size ``h`` with scaled error ``error``:
    ``h (epsilon / b~6)^(1/7)``, at most ``max_growth h``."""
    if error == 0.0:
        return h * max_growth
    return float(h * min(max_growth, safety * error ** (-1.0 / 7.0)))


#: The step-size rules, by name, and their codes in the compiled kernel.
RULES = {"global": 0, "prs23": 1, "either": 2}


@dataclass(frozen=True)
class RadauControl:
    """IAS15's step-size rule (:class:`IAS15` chooses it; its ``"auto"`` is one of
    these). ``"prs23"`` (Pham, Rein & Spiegel 2024): the next step is ``(7!
    epsilon)^(1/7)`` times the shortest of the particles' timescales
    :func:`timescale2` at the step's end (:func:`timescale_error`). ``"global"``
    (Rein & Spiegel 2015): ``h_new = h (epsilon / b~6)^(1/7)``
    (:func:`scaled_error`). ``"either"``: a step is accepted when either rule
    accepts it, and the next is the longer of the two rules' steps (each rule
    fails by making steps too short: the timescale where an acceleration
    passes through zero, ``b6`` where round-off swamps it). Always the next
    step is at most ``max_growth`` times ``h``, and a step whose ``h_new`` is
    below ``safety h`` is rejected."""

    epsilon: float = 1e-9
    safety: float = 0.25
    max_growth: float = 4.0
    rule: str = "prs23"

    def error(self, a0: FloatArray, B: FloatArray, a: FloatArray) -> float:
        """The scaled error of a step (accepted when at most 1) from its start's
        acceleration ``a0 (n, d)``, its ``B (7, n, d)`` and the acceleration ``a``
        at its last node."""
        glob = math.inf
        if self.rule != "prs23":
            glob = scaled_error(_amax(B[6]), _amax(a), self.epsilon, self.safety)
            if self.rule == "global":
                return glob
        acc, jerk, snap = end_derivatives(a0, B)
        with np.errstate(divide="ignore", invalid="ignore"):
            tau2 = timescale2(
                (acc * acc).sum(axis=-1), (jerk * jerk).sum(axis=-1), (snap * snap).sum(axis=-1)
            )
        tau2 = tau2[tau2 > 0.0]
        shortest = float(tau2.min()) if tau2.size else math.inf
        return min(timescale_error(shortest, self.epsilon, self.safety), glob)

    def next_step(self, h: float, error: float) -> float:
        """The step to try after a step of size ``h`` with scaled error ``error``."""
        return next_step(h, error, self.safety, self.max_growth)

    def as_array(self) -> FloatArray:
        """The rule as the compiled kernel reads it: epsilon, safety, the most
        growth, the rule's code (:data:`RULES`)."""
        return np.array([self.epsilon, self.safety, self.max_growth, float(RULES[self.rule])])


@dataclass(frozen=True)
class RadauScheme:
    """The method's data: the nodes, its control and the corrector's bounds."""

    nodes: tuple[float, ...]
    control: RadauControl
    pc_tolerance: float = PC_TOLERANCE
    max_iterations: int = MAX_ITERATIONS


@dataclass(frozen=True)
class RadauDense:
    """A step's dense output: the position at any fraction ``s`` from the start
    state ``x, v (n, d)`` (``x``'s compensation ``cs``), ``a0`` and the step's
    converged ``B (7, n, d)``."""

    x: FloatArray
    cs: FloatArray
    v: FloatArray
    a0: FloatArray
    B: FloatArray
    h: float

    def position(self, s: float) -> FloatArray:
        out: FloatArray = compensated_sum(
            self.x, self.cs, displacement(self.v, self.a0, self.B, self.h, s)
        )
        return out


def _amax(a: FloatArray) -> float:
    return float(np.max(np.abs(a))) if a.size else 0.0


class IAS15(Integrator):
    """IAS15 (Rein & Spiegel 2015): 15th order, adaptive, the error per step kept
    near machine precision by ``epsilon``; see the module's docstring.

    The method carries state between steps (``StepResult.carry``, a flat array:
    the last step's size, its ``b (7, n, d)`` and the compensations of ``x`` and
    ``v``), which the driver hands back to the next step, keeps in checkpoints
    and drops when a contact, an event or a held particle changes the state
    between steps. Its steps have a dense output (``StepResult.dense``).

    Parameters
    ----------
    epsilon : float
        The step-size parameter (dimensionless, positive); 1e-9 by default.
    rule : {"auto", "either", "prs23", "global"}
        The step-size rule (:class:`RadauControl`): the particles' shortest
        timescale (Pham, Rein & Spiegel 2024), the last coefficient ``b6``
        against the acceleration (Rein & Spiegel 2015), or the longer step of
        the two. ``"auto"`` (the default) is ``"either"`` for gravity alone and
        ``"global"`` otherwise (:meth:`for_forces`, which a run applies). Alone,
        the timescale rule stalls where an acceleration passes through zero (a
        test particle through the centre of a binary, a spring at every swing);
        ``"either"`` takes the 2015 rule's step there. On a spring the timescale
        rule's steps are also less accurate (3e-12 against 6e-15 over three
        swings, measured), so other forces keep the 2015 rule.
    """

    name = "ias15"
    order = 15
    adaptive = True

    def __init__(self, epsilon: float = 1e-9, rule: str = "auto") -> None:
        if not (np.isfinite(epsilon) and epsilon > 0):
            raise ValidationError("epsilon", f"must be a positive finite number, got {epsilon}")
        if rule != "auto" and rule not in RULES:
            raise ValidationError(
                "rule", f"must be one of {['auto', *sorted(RULES)]}, got {rule!r}"
            )
        self.rule = rule
        self.control = RadauControl(
            epsilon=float(epsilon), rule="global" if rule == "auto" else rule
        )

    def for_forces(self, gravity_only: bool) -> IAS15:
        """This method with its ``"auto"`` rule made definite for a run whose
        forces are all gravitational (``gravity_only``) or not; itself when its
        rule is definite already."""
        if self.rule != "auto":
            return self
        return IAS15(self.control.epsilon, "either" if gravity_only else "global")

    @property
    def collapse_hint(self) -> str:
        if self.control.rule != "prs23":
            return ""
        return (
            "; the timescale rule (rule='prs23') shrinks the steps where an "
            "acceleration passes through zero: try rule='either'"
        )

    @property
    def scheme(self) -> RadauScheme:
        return RadauScheme(RADAU_NODES, self.control)

    def evaluations(self, velocity_dependent: bool) -> int:
        # seven a corrector sweep, about three sweeps a step (measured), and the end's
        return 22

    def next_step(self, h: float, error: float) -> float:
        """The step size to try after a step of size ``h`` with scaled error ``error``."""
        return self.control.next_step(h, error)

    def step(
        self,
        dyn: Dynamics,
        t: float,
        x: FloatArray,
        v: FloatArray,
        h: float,
        F0: FloatArray,
        carry: FloatArray | None = None,
    ) -> StepResult:
        n, d = x.shape
        a0 = dyn.accel(F0)
        B = np.zeros((7, n, d))
        csx, csv = np.zeros((n, d)), np.zeros((n, d))
        if carry is not None and carry.size == 1 + 9 * n * d:
            h_prev, B_prev, csx, csv = _unpack(carry, n, d)
            predict(B_prev, h / h_prev, B)
        forces: list[FloatArray] = [F0] * 8
        velocities: list[FloatArray] = [v] * 8
        a = _correct(dyn, t, h, (x, csx, v, csv, a0), B, forces, velocities)
        error = self.control.error(a0, B, a)
        dense = RadauDense(x, csx, v, a0, B, h)
        x1, csx = compensated_add(x, csx, displacement(v, a0, B, h, 1.0))
        v1, csv = compensated_add(v, csv, velocity_change(a0, B, h, 1.0))
        work = h * sum(
            (w * dyn.power(F, vn) for w, F, vn in zip(QUADRATURE, forces, velocities, strict=True)),
            start=np.zeros((F0.shape[0], n)),
        )
        carry_out = np.concatenate(([h], B.ravel(), csx.ravel(), csv.ravel()))
        return StepResult(x1, v1, error=error, work=work, carry=carry_out, dense=dense)

    def __repr__(self) -> str:
        return f"IAS15(epsilon={self.control.epsilon:g}, rule={self.rule!r})"


class _NumpyModel:
    """The numpy stepper's corrector state: the start ``x, cs_x, v, cs_v, a0``,
    ``B`` and its Newton form ``G``, the last node's acceleration ``a`` and change
    ``dg``, and the last sweep's forces and velocities at the nodes."""

    def __init__(
        self,
        dyn: Dynamics,
        start: tuple[FloatArray, ...],
        B: FloatArray,
        forces: list[FloatArray],
        velocities: list[FloatArray],
    ) -> None:
        self.dyn, self.start, self.B = dyn, start, B
        self.G = np.empty_like(B)
        newton_from_b(B, self.G)
        self.a = self.dg = start[4]
        self.forces, self.velocities = forces, velocities


def _at_node(model: _NumpyModel, node: int, t: float, h: float) -> bool:
    x, csx, v, csv, a0 = model.start
    s = RADAU_NODES[node]
    xs = compensated_sum(x, csx, displacement(v, a0, model.B, h, s))
    vs = compensated_sum(v, csv, velocity_change(a0, model.B, h, s))
    F = model.dyn.per_force(t + s * h, xs, vs)
    model.forces[node], model.velocities[node] = F, vs
    model.a = model.dyn.accel(F)
    return False


def _update(model: _NumpyModel, node: int) -> None:
    g = newton_coefficient(node, model.a, model.start[4], model.G)
    model.dg = g - model.G[node - 1]
    model.G[node - 1] = g
    update_b(node, model.dg, model.B)


def _sizes(model: _NumpyModel) -> tuple[float, float]:
    return _amax(model.dg), _amax(model.a)


_numpy_sweeps = corrector(_at_node, _update, _sizes)


def _correct(
    dyn: Dynamics,
    t: float,
    h: float,
    start: tuple[FloatArray, ...],
    B: FloatArray,
    forces: list[FloatArray],
    velocities: list[FloatArray],
) -> FloatArray:
    """The corrector (:func:`corrector` on whole arrays), ``B (7, n, d)`` updated
    in place. ``start``: ``x, cs_x, v, cs_v, a0``; the last sweep's forces and
    velocities at the nodes go to ``forces`` and ``velocities`` (index 1 to 7).
    Returns the acceleration at the last node."""
    model = _NumpyModel(dyn, start, B, forces, velocities)
    _numpy_sweeps(model, t, h)
    return model.a


def _unpack(carry: FloatArray, n: int, d: int) -> tuple[float, FloatArray, FloatArray, FloatArray]:
    """The carry's parts: the last step's size, its ``b (7, n, d)``, and the
    compensations of ``x`` and ``v`` ``(n, d)``."""
    m = n * d
    B = carry[1 : 1 + 7 * m].reshape(7, n, d)
    csx = carry[1 + 7 * m : 1 + 8 * m].reshape(n, d).copy()
    csv = carry[1 + 8 * m :].reshape(n, d).copy()
    return float(carry[0]), B, csx, csv
