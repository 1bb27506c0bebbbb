"""Constraints: particles held to a rod's length or a pulley's string, and the
projections that hold them, written once for every kind.

Each constraint is one equation ``g(x) = 0`` on one or two particles, in metres:

- :class:`Rod`: ``g = |r| - L``, ``r`` the particle's position less its anchor's
  (or the first particle's less the second's); a massless rigid link: a
  pendulum, a dumbbell, a chain.
- :class:`Pulley`: ``g = |x_a - p| + |x_b - p| - L``; two particles joined by
  an ideal string over a fixed point ``p`` (an Atwood machine), held taut.
- :class:`Surface`: ``g = ∓d(x)``, ``d`` the signed distance to a shape of
  :mod:`vecmech.shapes` (a plane, a sphere, a cylinder); a bead on a wire, or a
  particle resting on a dome until it leaves it.

A kind gives its ``g``, its gradient ``G_p = ∂g/∂x_p`` on each of its particles
and its curvature ``q = Σ v_pᵀ (∂²g/∂x_p∂x_p') v_p'``; everything else is the
one machinery below. The constraint's force on particle ``p`` is ``-λ G_p``:
for every kind ``|G_p| = 1`` on the first particle, so ``λ`` is the tension (N),
positive when the rod or string pulls, or the normal force, positive when the
surface pushes.

The splitting methods hold constraints by SHAKE and RATTLE (Ryckaert, Ciccotti
& Berendsen 1977; Andersen 1983); a composition of velocity-Verlet steps stays
one, so Forest-Ruth keeps its order:

- after each drift ``x1 = x0 + c h v``, the positions are moved back onto every
  constraint along its gradient at the drift's start, ``x1 += μ w G(x0)`` with
  ``w = 1/m`` (all the ``μ`` together by Newton's method on the whole system,
  whose matrix is sparse above 64 constraints), and the velocities take the same
  change over ``c h``;
- at the end of the step, the velocities lose what moves along the gradients
  (``ġ = Σ G_p · v_p = 0``), by the impulses that solve the constraints' linear
  system ``A ν = ġ``, ``A_kj = Σ_p w_p G_kp · G_jp``, at once.

The multipliers at a state are exact, from the state and the other forces: the
``λ`` that keeps ``g'' = 0``, the solution of ``A λ = Σ_p G_p · w_p F_p + q``
(:meth:`ConstraintSet.tensions`). Each constraint's force is a row of the
per-force arrays after the forces' (:class:`~vecmech.integrators.Dynamics`), so
the kicks, the work ledger and the records take it as they take any force. Its
work, the trapezoid of its power, is zero to rounding: the force is along ``G``
and the velocities across it at every state the method visits.
"""

from __future__ import annotations

import copy
import math
import warnings
from collections.abc import Sequence
from typing import Any, ClassVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import SimulationError, ValidationError
from .shapes import Shape
from .system import System, check_positive, check_restitution, check_vector, link_ends

__all__ = [
    "HOLD_TOLERANCE",
    "Constraint",
    "ConstraintSet",
    "Pulley",
    "Rod",
    "String",
    "Surface",
    "bound_constraints",
]

FloatArray = NDArray[np.float64]

#: SHAKE holds a constraint when ``|g| <= HOLD_TOLERANCE · s``, ``s`` its length or
#: its particles' distance from the origin, the larger (:meth:`Constraint.scale_at`).
HOLD_TOLERANCE = 1e-14
#: Newton iterations of SHAKE, at most, before a step whose constraints cannot all hold fails.
NEWTON_STEPS = 20
#: Constraints coupled in a dense matrix, at most (more: a sparse one, solved by SuperLU).
DENSE_COUPLING = 64


