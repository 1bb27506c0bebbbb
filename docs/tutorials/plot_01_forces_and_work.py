"""
Forces and work
===============

The chapter opens with forces as vectors: several forces on one point add tip to
tail into the net force, and the work of a force along a displacement is the
projection of one on the other, ``W = F · d = |F| |d| cos θ``.
"""

import matplotlib.pyplot as plt
import numpy as np

import vecmech as vm

# %%
# Superposition
# -------------
# Three forces on a point, each a row of an ``(n, d)`` array. The net force is
# their sum; :func:`vecmech.net_force` sums over the last-but-one axis, so it
# works as well on a stack of such sets.

F = np.array([[3.0, 1.0], [-1.0, 2.5], [0.5, -1.5]])
net = vm.net_force(F)
print("net force:", net, "N, magnitude", vm.magnitude(net), "N")
assert np.allclose(net, [2.5, 2.0])

# %%
# Work as a projection
# --------------------
# A 4 N by 2 N force moves its point 3 m by 0.5 m. The work is the dot product;
# the component of the force along the displacement times the displacement's
# length gives the same number.

Fw, d = np.array([4.0, 2.0]), np.array([3.0, 0.5])
W = vm.work(Fw, d)
print(f"work {W} J, angle {vm.angle(Fw, d, degrees=True):.4f} deg")
print(f"component along d {vm.component(Fw, d):.4f} N, times |d| {vm.magnitude(d):.4f} m")
assert W == 13.0 and np.isclose(vm.component(Fw, d) * vm.magnitude(d), W)

# %%
# Torque
# ------
# The torque of a force about the origin is ``r × F``; in 2-D it is the z
# component of that cross product, a scalar.

r = np.array([1.0, 0.5])
print("torque of each force about the origin:", vm.torque(r, F), "N m")

# %%
# The picture: the forces tip to tail, and their sum.

fig, ax = plt.subplots(figsize=(5, 4))
tail = np.zeros(2)
for k, f in enumerate(F):
    ax.annotate("", tail + f, tail, arrowprops={"arrowstyle": "->", "color": f"C{k}"})
    ax.text(*(tail + f / 2), f"F{k + 1}", color=f"C{k}")
    tail = tail + f
ax.annotate("", net, (0, 0), arrowprops={"arrowstyle": "->", "color": "k", "lw": 2})
ax.text(*(net / 2), " net", weight="bold")
ax.set(xlim=(-0.5, 4), ylim=(-0.5, 4), aspect="equal", xlabel="x (N)", ylabel="y (N)")
ax.set_title("forces tip to tail")
plt.show()
