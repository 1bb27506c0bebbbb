"""
A charge in a magnetic field
============================

:class:`vecmech.Lorentz` gives ``F = q (E + v × B)`` in uniform fields. In a
magnetic field alone a charge circles at the cyclotron frequency ``q B / m``
with radius ``m v / (q B)``, and the field does no work; an electric field
across it makes the circle drift at ``E / B``.
"""

import matplotlib.pyplot as plt
import numpy as np

import vecmech as vm

fig, ax = plt.subplots(figsize=(6, 3))
for E in (0.0, 0.2):
    s = vm.System(2)
    s.add_particle("ion", 1.0, [0.0, 0.0], [1.0, 0.0], charge=1.0)
    r = vm.simulate(s, [vm.Lorentz(E=[0.0, E], B=[1.0])], method="rk4", dt=0.01, t_end=4 * np.pi)
    x = r.x[:, 0]
    print(f"E = {E}: end at {x[-1].round(6)}, drift {x[-1, 0] / r.t[-1]:.6f} (E/B = {E})")
    if E == 0:
        print(f"  the magnetic field's work {r.work['lorentz']:.2e} J")
    ax.plot(x[:, 0], x[:, 1], label=f"E = {E}")
ax.set(aspect="equal", xlabel="x (m)", ylabel="y (m)")
ax.legend(fontsize=8)
plt.show()
