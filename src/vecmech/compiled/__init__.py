"""Compiled (numba) building blocks below the force laws and the executors: the
crossing search and root refiner of :mod:`vecmech.roots` (:mod:`.roots`), the
first-touch search over candidate pairs and the sweep and prune
(:mod:`.pair_search`), the direct sum of pairwise gravity (:mod:`.gravity`) and
the Barnes-Hut tree (:mod:`.tree`); and :mod:`.numba_cache`, the one module that
reaches into numba's own attributes (its disk cache, its compiled entry points,
its reference-counting flag).

The force laws (:mod:`vecmech.forces`), the collision rules
(:mod:`vecmech.collisions`) and the executors' kernels (:mod:`vecmech.kernels`)
call these; these import none of them. Nothing here imports numba until a
submodule is imported.
"""
