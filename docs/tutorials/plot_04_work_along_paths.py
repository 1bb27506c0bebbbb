"""
Work along paths
================

The chapter's second experiment: the work of a constant force from A to B does
not depend on the path. :func:`vecmech.path_work` sums ``F · Δx`` over a path's
segments (a constant force, or one sampled at the waypoints).
"""

import matplotlib.pyplot as plt
import numpy as np

import vecmech as vm

F = np.array([3.0, 1.5])
A, B, C = np.array([0.0, 0.0]), np.array([4.0, 2.0]), np.array([1.0, 3.0])
rng = np.random.default_rng(42)
routes = {
    "straight": np.vstack([A, B]),
    "via C": np.vstack([A, C, B]),
    "random waypoints": np.vstack([A, rng.uniform(0, 4, (8, 2)), B]),
}
for name, path in routes.items():
    print(f"{name:>17}: {vm.path_work(F, path):.4f} J")
    assert f"{vm.path_work(F, path):.4f}" == "15.0000"

# %%
# A force that is not conservative breaks the rule: a drag-like force against
# the direction of motion does work that grows with the path's length.

for name, path in routes.items():
    seg = np.diff(path, axis=0)
    drag = -vm.unit(seg)  # 1 N against each segment's direction, shape (segments, 2)
    print(f"{name:>17}: {np.sum(vm.work(drag, seg)):.4f} J against a 1 N drag")

fig, ax = plt.subplots(figsize=(4.5, 4))
for name, path in routes.items():
    ax.plot(path[:, 0], path[:, 1], "o-", ms=3, label=name)
ax.annotate("", A + F / 2, A, arrowprops={"arrowstyle": "->", "lw": 2})
ax.set(aspect="equal", xlabel="x (m)", ylabel="y (m)")
ax.legend(fontsize=8)
plt.show()
