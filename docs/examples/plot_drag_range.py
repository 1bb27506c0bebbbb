"""
Range with air drag
===================

Quadratic drag ``F = -c |v| v`` shortens a throw and lowers its best angle
below 45°. Each angle is an independent particle, so one system of them runs on
the compiled per-particle engine; the answer is the same on every engine.
"""

import matplotlib.pyplot as plt
import numpy as np

import vecmech as vm

angles = np.linspace(10, 80, 141)
th = np.radians(angles)
fig, ax = plt.subplots(figsize=(6, 3.5))
for c in (0.0, 0.01, 0.05):
    s = vm.System(2)
    v = 30.0 * np.stack([np.cos(th), np.sin(th)], axis=1)
    s.add_particles(np.zeros_like(v), v, np.ones(len(th)))
    forces = [vm.UniformGravity([0, -9.81])]
    if c:
        forces.append(vm.QuadraticDrag(c))
    ground = vm.Plane("ground", "y", 0.0, "down", freeze=True)
    r = vm.simulate(s, forces, method="rk4", dt=0.01, max_steps=2000, events=[ground])
    rng = r.x[-1, :, 0]
    print(f"c = {c} kg/m: best angle {angles[np.argmax(rng)]:.1f} deg, range {rng.max():.2f} m")
    ax.plot(angles, rng, label=f"c = {c} kg/m")
ax.set(xlabel="launch angle (deg)", ylabel="range (m)")
ax.legend()
plt.show()
