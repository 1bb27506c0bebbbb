"""Compiled (numba) executors: :mod:`.laws` (a field force's law, the force
module's own function, reached by its code in compiled code), :mod:`.steppers`
(each fixed-step method's scheme, interpreted in compiled code), :mod:`.walls`
(one particle's step through its wall contacts), :mod:`.lanes` (independent
particles, sixteen at a time in SIMD lanes), :mod:`.bodies` (a whole system
stepped together under direct-sum gravity), :mod:`.radau` (the same with IAS15,
the rules of :mod:`vecmech.integrators.gauss_radau` compiled), :mod:`.gas` (hard
spheres in free flight in a box), :mod:`.cache` (the freshness of their disk
cache).

The lanes take their force laws from :mod:`vecmech.forces` through :mod:`.laws`,
their methods from :mod:`vecmech.integrators` through :mod:`.steppers`, their
contact rules from :mod:`vecmech.boundaries` through :mod:`.walls`, and their
crossing search and root refiner from :mod:`vecmech.roots` through
:mod:`vecmech.compiled.roots`: one definition each, which the numpy driver runs
too (the tests compare the two executors). The building blocks below the force
laws (the direct sum, the tree, the pair search) are :mod:`vecmech.compiled`'s.

Nothing here imports numba until a submodule is imported.
"""

from __future__ import annotations

from ..integrators import SplittingCoefficients, Tableau

__all__ = ["BOX_RULE", "stepper_runs"]

#: The lanes' locate rule for a box, its walls' contacts resolved exactly (0: no
#: event, 1-4: an event plane; see :func:`.lanes._chunk`).
BOX_RULE = 5


def stepper_runs(scheme: object) -> bool:
    """Whether the compiled stepper (:mod:`.steppers`) interprets a method with this
    scheme: every splitting, and Runge-Kutta tableaux without first-same-as-last
    (an adaptive method's step control is the general driver's)."""
    return isinstance(scheme, SplittingCoefficients) or (
        isinstance(scheme, Tableau) and not scheme.fsal
    )
