"""
Sliding off a dome
==================

A bead resting on top of a smooth sphere, nudged, slides down and leaves the
surface where the normal force reaches zero: at ``cos θ = 2/3`` of the height
it started from. A unilateral :class:`vecmech.Surface` leaves at that exact
time (event ``leave``), found on the step's own interpolant; forest-ruth, a 4th-order
method, keeps the energy that sets the height to 1e-9.
"""

import matplotlib.pyplot as plt
import numpy as np

import vecmech as vm
from vecmech.shapes import Sphere

s = vm.System(2)
s.add_particle("bead", 1.0, [0.0, 1.0], [1e-5, 0.0])
dome = vm.Surface("bead", Sphere([0.0, 0.0], 1.0), unilateral=True, name="dome")
floor = vm.Plane("floor", axis="y", value=-1.0, terminal=True)
r = vm.simulate(
    s,
    [vm.UniformGravity([0, -9.81])],
    method="forest-ruth",
    dt=1e-3,
    t_end=5.0,
    constraints=[dome],
    events=[floor],
)
leave = next(e for e in r.events if e.name == "dome")
# The nudge's kinetic energy raises the closed form a little: cos θ = (2 + v0² / (g R)) / 3.
closed = (2 + 1e-10 / 9.81) / 3
print(
    f"leaves at t = {leave.t:.6f} s, height {leave.position[1]:.12f} m (closed form {closed:.12f})"
)
assert abs(leave.position[1] - closed) < 1e-9

fig, ax = plt.subplots(figsize=(5, 4))
ax.add_patch(plt.Circle((0, 0), 1.0, fill=False))
ax.plot(r.x[:, 0, 0], r.x[:, 0, 1])
ax.plot(*leave.position, "ro")
ax.set(aspect="equal", xlim=(-1.2, 2.2), ylim=(-1.1, 1.3), xlabel="x (m)", ylabel="y (m)")
plt.show()