class Constraint:
    """A scalar constraint ``g(x) = 0`` of one or two particles (see the module).

    Subclasses set ``kind`` and give :meth:`level`, :meth:`gradient` and
    :meth:`curvature` for their particles ``i`` and ``j`` (``j = -1`` for one)."""

    kind: ClassVar[str] = ""
    #: Whether it only pulls (a string) or pushes (a surface the particle rests
    #: on): it lets go where its multiplier would turn negative, and holds again
    #: where ``g`` comes back to zero.
    unilateral: bool = False
    #: The events' words for letting go and holding again.
    transitions: ClassVar[tuple[str, str]] = ("slack", "taut")
    #: What its multiplier is called (the summary's and the figures' word).
    force_word: ClassVar[str] = "tension"
    #: Friction's coefficients: none but on a rough surface.
    mu_s: float = 0.0
    mu_k: float = 0.0
    #: The rate ``ġ`` a string, pulley or unilateral surface keeps when it comes
    #: taut (lands), reversed: 0 (the default) takes all of it (a perfectly
    #: inelastic jerk), 1 none.
    restitution: float = 0.0

    @property
    def rough(self) -> bool:
        """Whether it has friction (a rough :class:`Surface`)."""
        return False

    def __init__(self, ends: list[str], length: float | None, name: str | None) -> None:
        self.ends = ends
        self.name = self.kind if name is None else str(name)
        self.length = None if length is None else check_positive(length, "length")
        self.i, self.j = 0, -1
        self.L = math.nan

    def bind(self, system: System, at: str) -> None:
        """Resolve the particles' names, and the length (given, or the start's)."""
        if len(self.ends) == 2:
            idx = system.indices(self.ends, f"{at}.between")
        else:
            try:
                idx = system.indices(self.ends, at)
            except ValidationError as exc:
                raise ValidationError(f"{at}.particle", exc.reason) from None
        self.i, self.j = int(idx[0]), int(idx[1]) if len(idx) == 2 else -1
        self._bind_points(system.d, at)
        self._bind_length(system.x, at)

    def _bind_length(self, x: FloatArray, at: str) -> None:
        """The length held (given, or the start's ``x (n, d)``), checked against the start."""
        start = self.span(x)
        self.L = start if self.length is None else self.length
        if not self.L > 0:
            raise ValidationError(f"{at}.length", f"the {self.kind}'s ends start at one point: "
                                  "give it a length")  # fmt: skip
        slack = self.unilateral and start < self.L
        if abs(start - self.L) > 1e-9 * self.L and not slack:
            raise ValidationError(
                f"{at}.length",
                f"the {self.kind}'s ends start {start:.9g} m apart, "
                f"{'beyond' if self.unilateral else 'not at'} its length {self.L:.9g} m: "
                "place them at that distance" + (" or nearer" if self.unilateral else ""),
            )

    def moving(self, rate: float) -> str:
        """The error for ends that start moving along the gradient at ``rate`` (m/s)."""
        return (f"the ends of {self.kind} {self.name!r} start moving along it at {rate:.3g} "
                "m/s: they may only move so that its length stays")  # fmt: skip

    def _bind_points(self, d: int, at: str) -> None:
        """Check the fixed points (an anchor, a pulley's point) in ``d`` dimensions."""

    def scale_at(self, x: FloatArray) -> float:
        """The length its level's rounding is measured against at ``x`` (m): its
        length, or its particles' distance from the origin where that is more
        (the rounding of their coordinates)."""
        ends = x[self.i].tolist() + (x[self.j].tolist() if self.j >= 0 else [])
        return max(self.L, *map(abs, ends))  # (Python floats: a step calls it often)

    def span(self, x: FloatArray) -> float:
        """The length the constraint holds at ``L``, measured at ``x`` (m)."""
        raise NotImplementedError

    def level(self, x: FloatArray) -> float:
        """``g(x)`` (m): zero where the constraint holds."""
        return self.span(x) - self.L

    def gradient(self, x: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """``∂g/∂x_i`` and ``∂g/∂x_j`` (None for one particle), shape ``(d,)`` each."""
        raise NotImplementedError

    def curvature(self, x: FloatArray, v: FloatArray) -> float:
        """``Σ v_pᵀ (∂²g / ∂x_p ∂x_p') v_p'`` (1/s² · m): what ``g''`` has beside
        the accelerations."""
        raise NotImplementedError


def _unit(r: FloatArray) -> tuple[FloatArray, float]:
    """``r / |r|`` and ``|r|``; a zero ``r`` (no direction) fails the run."""
    size = math.sqrt(float(r @ r))
    if size == 0.0:
        raise _failed("a constraint's ends met at one point, where it has no direction")
    return r / size, size


def _across(r_hat: FloatArray, size: float, u: FloatArray) -> float:
    """``(|u|² - (r̂ · u)²) / |r|``: the curvature of ``|r|`` at relative velocity ``u``."""
    along = float(r_hat @ u)
    return (float(u @ u) - along * along) / size


class Rod(Constraint):
    """A rigid massless link: ``particle`` at distance ``length`` from ``anchor``,
    or the two particles ``between`` at that distance from each other.

    Parameters
    ----------
    particle : str, optional
        With ``anchor``: the particle held.
    anchor : array_like, shape (d,), optional
        The fixed end (m).
    between : sequence of two str, optional
        Instead of ``particle`` and ``anchor``: the two ends.
    length : float, optional
        The distance held (m); default: the ends' distance at the start.
    name : str, optional
        Its name in the work ledger and the tensions; default ``"rod"``.
    """

    kind = "rod"

    def __init__(
        self,
        particle: str | None = None,
        anchor: ArrayLike | None = None,
        *,
        between: Sequence[str] | None = None,
        length: float | None = None,
        name: str | None = None,
    ) -> None:
        super().__init__(link_ends(between, particle, anchor, "rod"), length, name)
        self.anchor = anchor
        self._anchor = np.zeros(0)

    def _bind_points(self, d: int, at: str) -> None:
        if self.j < 0:
            self._anchor = check_vector(cast(ArrayLike, self.anchor), d, f"{at}.anchor")

    def _r(self, x: FloatArray) -> FloatArray:
        return np.asarray(x[self.i] - (x[self.j] if self.j >= 0 else self._anchor))

    def span(self, x: FloatArray) -> float:
        r = self._r(x)
        return math.sqrt(float(r @ r))

    def gradient(self, x: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        r_hat, _ = _unit(self._r(x))
        return r_hat, (-r_hat if self.j >= 0 else None)

    def curvature(self, x: FloatArray, v: FloatArray) -> float:
        r_hat, size = _unit(self._r(x))
        u = v[self.i] - (v[self.j] if self.j >= 0 else 0.0)
        return _across(r_hat, size, u)

    def __repr__(self) -> str:
        ends = " - ".join(self.ends) if len(self.ends) == 2 else f"{self.ends[0]} - anchor"
        return f"Rod({self.name!r}: {ends}, length={self.length})"


class String(Rod):
    """A massless inextensible string: a :class:`Rod` that only pulls. It holds
    ``|r| <= length``: it goes slack when its tension would turn negative, and when
    it comes taut again the jerk takes the ends' relative velocity along it, or,
    with ``restitution`` ``e > 0``, reverses ``e`` of it, so that the ends rebound
    and the string is slack again (the kinetic energy the jerk takes is the
    string's work). A rebound too short to matter (its flight under the other
    forces below ``1e-6`` of a step) is taken as inelastic, so that the bounces of
    ``e < 1`` end. The other parameters are a rod's; a string may start slack (its
    ends nearer than ``length``). Each transition is an event under its name,
    ``direction`` ``"slack"`` or ``"taut"``."""

    kind = "string"
    unilateral = True

    def __init__(
        self,
        particle: str | None = None,
        anchor: ArrayLike | None = None,
        *,
        between: Sequence[str] | None = None,
        length: float | None = None,
        restitution: float = 0.0,
        name: str | None = None,
    ) -> None:
        super().__init__(particle, anchor, between=between, length=length, name=name)
        self.restitution = check_restitution(restitution, "restitution")


class Pulley(Constraint):
    """Two particles ``between`` joined by an ideal string of ``length`` over the
    fixed point ``point``: ``|x_a - p| + |x_b - p| <= length``, taut while its
    tension is positive and slack otherwise, as a :class:`String` (an Atwood
    machine). The tension is the string's, the same on both sides.

    Parameters
    ----------
    between : sequence of two str
    point : array_like, shape (d,)
        The pulley (m).
    length : float, optional
        The string's length (m); default: the two distances' sum at the start.
    restitution : float
        As a :class:`String`'s: 0 (default) for a perfectly inelastic jerk.
    name : str, optional
        Default ``"pulley"``.
    """

    kind = "pulley"
    unilateral = True

    def __init__(
        self,
        between: Sequence[str],
        point: ArrayLike,
        *,
        length: float | None = None,
        restitution: float = 0.0,
        name: str | None = None,
    ) -> None:
        if point is None:
            raise ValidationError("point", "a pulley needs its `point`")
        super().__init__(link_ends(between, None, None, "pulley"), length, name)
        self.restitution = check_restitution(restitution, "restitution")
        self.point = point
        self._point = np.zeros(0)

    def _bind_points(self, d: int, at: str) -> None:
        self._point = check_vector(self.point, d, f"{at}.point")

    def span(self, x: FloatArray) -> float:
        a, b = x[self.i] - self._point, x[self.j] - self._point
        return math.sqrt(float(a @ a)) + math.sqrt(float(b @ b))

    def gradient(self, x: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        return _unit(x[self.i] - self._point)[0], _unit(x[self.j] - self._point)[0]

    def curvature(self, x: FloatArray, v: FloatArray) -> float:
        a_hat, a = _unit(x[self.i] - self._point)
        b_hat, b = _unit(x[self.j] - self._point)
        return _across(a_hat, a, v[self.i]) + _across(b_hat, b, v[self.j])


class Surface(Constraint):
    """A particle held on a surface: a :class:`~vecmech.shapes.Plane`,
    :class:`~vecmech.shapes.Sphere` or :class:`~vecmech.shapes.Cylinder`.

    ``g = -s d(x)``, ``d`` the shape's signed distance and ``s`` +1 for
    ``side="outside"`` (the side the normal points to), -1 for ``"inside"``; the
    multiplier is the normal force (N), positive when the surface pushes the
    particle to its side. A bilateral surface holds the particle on it (a bead on a
    wire); a ``unilateral`` one holds it only while it presses on it: the particle
    leaves where the normal force would turn negative (event ``"leave"``) and lands
    again where it comes back to the surface (event ``"land"``). A landing takes
    the normal velocity (perfectly inelastic), or with ``restitution`` ``e > 0``
    reverses ``e`` of it: the particle bounces and is off the surface again at once
    (no ``"leave"`` event), until its bounces of ``e < 1`` become shorter than a
    millionth of a step, where it lands for good (the walls' rule).

    Parameters
    ----------
    particle : str
    shape : Shape
    side : {"outside", "inside"}
    unilateral : bool
        Default False (held on it both ways).
    name : str, optional
        Default ``"surface"``.
    restitution : float, optional
        A unilateral surface's landings: the ratio of the normal speed after and
        before, in [0, 1] (default 0).
    mu_s, mu_k : float, optional
        Coulomb friction: the static and the kinetic coefficient (``0 <= mu_k <=
        mu_s``; ``mu_k`` defaults to ``mu_s``, both to 0, frictionless). A rough
        surface's friction is a force of its own, ``"<name> friction"``: while
        the particle slides, ``mu_k |N|`` against its sliding velocity; while it
        is at rest, whatever holds it there (it stays put, to the bit) as long as
        that is at most ``mu_s |N|``. It stops where its sliding speed reaches
        zero (event ``"stop"``) and then sticks or slides on, by the static test;
        a particle at rest starts to slide where the static limit is passed (event
        ``"slip"``). A landing's (or a bounce's) tangential impulse is at most
        ``mu_k`` times its normal impulse and never reverses the sliding (point
        masses have no spin).
    """

    kind = "surface"
    transitions = ("leave", "land")
    force_word = "normal force"

    def __init__(
        self,
        particle: str,
        shape: Shape,
        *,
        side: str = "outside",
        unilateral: bool = False,
        name: str | None = None,
        mu_s: float = 0.0,
        mu_k: float | None = None,
        restitution: float = 0.0,
    ) -> None:
        if particle is None:
            raise ValidationError("particle", "a surface holds one `particle`")
        if not isinstance(shape, Shape):
            raise ValidationError(
                "shape", f"must be a Plane, Sphere or Cylinder, got {type(shape).__name__}"
            )
        if side not in ("outside", "inside"):
            raise ValidationError("side", f"must be 'outside' or 'inside', got {side!r}")
        if not isinstance(unilateral, bool):
            raise ValidationError("unilateral", f"must be true or false, got {unilateral!r}")
        super().__init__([str(particle)], None, name)
        self.shape, self.side, self.unilateral = shape, side, unilateral
        self._s = 1.0 if side == "outside" else -1.0
        self.mu_s = check_positive(mu_s, "mu_s", allow_zero=True)
        self.mu_k = self.mu_s if mu_k is None else check_positive(mu_k, "mu_k", allow_zero=True)
        if self.mu_k > self.mu_s:
            raise ValidationError(
                "mu_k", f"must be at most mu_s ({self.mu_s:g}): kinetic friction is not "
                f"above static, got {self.mu_k:g}"
            )  # fmt: skip
        self.restitution = check_restitution(restitution, "restitution")
        if self.restitution > 0.0 and not unilateral:
            raise ValidationError(
                "restitution", "goes with a unilateral surface (one the particle can leave)"
            )

    @property
    def rough(self) -> bool:
        """Whether it has friction."""
        return self.mu_s > 0.0

    def _bind_points(self, d: int, at: str) -> None:
        self.shape.bind(d, f"{at}.shape")

    def _bind_length(self, x: FloatArray, at: str) -> None:
        self.L = self.shape.scale(x[self.i])
        g = self.level(x)
        if abs(g) > 1e-9 * self.L and not (self.unilateral and g < 0):
            where = "inside" if self._s * g > 0 else "outside"
            raise ValidationError(
                f"{at}.particle",
                f"{self.ends[0]!r} starts {abs(g):.9g} m {where} the {self.shape.kind} "
                + ("" if self.unilateral else "it is held on ")
                + f"({self.side} it): place it on it"
                + (f" or {self.side} it" if self.unilateral else ""),
            )

    def level(self, x: FloatArray) -> float:
        return -self._s * self.shape.distance(x[self.i])

    def gradient(self, x: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        return -self._s * self.shape.normal(x[self.i]), None

    def curvature(self, x: FloatArray, v: FloatArray) -> float:
        return -self._s * self.shape.bending(x[self.i], v[self.i])

    def moving(self, rate: float) -> str:
        return (f"{self.ends[0]!r} starts moving across {self.kind} {self.name!r} at "
                f"{rate:.3g} m/s: it may only move along it")  # fmt: skip

    def __repr__(self) -> str:
        how = "unilateral" if self.unilateral else "bilateral"
        return f"Surface({self.name!r}: {self.ends[0]} {self.side} {self.shape!r}, {how})"


class ConstraintSet:
    """Every constraint of a problem, bound to its system: the projections and
    the multipliers of :mod:`vecmech.constraints`.

    Attributes
    ----------
    items : list of Constraint, length c
    names : list of str, length c
    active : ndarray of bool, shape (c,)
        Which hold now (a slack string does not): one run's, see :meth:`for_run`.
    rough : list of int
        The constraints with friction (rough surfaces), in order.
    friction_names : list of str
        Their friction forces' names, ``"<name> friction"``.
    stuck : ndarray of bool, shape (c,)
        Which rough surfaces hold their particle at rest by static friction.
    """

    def __init__(self, items: Sequence[Constraint], system: System, field: str) -> None:
        self.items = list(items)
        self.names = [c.name for c in self.items]
        for k, c in enumerate(self.items):
            c.bind(system, f"{field}[{k}]")
        self._w = 1.0 / system.m
        self.active = np.array([abs(c.level(system.x)) <= 1e-9 * c.L for c in self.items])
        self.rough = [k for k, c in enumerate(self.items) if c.rough]
        self.friction_names = [f"{self.items[k].name} friction" for k in self.rough]
        self.stuck = np.zeros(len(self.items), dtype=bool)
        self.heading: dict[int, FloatArray] = {}
        self._check_start(system, field)
        self._check_independent(system, field)
        self._check_rough(field)

    def for_run(self) -> ConstraintSet:
        """A copy whose :attr:`active` and :attr:`stuck` are a run's own (a problem
        may run again)."""
        out = copy.copy(self)
        out.active, out.stuck, out.heading = self.active.copy(), self.stuck.copy(), {}
        return out

    @property
    def rows(self) -> int:
        """The rows of the per-force arrays they add: each one's force, then each
        rough one's friction."""
        return len(self.items) + len(self.rough)

    def _check_independent(self, system: System, field: str) -> None:
        """No constraint may hold a motion the ones before it hold already (their
        coupling would be singular): the first that does is named. Checked at the
        start for up to :data:`DENSE_COUPLING` constraints."""
        live = self._live()
        if not 1 < len(live) <= DENSE_COUPLING:
            return
        G = [c.gradient(system.x) for _, c in live]
        A = _coupling([c for _, c in live], self._w, G)
        for n in range(2, len(live) + 1):
            if np.linalg.matrix_rank(A[:n, :n]) < n:
                k = live[n - 1][0]
                raise ValidationError(f"{field}[{k}]", f"{self.items[k].kind} "
                                      f"{self.items[k].name!r} holds a motion the constraints "
                                      "before it hold already: remove it")  # fmt: skip

    def _check_rough(self, field: str) -> None:
        """A rough surface's particle may be held by nothing else (its friction
        would change the other constraints' forces)."""
        for k in self.rough:
            i = self.items[k].i
            for other, c in enumerate(self.items):
                if other != k and i in self._ends(c):
                    raise ValidationError(
                        f"{field}[{k}].mu_s",
                        f"{self.items[k].ends[0]!r} is also held by {c.kind} {c.name!r}: "
                        "friction goes with a particle held by its surface alone, for now",
                    )

    @property
    def unilateral(self) -> bool:
        """Whether any of them can go slack."""
        return any(c.unilateral for c in self.items)

    def _live(self) -> list[tuple[int, Constraint]]:
        return [(k, c) for k, c in enumerate(self.items) if self.active[k]]

    def __len__(self) -> int:
        return len(self.items)

    def _check_start(self, system: System, field: str) -> None:
        """The particles may not start moving along a constraint's gradient."""
        for k, c in self._live():
            rate = self.rate(c, system.x, system.v)
            speed = math.sqrt(float(np.sum(system.v[self._ends(c)] ** 2)))
            if abs(rate) > 1e-9 * max(speed, 1e-300):
                raise ValidationError(f"{field}[{k}]", c.moving(abs(rate)))

    @staticmethod
    def _ends(c: Constraint) -> list[int]:
        return [c.i] if c.j < 0 else [c.i, c.j]

    def rate(self, c: Constraint, x: FloatArray, v: FloatArray) -> float:
        """``ġ = Σ G_p · v_p`` (m/s) of ``c`` at ``x, v (n, d)``."""
        gi, gj = c.gradient(x)
        return float(gi @ v[c.i]) + (float(gj @ v[c.j]) if gj is not None else 0.0)

    def pull(self, c: Constraint, x: FloatArray, v: FloatArray, a: FloatArray) -> float:
        """``g''`` (m/s²) of ``c`` at ``x, v (n, d)`` under the accelerations
        ``a (n, d)`` alone (no multiplier of its own): positive draws it taut."""
        gi, gj = c.gradient(x)
        along = float(gi @ a[c.i]) + (float(gj @ a[c.j]) if gj is not None else 0.0)
        return along + c.curvature(x, v)

    # -- the projections -------------------------------------------------------------
    def shake(
        self, x0: FloatArray, x1: FloatArray, v: FloatArray, h: float
    ) -> tuple[FloatArray, FloatArray]:
        """Move the drift's end ``x1 (n, d)`` (from ``x0``, over ``h`` seconds) back
        onto every constraint along its gradient at ``x0``, and the velocities
        ``v`` by the same change over ``h``; returns the new ``x1`` and ``v``.

        The multipliers ``μ (c,)`` with ``g(x1 + Σ μ_m w G0_m) = 0`` for every
        constraint are found together by Newton's method, each iteration solving
        ``J Δμ = -g`` with ``J_km = Σ_p w_p G1_kp · G0_mp`` (Barth, Kuczera,
        Leimkuhler & Skeel 1995: a chain, whose gradients start nearly parallel,
        converges in a few iterations where sweeping one constraint at a time takes
        thousands)."""
        x1, v = x1.copy(), v.copy()
        live = [c for _, c in self._live()]
        if not live:
            return x1, v
        start = [c.gradient(x0) for c in live]
        worst = math.inf
        for _ in range(NEWTON_STEPS):
            g = np.array([c.level(x1) for c in live])
            worst = max(abs(gk) / c.scale_at(x1) for gk, c in zip(g, live, strict=True))
            if worst <= HOLD_TOLERANCE:
                return x1, v
            now = [c.gradient(x1) for c in live]
            mu = _solve(_coupling(live, self._w, now, start), -g)
            for c, G0, m in zip(live, start, mu, strict=True):
                self._move(c, G0, float(m), x1, v, h)
        raise _failed(f"the constraints cannot all hold (|g| still {worst:.2g} of a length "
                      f"after {NEWTON_STEPS} iterations): take a shorter step")  # fmt: skip

    def _move(
        self,
        c: Constraint,
        G: tuple[FloatArray, FloatArray | None],
        mu: float,
        x: FloatArray | None,
        v: FloatArray,
        h: float,
    ) -> None:
        """Move ``c``'s particles by ``μ w G`` (positions where given; velocities by
        that over ``h``)."""
        for p, Gp in ((c.i, G[0]), (c.j, G[1])):
            if p >= 0 and Gp is not None:
                step = (mu * self._w[p]) * Gp
                if x is not None:
                    x[p] += step
                v[p] += step / h

    def rattle(self, x: FloatArray, v: FloatArray) -> FloatArray:
        """The velocities ``v (n, d)`` at ``x`` less what moves along the
        constraints' gradients, so that no ``g`` changes: the impulses ``ν`` solve
        ``A ν = ġ`` (a second solve takes the first's rounding)."""
        v = v.copy()
        live = [c for _, c in self._live()]
        if not live:
            return v
        G = [c.gradient(x) for c in live]
        A = _coupling(live, self._w, G)
        for _ in range(2):
            rate = np.array([self.rate(c, x, v) for c in live])
            for c, Gc, nu in zip(live, G, _solve(A, rate), strict=True):
                self._move(c, Gc, -float(nu), None, v, 1.0)
        return v

    # -- the forces ------------------------------------------------------------------
    def tensions(self, x: FloatArray, v: FloatArray, F: FloatArray) -> FloatArray:
        """Each constraint's tension (N) at the state ``x, v (n, d)`` under the
        other forces' total ``F (n, d)``, shape ``(c,)``: positive pulls (zero for
        a slack one)."""
        return self._multipliers(x, v, F)[0]

    def forces(self, x: FloatArray, v: FloatArray, F: FloatArray) -> FloatArray:
        """Each constraint's force on each particle at the state ``x, v (n, d)``
        under the other forces' total ``F (n, d)``: ``-λ G_p``; then each rough
        surface's friction there; shape ``(rows, n, d)``."""
        lam, G = self._multipliers(x, v, F)
        out = np.zeros((self.rows, *x.shape))
        for (k, c), Gc in zip(self._live(), G, strict=True):
            out[k, c.i] = -lam[k] * Gc[0]
            if c.j >= 0 and Gc[1] is not None:
                out[k, c.j] = -lam[k] * Gc[1]
        out[len(self) :] = self.friction(x, v, F, lam)
        return out

    # -- friction --------------------------------------------------------------------
    def friction(self, x: FloatArray, v: FloatArray, F: FloatArray, lam: FloatArray) -> FloatArray:
        """Each rough surface's friction at the state ``x, v (n, d)`` under the
        applied forces' total ``F (n, d)`` and the multipliers ``lam (c,)``, shape
        ``(f, n, d)``: static (what cancels ``F``'s tangential part) while
        :attr:`stuck`, else kinetic, ``mu_k |N|`` against the sliding velocity (from
        rest: against ``F``'s tangential part)."""
        out = np.zeros((len(self.rough), *x.shape))
        for j, k in enumerate(self.rough):
            if not self.active[k]:
                continue  # (a particle off its surface feels no friction)
            c = self.items[k]
            normal = c.gradient(x)[0]
            push = _tangential(F[c.i], normal)
            if self.stuck[k]:
                out[j, c.i] = -push
                continue
            slide = _tangential(v[c.i], normal)
            heading = self.heading.get(k)
            if heading is not None and float(slide @ heading) <= 0.0:
                slide = heading  # past its stop, inside a step: see aim()
            speed = math.sqrt(float(slide @ slide))
            along = slide if speed > 0.0 else push
            size = speed if speed > 0.0 else math.sqrt(float(push @ push))
            if size > 0.0:
                out[j, c.i] = (-c.mu_k * abs(float(lam[k])) / size) * along
        return out

    def aim(self, x: FloatArray, v: FloatArray) -> None:
        """Take the sliding directions at the state ``x, v`` that a step starts from:
        inside the step, friction keeps pushing against that direction where the
        velocity has turned past it. The step's path then goes smoothly through
        the stop (where the velocity along that direction is zero, and the run
        stops the particle), instead of chattering about it."""
        self.heading = {}
        for k in self.rough:
            slide = self.sliding(k, x, v)
            speed = math.sqrt(float(slide @ slide))
            if speed > 0.0:
                self.heading[k] = slide / speed

    def static_margin(self, k: int, x: FloatArray, v: FloatArray, F: FloatArray) -> float:
        """``mu_s |N| - |F_t|`` (N) of rough surface ``k`` at a state under the
        applied forces' total ``F (n, d)``: how far static friction is from its
        limit (negative: it cannot hold the particle at rest)."""
        c = self.items[k]
        N = abs(float(self.tensions(x, v, F)[k]))
        push = _tangential(F[c.i], c.gradient(x)[0])
        return c.mu_s * N - math.sqrt(float(push @ push))

    def sliding(self, k: int, x: FloatArray, v: FloatArray) -> FloatArray:
        """Rough surface ``k``'s particle's velocity along the surface, shape ``(d,)``."""
        c = self.items[k]
        return _tangential(v[c.i], c.gradient(x)[0])

    def stuck_rows(self, n: int) -> NDArray[np.bool_]:
        """The particles static friction holds at rest, shape ``(n,)``."""
        out = np.zeros(n, dtype=bool)
        for k in self.rough:
            if self.stuck[k] and self.active[k]:
                out[self.items[k].i] = True
        return out

    def stick_where_still(self, x: FloatArray, v: FloatArray, F: FloatArray) -> None:
        """Let every rough surface whose particle is at rest at ``x, v`` stick
        where static friction can hold it (``F (n, d)`` the applied forces)."""
        for k in self.rough:
            c = self.items[k]
            if self.active[k] and not np.any(v[c.i] != 0.0):
                self.stuck[k] = self.static_margin(k, x, v, F) >= 0.0

    def _multipliers(
        self, x: FloatArray, v: FloatArray, F: FloatArray
    ) -> tuple[FloatArray, list[tuple[FloatArray, FloatArray | None]]]:
        """The ``λ (c,)`` that keep every live ``g'' = 0`` (zero for the others),
        and the live constraints' gradients at ``x``."""
        live = self._live()
        G = [c.gradient(x) for _, c in live]
        lam = np.zeros(len(self))
        if not live:
            return lam, G
        a = F * self._w[:, None]
        rhs = np.array([
            float(Gc[0] @ a[c.i]) + (float(Gc[1] @ a[c.j]) if Gc[1] is not None else 0.0)
            + c.curvature(x, v)
            for (_, c), Gc in zip(live, G, strict=True)
        ])  # fmt: skip
        lam[[k for k, _ in live]] = _solve(_coupling([c for _, c in live], self._w, G), rhs)
        return lam, G


def _tangential(u: FloatArray, normal: FloatArray) -> FloatArray:
    """``u`` less its part along the unit ``normal``, shape ``(d,)``."""
    return np.asarray(u - float(u @ normal) * normal)


def _coupling(
    live: list[Constraint],
    w: FloatArray,
    G: list[tuple[FloatArray, FloatArray | None]],
    H: list[tuple[FloatArray, FloatArray | None]] | None = None,
) -> Any:
    """``A_km = Σ_p w_p G_kp · H_mp`` over the particles ``p`` two of the
    ``live`` constraints share (``w (n,)`` the inverse masses, ``H`` is ``G``
    where not given), shape ``(c, c)``: dense up to :data:`DENSE_COUPLING`
    constraints, sparse above (a chain's is tridiagonal). Each entry is summed over
    ``k``'s ends in order."""
    H = G if H is None else H
    touching: dict[int, list[tuple[int, FloatArray]]] = {}
    for m, (cm, Hm) in enumerate(zip(live, H, strict=True)):
        for q, Hmq in ((cm.i, Hm[0]), (cm.j, Hm[1])):
            if q >= 0 and Hmq is not None:
                touching.setdefault(q, []).append((m, Hmq))
    rows, cols, vals = [], [], []
    for k, (ck, Gk) in enumerate(zip(live, G, strict=True)):
        for p, Gkp in ((ck.i, Gk[0]), (ck.j, Gk[1])):
            if p >= 0 and Gkp is not None:
                for m, Hmp in touching.get(p, ()):
                    rows.append(k)
                    cols.append(m)
                    vals.append(w[p] * float(Gkp @ Hmp))
    c = len(live)
    if c <= DENSE_COUPLING:
        A = np.zeros((c, c))
        for k, m, val in zip(rows, cols, vals, strict=True):
            A[k, m] += val
        return A
    from scipy import sparse  # (imported only for many constraints)

    return sparse.csr_matrix((vals, (rows, cols)), shape=(c, c))  # (duplicates summed)


def _solve(A: Any, b: FloatArray) -> FloatArray:
    """``A⁻¹ b`` for the constraints' coupling ``A`` (dense or sparse); a singular
    one (constraints that repeat each other, as two rods between the same
    particles) fails the run."""
    if not isinstance(A, np.ndarray):  # a sparse coupling
        from scipy.sparse.linalg import MatrixRankWarning, spsolve

        with warnings.catch_warnings():
            warnings.simplefilter("error", MatrixRankWarning)
            try:
                out = np.asarray(spsolve(A.tocsc(), b))
            except (RuntimeError, MatrixRankWarning):
                out = np.full(b.shape, np.nan)
        if np.all(np.isfinite(out)):
            return out
    elif A.shape == (1, 1):  # (one constraint: a division, where LAPACK's call costs 20x)
        if A[0, 0] != 0.0:
            return np.asarray(b / A[0, 0])
    else:
        try:
            return np.asarray(np.linalg.solve(A, b))
        except np.linalg.LinAlgError:
            pass
    raise _failed("the constraints are not independent (two of them hold the same "
                  "motion): remove the repeated one")  # fmt: skip


def _failed(message: str) -> SimulationError:
    return SimulationError(message, t=math.nan, step=-1, particle=None)


def bound_constraints(items: Sequence[Any], system: System) -> ConstraintSet | None:
    """The problem's constraints bound to ``system`` (None without any); a
    duplicate name or something not a constraint is an error naming the field."""
    if not items:
        return None
    seen: set[str] = set()
    for k, c in enumerate(items):
        if not isinstance(c, Constraint):
            raise ValidationError(
                f"constraints[{k}]",
                f"must be a Rod, String, Pulley or Surface, got {type(c).__name__}",
            )
        if c.name in seen:
            raise ValidationError(f"constraints[{k}].name", f"duplicate constraint name {c.name!r}")
        seen.add(c.name)
    return ConstraintSet(items, system, "constraints")
