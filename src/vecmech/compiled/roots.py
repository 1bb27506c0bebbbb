"""The crossing search, root refiner, interpolant and bound of :mod:`vecmech.roots`, compiled.

The functions there are plain Python; :func:`numba.extending.register_jitable`
makes each callable from compiled code as it is, so the interpreter (the numpy
driver) and the lanes run one definition. (It registers the function objects
themselves: :mod:`vecmech.roots` imports no numba.)
"""

from __future__ import annotations

from numba import njit
from numba.extending import register_jitable

from .. import roots

__all__ = ["first_crossing", "hermite", "reach", "refine", "unresolved"]

for _f in (roots.cubic, roots.turning_points, roots._above, roots.refine):
    register_jitable(error_model="numpy")(_f)
#: :func:`vecmech.roots.hermite` and :func:`vecmech.roots.reach`, callable from compiled code.
hermite = register_jitable(error_model="numpy")(roots.hermite)
reach = register_jitable(error_model="numpy")(roots.reach)
#: :func:`vecmech.roots.unresolved`, callable from compiled code.
unresolved = register_jitable(error_model="numpy")(roots.unresolved)

#: :func:`vecmech.roots.first_crossing`, compiled.
first_crossing = njit(cache=True, error_model="numpy")(roots.first_crossing)
#: :func:`vecmech.roots.refine`, compiled.
refine = njit(cache=True, error_model="numpy")(roots.refine)
