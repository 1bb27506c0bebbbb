"""
Rods, surfaces and friction
===========================

The forces a mechanics course draws after the vectors chapter: the tension in a
rod, the normal force of a surface, and friction. Constraints hold exactly (to
rounding) by SHAKE and RATTLE inside the splitting methods, and their forces
come from their multipliers.
"""

import matplotlib.pyplot as plt
import numpy as np
from scipy.special import ellipk

import vecmech as vm
from vecmech.examples import example_path
from vecmech.scenario import load

# %%
# A pendulum released from 90°: the period, measured from the events of its
# crossings of the vertical, against the exact ``4 sqrt(L/g) K(sin²(a/2))``, and
# the tension at the bottom, ``3 m g``.

s = vm.System(2)
s.add_particle("bob", 1.0, [1.0, 0.0], [0.0, 0.0])
vertical = vm.Plane("vertical", axis="x", value=0.0, direction="both")
r = vm.simulate(
    s,
    [vm.UniformGravity([0, -9.81])],
    method="forest-ruth",
    dt=1e-3,
    t_end=6.0,
    constraints=[vm.Rod("bob", [0, 0], name="rod")],
    events=[vertical],
)
crossings = [e.t for e in r.events]
period = 2 * (crossings[2] - crossings[1])
exact = 4 * np.sqrt(1 / 9.81) * ellipk(np.sin(np.pi / 4) ** 2)
print(f"period {period:.10f} s, exact {exact:.10f} s")
print(
    f"largest tension {r.tension.max():.6f} N (3 m g = {3 * 9.81:.6f} N); rod's work {r.work['rod']:.1e} J"
)
assert abs(period / exact - 1) < 1e-9

# %%
# A block on a rough 30° ramp, launched up it at 5 m/s with μ = 0.2 (the
# built-in scenario ``ramp``): it stops at the exact time its speed reaches zero,
# slips back, and friction's work is heat.

ramp = load(example_path("ramp")).run()
for e in ramp.events:
    print(f"{e.name} ({e.direction}) at t = {e.t:.7f} s")
print(f"friction's work {ramp.work['ramp friction']:.7f} J")

# %%
# Its free-body diagram half a second in: each force by name, their sum, and the
# check ``|ΣF - m a|`` against the run's own acceleration.

body = ramp.forces(0.5)["block"]
for name, f in body.forces.items():
    print(f"{name:>16}: ({f[0]: .6f}, {f[1]: .6f}) N")
print(f"residual {body.residual:.1e} N")
vm.plot.free_body(ramp, "block", 0.5)
plt.show()

# %%
# A ball thrown level from 1 m onto a rough floor that gives back half its
# normal speed (``restitution=0.5``, μ = 0.2): it lands at 45°, and each bounce's
# friction takes μ times the normal impulse ``(1 + e) m u`` from its sliding, 0.7 of
# it at the first. The bounces end in rest on the floor, then friction stops the
# sliding, at the exact times of the events.

u = np.sqrt(2 * 9.81)
s = vm.System(2)
s.add_particle("ball", 1.0, [0.0, 1.0], [u, 0.0])
floor = vm.Surface(
    "ball",
    vm.shapes.Plane([0.0, 0.0], [0.0, 1.0]),
    unilateral=True,
    restitution=0.5,
    mu_s=0.2,
    name="floor",
)
ball = vm.simulate(
    s, [vm.UniformGravity([0, -9.81])], method="verlet", dt=1e-2, t_end=4.0, constraints=[floor]
)
first = ball.events[0]
print(f"first landing at t = {first.t:.6f} s, leaving at {np.divide(first.velocity, u)} u")
print(f"{len(ball.events) - 1} landings, then '{ball.events[-1].direction}' at x = "
      f"{ball.events[-1].position[0]:.6f} m; friction's heat {-ball.work['floor friction']:.6f} J")
assert np.allclose(first.velocity, [0.7 * u, 0.5 * u], atol=1e-12)
plt.figure()
plt.plot(ball.x[:, 0, 0], ball.x[:, 0, 1])
plt.xlabel("x (m)")
plt.ylabel("y (m)")
plt.title("bouncing on a rough floor, e = 0.5, μ = 0.2")
plt.show()
