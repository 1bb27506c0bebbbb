"""The chapter's problems, built and run through the public API (no figures)."""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np

from ..boundaries import Box
from ..engine import simulate
from ..events import Plane
from ..forces import Constant, Force, Spring, UniformGravity
from ..result import Result
from ..system import System

__all__ = ["G", "ball", "fan", "launch", "optimum", "oscillator", "projectile"]

#: Gravitational acceleration of the chapter (m/s²).
G = 9.81


def _gravity_and_wind(wind: float) -> list[Force]:
    forces: list[Force] = [UniformGravity([0.0, -G], name="gravity")]
    if wind:
        forces.append(Constant([wind, 0.0], name="wind"))
    return forces


def launch(
    deg: float, speed: float, wind: float, method: str, dt: float, locate: Literal["exact", "step"]
) -> Result:
    """One 1 kg shot at ``deg`` degrees and ``speed`` m/s, to the ground."""
    s = System(2)
    th = math.radians(deg)
    s.add_particle("shot", 1.0, [0.0, 0.0], [speed * math.cos(th), speed * math.sin(th)])
    return simulate(
        s,
        _gravity_and_wind(wind),
        method=method,
        dt=dt,
        max_steps=100_000,
        events=[Plane("ground", "y", 0.0, "down", terminal=True, locate=locate)],
    )


def fan(speed: float, wind: float, angles_deg: np.ndarray) -> np.ndarray:
    """The chapter's experiment as one system: every angle at once, frozen on
    landing; the ranges, shape ``(len(angles_deg),)``."""
    s = System(2)
    th = np.radians(angles_deg)
    v = speed * np.stack([np.cos(th), np.sin(th)], axis=1)
    s.add_particles(np.zeros_like(v), v, np.ones(len(th)), [f"shot[{i}]" for i in range(len(th))])
    r = simulate(
        s,
        _gravity_and_wind(wind),
        method="euler-cromer",
        dt=0.02,
        max_steps=2000,
        events=[Plane("ground", "y", 0.0, "down", freeze=True, locate="step")],
    )
    return np.asarray(r.x[-1, :, 0])


def optimum(speed: float, wind: float) -> tuple[float, float, int]:
    """Best angle (deg), its range (m) and the evaluations a bounded scalar
    optimiser took on the exactly located range."""
    from scipy.optimize import minimize_scalar

    calls = 0

    def neg_range(deg: float) -> float:
        nonlocal calls
        calls += 1
        return -float(launch(deg, speed, wind, "verlet", 0.02, "exact").x[-1, 0, 0])

    opt = minimize_scalar(neg_range, bounds=(20.0, 70.0), method="bounded", options={"xatol": 1e-9})
    return float(opt.x), float(-opt.fun), calls


def projectile(method: str, locate: Literal["exact", "step"]) -> Result:
    """The chapter's projectile (8, 12) m/s under gravity and a 0.5 N wind, to the
    ground."""
    s = System(2)
    s.add_particle("ball", 1.0, [0.0, 0.0], [8.0, 12.0])
    forces = [UniformGravity([0.0, -G], name="gravity"), Constant([0.5, 0.0], name="wind")]
    return simulate(
        s,
        forces,
        method=method,
        dt=0.05,
        max_steps=10_000,
        rtol=1e-10,
        atol=1e-12,
        events=[Plane("ground", "y", 0.0, "down", terminal=True, locate=locate)],
    )


def ball(resolve: str, method: str, e: float) -> Result:
    """The bouncing ball in the chapter's box, restitution ``e``, 600 steps."""
    s = System(2)
    s.add_particle("ball", 1.0, [0.0, 5.0], [3.5, 4.0])
    return simulate(
        s,
        [UniformGravity([0.0, -G], name="gravity")],
        method=method,
        dt=0.03,
        max_steps=600,
        boundary=Box([-5.0, 0.0], [5.0, 8.0], e, resolve),
    )


def oscillator(method: str, dt: float, t_end: float, **kw: Any) -> Result:
    """A 1 kg bob on a 1 N/m spring from x = 1 m at rest."""
    s = System(1)
    s.add_particle("bob", 1.0, [1.0], [0.0])
    return simulate(
        s,
        [Spring(1.0, particle="bob", anchor=[0.0], name="spring")],
        method=method,
        dt=dt,
        t_end=t_end,
        **kw,
    )
