"""Compiled (numba) executors: :mod:`.gravity` (direct-sum pairwise gravity),
:mod:`.laws` (a field force's law, the force module's own function, reached by its
code in compiled code), :mod:`.lanes` (independent particles, sixteen at a time
in SIMD lanes).

The lanes take their force laws from :mod:`vecmech.forces` through :mod:`.laws`;
their steppers and root refiner are written for the lanes, with the numpy
steppers' arithmetic operation for operation (the tests compare the two
executors).

Nothing here imports numba until a submodule is imported.
"""
