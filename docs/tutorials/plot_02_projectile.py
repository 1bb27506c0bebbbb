"""
A projectile under gravity and wind
===================================

The chapter's simulator steps a 1 kg ball launched at (8, 12) m/s under gravity
and a 0.5 N tail wind with the Euler-Cromer update (new velocity first, then the
position with it), at ``dt = 0.05 s``, until the ball is below the ground. The
built-in scenario ``projectile`` is exactly that problem.
"""

import matplotlib.pyplot as plt
import numpy as np

import vecmech as vm
from vecmech.examples import example_path
from vecmech.scenario import load

chapter = load(example_path("projectile")).run()
x = chapter.x[:, 0]  # (k, d): the one ball's recorded positions
top = int(np.argmax(x[:, 1]))
print(f"{len(chapter.t)} points; max height {x[top, 1]:.2f} m at x = {x[top, 0]:.2f} m")
print(f"final kinetic energy {chapter.kinetic[-1]:.2f} J; wind's work {chapter.work['wind']:.2f} J")
assert len(chapter.t) == 49
assert f"{x[top, 1]:.2f}" == "7.04" and f"{chapter.kinetic[-1]:.2f}" == "108.95"
assert f"{chapter.work['wind']:.2f}" == "10.34"

# %%
# The chapter's numbers come from a stop rule (the first step below the ground)
# and a first-order update. The work-energy theorem shows what that costs: the
# energy change is the wind's work plus the method's own error, which vecmech
# reports apart.

print(
    f"energy change {chapter.energy_change:.4f} J = wind {chapter.work['wind']:.4f} J "
    f"+ gravity {chapter.work['gravity']:.4f} J + error {chapter.work_residual:.4f} J"
)

# %%
# The same problem in Python, with velocity Verlet and the landing located
# inside the step: the range and the energy now match the closed form (the wind
# gives a constant horizontal acceleration of 0.5 m/s²).

s = vm.System(dimensions=2)
s.add_particle("ball", mass=1.0, position=[0, 0], velocity=[8, 12])
forces = [vm.UniformGravity([0, -9.81], name="gravity"), vm.Constant([0.5, 0], name="wind")]
ground = vm.Plane("ground", axis="y", value=0.0, direction="down", terminal=True)
exact = vm.simulate(s, forces, method="verlet", dt=0.05, t_end=10, events=[ground])
T = 2 * 12 / 9.81
X = 8 * T + 0.5 * 0.5 * T**2
print(f"landing at t = {exact.events[0].t:.12f} s (closed form {T:.12f} s)")
print(f"range {exact.x[-1, 0, 0]:.10f} m (closed form {X:.10f} m)")
print(f"numerical energy error {exact.work_residual:.1e} J")
assert abs(exact.events[0].t - T) < 1e-12 and abs(exact.x[-1, 0, 0] - X) < 1e-10

# %%
fig, ax = plt.subplots(figsize=(7, 3.5))
ax.plot(x[:, 0], x[:, 1], ".-", label="chapter: Euler-Cromer, stop rule")
ax.plot(exact.x[:, 0, 0], exact.x[:, 0, 1], label="Verlet, exact landing")
ax.quiver(x[::10, 0], x[::10, 1], chapter.v[::10, 0, 0], chapter.v[::10, 0, 1], width=0.004)
ax.axhline(0, color="k", lw=0.8)
ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal")
ax.legend(loc="upper right")
plt.show()
