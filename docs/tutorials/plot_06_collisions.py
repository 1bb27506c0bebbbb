"""
Collisions between spheres
==========================

Particles with a radius are spheres (disks in 2-D). With ``collisions=`` their
contacts are found at the exact time, even between two steps, and resolved with
an impulse along the line of centres that keeps momentum.
"""

import matplotlib.pyplot as plt
import numpy as np

import vecmech as vm
from vecmech import spheres

# %%
# Newton's cradle: five touching balls, the first moving. The impulse passes
# down the chain and the last ball leaves with the first one's velocity.

r = vm.simulate(spheres.cradle(), [], dt=0.01, t_end=1.5, collisions=vm.Collisions(1.0))
print("final velocities:", r.v[-1, :, 0])
print("first contact:", r.collisions[0])
assert np.allclose(r.v[-1, :, 0], [0, 0, 0, 0, 1])

# %%
# A head-on collision of unequal masses with restitution 0.5: momentum is kept
# and the kinetic energy lost is ``collision_work``, the closed form
# ``(1 - e²) μ u² / 2`` with ``μ`` the reduced mass and ``u`` the closing speed.

s = vm.System(1)
s.add_particle("a", 2.0, [0.0], [1.0], radius=0.1)
s.add_particle("b", 1.0, [1.0], [-1.0], radius=0.1)
r = vm.simulate(s, [], method="verlet", dt=0.3, t_end=1.0, collisions=vm.Collisions(0.5))
mu, u = 2.0 * 1.0 / 3.0, 2.0
print(f"contact at t = {r.collisions[0].t:.12f} s (closed form {0.8 / 2:.12f} s)")
print(f"energy taken {-r.collision_work:.12f} J (closed form {(1 - 0.25) * mu * u**2 / 2:.12f} J)")
print("momentum before and after:", r.momentum()[0], r.momentum()[-1])
assert abs(r.collisions[0].t - 0.4) < 1e-12

# %%
# The built-in ``break-shot`` scenario: a rack of fifteen balls broken by a cue
# ball on a table with cushions.

from vecmech.examples import example_path  # noqa: E402
from vecmech.scenario import load  # noqa: E402

shot = load(example_path("break-shot")).run()
fig, ax = plt.subplots(figsize=(7, 3.8))
for i in range(shot.x.shape[1]):
    ax.plot(shot.x[:, i, 0], shot.x[:, i, 1], lw=0.7)
ax.plot(shot.x[-1, :, 0], shot.x[-1, :, 1], "ko", ms=3)
ax.set(aspect="equal", xlabel="x (m)", ylabel="y (m)", title=f"{len(shot.collisions)} contacts")
plt.show()
