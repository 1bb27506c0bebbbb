"""
Rutherford scattering
=====================

A light charge fired past a heavy one of the same sign is turned by their
Coulomb repulsion through ``2 atan(k q Q / (μ v² b))`` at impact parameter
``b`` (``μ`` the reduced mass). :class:`vecmech.Coulomb` acts on the particles'
``charge``; here the constant is 1 so that the numbers are simple. The shots
start 10,000 m out, so the field has already turned them by about ``b / 10⁴`` of
a radian before the first step.
"""

import matplotlib.pyplot as plt
import numpy as np

import vecmech as vm

fig, ax = plt.subplots(figsize=(6, 4))
for b in (0.5, 1.0, 2.0):
    s = vm.System(2)
    s.add_particle("nucleus", 1e6, [0.0, 0.0], [0.0, 0.0], charge=1.0)
    s.add_particle("alpha", 1.0, [-1e4, b], [1.0, 0.0], charge=1.0)
    r = vm.simulate(s, [vm.Coulomb(k=1.0)], method="ias15", dt=0.1, t_end=2e4)
    v = r.v[-1, 1]
    turned = np.degrees(np.arctan2(v[1], v[0]))
    mu = 1e6 / (1e6 + 1.0)
    print(
        f"b = {b}: turned {turned:.6f} deg, closed form "
        f"{np.degrees(2 * np.arctan(1 / (mu * b))):.6f} deg"
    )
    ax.plot(r.x[:, 1, 0], r.x[:, 1, 1], label=f"b = {b}")
ax.plot(0, 0, "k*", ms=10)
ax.set(xlim=(-10, 10), ylim=(-1, 10), aspect="equal", xlabel="x", ylabel="y")
ax.legend(fontsize=8)
plt.show()
