"""Compiled (numba) executors, composed from the definitions of the forces, the
integrators and the events: :mod:`.gravity` (direct-sum pairwise gravity),
:mod:`.laws` (a force law reached by its kind in compiled code), :mod:`.lanes`
(independent particles, sixteen at a time in SIMD lanes).

Nothing here imports numba until a submodule is imported.
"""
