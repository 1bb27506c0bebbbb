"""
Orbits and many bodies
======================

The chapter ends with two bodies under their mutual gravity. Their total
momentum is conserved by the pairwise sum (each pair's forces are equal and
opposite), and the energy by a symplectic method to a bounded oscillation.
"""

import matplotlib.pyplot as plt
import numpy as np

import vecmech as vm
from vecmech import clusters
from vecmech.examples import example_path
from vecmech.scenario import load

r = load(example_path("two-body")).run()
p = r.momentum()  # (k, d): the total momentum at each recorded time
print(f"{r.steps} steps; largest change of the total momentum {np.abs(p - p[0]).max():.1e}")
print(f"largest relative energy error {r.max_relative_energy_error:.2e}")

# %%
# The methods side by side on a Kepler orbit of eccentricity 0.5 over ten
# orbits: Euler gains energy without bound, Verlet oscillates, IAS15 keeps it
# to rounding.

fig, ax = plt.subplots(figsize=(6, 3.5))
for method in ("euler", "verlet", "ias15"):
    s = vm.System(2)
    s.add_particle("sun", 1.0, [0.0, 0.0], [0.0, 0.0])
    s.add_particle("planet", 1e-6, [1.5, 0.0], [0.0, np.sqrt(1 / 1.5 * 0.5)])
    run = vm.simulate(s, [vm.NewtonianGravity(G=1.0)], method=method, dt=0.01, t_end=60)
    rel = np.abs(run.total_energy - run.total_energy[0]) / abs(run.total_energy[0])
    ax.semilogy(run.t, np.maximum(rel, 1e-17), label=f"{method}: max {rel.max():.1e}")
ax.set(xlabel="t", ylabel="|ΔE / E|")
ax.legend(fontsize=8)
plt.show()

# %%
# Many bodies: a Plummer sphere of 2,000 stars. ``method="tree"`` sums gravity
# by a Barnes-Hut octree, in O(N log N); its error against the direct sum is
# set by the opening angle ``theta``.

sphere = clusters.plummer(2000, seed=1)
direct = vm.NewtonianGravity(G=1.0, softening=0.01)
tree = vm.NewtonianGravity(G=1.0, softening=0.01, method="tree", theta=0.5)
a = vm.simulate(sphere, [direct], method="verlet", dt=1e-3, max_steps=1).v
b = vm.simulate(sphere, [tree], method="verlet", dt=1e-3, max_steps=1).v
dv_direct, dv_tree = a[-1] - a[0], b[-1] - b[0]
err = np.linalg.norm(dv_tree - dv_direct, axis=1) / np.linalg.norm(dv_direct, axis=1)
print(f"tree against direct sum: median relative force error {np.median(err):.1e}")
assert np.median(err) < 1e-2
