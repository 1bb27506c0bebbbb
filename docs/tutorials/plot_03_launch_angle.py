"""
The best launch angle
=====================

The chapter's first experiment: at 15 m/s, which angle throws farthest? It runs
80 angles from 5° to 85° by its stop rule and takes the best one. Without wind
the answer is 45°, and the chapter's grid gives 45.5° and 22.92 m.
"""

import matplotlib.pyplot as plt
import numpy as np
from scipy.optimize import minimize_scalar

import vecmech as vm

G = 9.81
angles = np.linspace(5, 85, 80)


def fan(angles_deg, wind=0.0, locate="step", method="euler-cromer"):
    """Every angle at once: one system of independent shots, each frozen where it
    lands; the ranges, shape ``(len(angles_deg),)``."""
    s = vm.System(2)
    th = np.radians(angles_deg)
    v = 15.0 * np.stack([np.cos(th), np.sin(th)], axis=1)
    s.add_particles(np.zeros_like(v), v, np.ones(len(th)))
    forces = [vm.UniformGravity([0, -G])]
    if wind:
        forces.append(vm.Constant([wind, 0.0]))
    ground = vm.Plane("ground", "y", 0.0, "down", freeze=True, locate=locate)
    r = vm.simulate(s, forces, method=method, dt=0.02, max_steps=2000, events=[ground])
    return r.x[-1, :, 0]


grid = fan(angles)
k = int(np.argmax(grid))
print(f"chapter grid: best angle {angles[k]:.1f} deg, range {grid[k]:.2f} m")
assert f"{angles[k]:.1f}" == "45.5" and f"{grid[k]:.2f}" == "22.92"

# %%
# The grid's answer is off by half its spacing, and its ranges carry the stop
# rule's error. With the landing found inside the step (Verlet), the range is
# a smooth function of the angle, and a bounded optimiser finds its maximum.

best = minimize_scalar(
    lambda deg: -fan([deg], locate="exact", method="verlet")[0],
    bounds=(20, 70),
    method="bounded",
    options={"xatol": 1e-9},
)
print(f"exact: best angle {best.x:.6f} deg, range {-best.fun:.4f} m (closed form {15**2 / G:.4f})")
assert abs(best.x - 45) < 1e-5

# %%
# With a 2 N tail wind the best angle rises; the closed form is
# ``tan 2θ = -g / a_wind``.

windy = fan(angles, wind=2.0, locate="exact", method="verlet")
closed = np.degrees(0.5 * (np.pi - np.arctan(G / 2.0)))
print(f"with wind: grid best {angles[np.argmax(windy)]:.1f} deg, closed form {closed:.4f} deg")

fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(angles, grid, ".", label="chapter grid, stop rule")
ax.plot(angles, windy, label="2 N wind, exact landing")
ax.axvline(45, color="k", lw=0.6)
ax.axvline(closed, color="C1", lw=0.6, ls="--")
ax.set(xlabel="launch angle (deg)", ylabel="range (m)")
ax.legend()
plt.show()
