"""The chapter's per-particle loop, re-implemented here as the baseline to beat.

A Python object per particle with its history as a list of array copies, stepped
by the chapter's update (new velocity, then position with it) until the first
step below ground. Written for this benchmark from the chapter's description.
"""

from __future__ import annotations

import numpy as np


class ChapterParticle:
    def __init__(self, mass: float, position: list[float], velocity: list[float]) -> None:
        self.mass = float(mass)
        self.x = np.array(position, dtype=float)
        self.v = np.array(velocity, dtype=float)
        self.history_x = [self.x.copy()]
        self.history_v = [self.v.copy()]

    def apply_forces(self, forces: list[np.ndarray], dt: float) -> None:
        a = sum(forces) / self.mass
        self.v = self.v + a * dt
        self.x = self.x + self.v * dt
        self.history_x.append(self.x.copy())
        self.history_v.append(self.v.copy())


def launch_experiment(speed: float = 15.0, wind: float = 0.0, n: int = 80) -> np.ndarray:
    """Ranges of ``n`` launch angles from 5 to 85 degrees (the chapter's experiment)."""
    out = []
    for deg in np.linspace(5, 85, n):
        th = np.radians(deg)
        p = ChapterParticle(1.0, [0.0, 0.0], [speed * np.cos(th), speed * np.sin(th)])
        for _ in range(2000):
            if p.x[1] < 0 and len(p.history_x) > 5:
                break
            p.apply_forces([np.array([wind, -9.81])], 0.02)
        out.append(p.x[0])
    return np.asarray(out)
