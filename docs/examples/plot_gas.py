"""
A gas of hard disks
===================

Two thousand disks in a box, all at one speed in random directions. Their
elastic collisions share the energy out until the speeds follow the
two-dimensional Maxwell-Boltzmann distribution,
``p(v) = (v / σ²) exp(-v² / 2σ²)`` with ``σ² = ⟨v²⟩ / 2``. The built-in
scenario ``hard-disk-gas`` is this gas; with ``[collisions]``, no force and a
closed box it runs on the compiled gas engine.
"""

import matplotlib.pyplot as plt
import numpy as np

from vecmech.examples import example_path
from vecmech.scenario import load

r = load(example_path("hard-disk-gas")).run()
speed = np.linalg.norm(r.v[-1], axis=1)  # (n,)
print(
    f"{r.x.shape[1]} disks, {len(r.collisions)} contacts; energy kept to "
    f"{abs(r.total_energy[-1] / r.total_energy[0] - 1):.1e}"
)
sigma2 = np.mean(speed**2) / 2
v = np.linspace(0, speed.max(), 200)
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.hist(speed, bins=40, density=True, alpha=0.6, label="speeds at the end")
ax.plot(v, v / sigma2 * np.exp(-(v**2) / (2 * sigma2)), label="Maxwell-Boltzmann")
ax.axvline(np.linalg.norm(r.v[0], axis=1)[0], color="k", ls="--", label="the start")
ax.set(xlabel="speed (m/s)", ylabel="density")
ax.legend(fontsize=8)
plt.show()
