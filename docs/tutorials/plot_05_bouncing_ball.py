"""
A bouncing ball
===============

The chapter's mini project: a ball in a 10 m by 8 m box, bouncing off the walls.
Its rule moves the ball, then clamps it back to a wall it went through and turns
its velocity. vecmech runs that rule (``resolve="clamp"``) beside contacts found
at their exact time inside the step.
"""

import matplotlib.pyplot as plt

import vecmech as vm


def ball(resolve, method, e):
    s = vm.System(2)
    s.add_particle("ball", 1.0, [0.0, 5.0], [3.5, 4.0])
    box = vm.Box([-5.0, 0.0], [5.0, 8.0], restitution=e, resolve=resolve)
    return vm.simulate(
        s, [vm.UniformGravity([0, -9.81])], method=method, dt=0.03, max_steps=600, boundary=box
    )


runs = {
    "chapter: Euler-Cromer, clamp": ball("clamp", "euler-cromer", 1.0),
    "Euler-Cromer, exact contacts": ball("exact", "euler-cromer", 1.0),
    "Verlet, exact contacts": ball("exact", "verlet", 1.0),
}

# %%
# With restitution 1 the walls keep the energy, so every joule lost is the
# method's. Euler-Cromer loses ``m |g|² dt² / 2`` a step under gravity, and the
# clamp gives some back at random at each wall; Verlet with exact contacts
# keeps the energy to rounding.

for name, r in runs.items():
    lost = r.total_energy[0] - r.total_energy[-1]
    print(f"{name:>30}: {len(r.contacts):3d} contacts, energy lost {lost:.3g} J")
assert abs(runs["Verlet, exact contacts"].max_energy_error) < 1e-9

# %%
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.5))
for name, r in runs.items():
    a.plot(r.t, r.total_energy, label=name)
x = runs["Verlet, exact contacts"].x[:, 0]
b.plot(x[:, 0], x[:, 1], lw=0.6)
a.set(xlabel="t (s)", ylabel="total energy (J)")
a.legend(fontsize=8)
b.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="Verlet, exact contacts")
plt.show()

# %%
# With restitution below 1, each contact's loss is booked apart from the
# method's error, as ``boundary_work``:

r = ball("exact", "verlet", 0.85)
print(f"walls took {-r.boundary_work:.4f} J; numerical error {r.work_residual:.1e} J")
