"""
Sweeps
======

A sweep runs one scenario over a grid of parameters and gives one row per run, a
pandas DataFrame. Here the chapter's launch with a 2 N tail wind
(the built-in ``launch`` scenario) is swept over its angle, and the best angle
refined past the grid by an optimiser, as ``vecmech sweep launch
--param particles.ball.angle=5deg:85deg:81 --maximize range`` does.
"""

import matplotlib.pyplot as plt
import numpy as np

from vecmech.examples import example_path
from vecmech.sweep import sweep

rows = sweep(
    example_path("launch"),
    {"particles.ball.angle": "5deg:85deg:81"},
    maximize="range",
    client="serial",
)
print(rows[["particles.ball.angle", "range", "flight_time", "status"]].head())
best = rows.attrs["optimum"]
closed = np.degrees(0.5 * (np.pi - np.arctan(9.81 / 2.0)))  # tan 2θ = -g / a_wind
print(
    f"grid best {best['grid_best']['particles.ball.angle']} deg; refined "
    f"{best['params']['particles.ball.angle']:.6f} deg in {best['evaluations']} runs; "
    f"closed form {closed:.6f} deg"
)
assert abs(best["params"]["particles.ball.angle"] - closed) < 1e-4

# %%
# The same sweep with ``client=None`` runs on a local Dask cluster, and
# ``client=dask.distributed.Client("tcp://...")`` on any cluster: the rows are
# the same. A sweep of one particle under fields that varies only that particle
# runs as one compiled batch instead of one task a run.

angles = rows["particles.ball.angle"].to_numpy()  # (the grid's values, in degrees)
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(angles, rows["range"], ".")
ax.set(xlabel="launch angle (deg)", ylabel="range (m)", title="2 N tail wind")
plt.show()
