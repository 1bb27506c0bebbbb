"""What the command prints: error lines, the progress bar, the summary table."""

from __future__ import annotations

import math
import sys
from contextlib import AbstractContextManager, nullcontext
from typing import Any


def fail(message: str, code: int) -> int:
    sys.stderr.write(f"vecmech: error: {message}\n")
    return code


def note(message: str) -> None:
    """A line of news on stderr (as ``vecmech: ...``)."""
    sys.stderr.write(f"vecmech: {message}\n")
    sys.stderr.flush()


def compile_notes(quiet: bool) -> AbstractContextManager[None]:
    """A block in which a kernel that compiles says so on stderr (not with
    ``quiet``); see :func:`vecmech.kernels.notice.announcing`."""
    if quiet:
        return nullcontext()
    from ..kernels.notice import announcing  # (imports numba: compiled runs only)

    return announcing(note)


class Progress:
    """A progress bar on stderr, only when stderr is a terminal."""

    def __init__(self, enabled: bool) -> None:
        self.bar: Any = None
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            self.bar = tqdm(
                total=1000,
                unit="‰",
                leave=False,
                file=sys.stderr,
                bar_format="{l_bar}{bar}| {elapsed}<{remaining}",
            )

    def __call__(self, fraction: float) -> None:
        if self.bar is not None:
            self.bar.update(int(1000 * fraction) - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def plural(n: int, word: str) -> str:
    """``1 contact``, ``2 contacts``."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


#: A printed number below this fraction of its scale (the largest of its kind on
#: the screen) is rounding, and printed as 0.
ROUNDING = 1e-12


def _fmt(v: Any, scale: float = 0.0) -> str:
    """A number, or a vector as ``(x, y)``; ``None`` as ``-``; a number below
    :data:`ROUNDING` of ``scale`` as 0."""
    if v is None:
        return "-"
    if isinstance(v, list):
        return "(" + ", ".join(_fmt(x, scale) for x in v) + ")"
    if isinstance(v, float):
        return "0" if abs(v) < ROUNDING * scale else f"{v:.6g}"
    return str(v)


def _scale(vectors: list[Any]) -> float:
    """The largest finite component of some vectors (``None`` entries aside)."""
    values = [abs(c) for vec in vectors for c in vec or () if c is not None and math.isfinite(c)]
    return max(values, default=0.0)


def print_summary(s: dict[str, Any]) -> None:
    w = sys.stdout.write
    w(f"{s['status']}: {s['message']}\n")
    w(
        f"  method {s['method']} ({s['engine']} engine), {s['steps']} steps, "
        f"{s['nfev']} force evaluations, {s['recorded_points']} recorded points, "
        f"t = {_fmt(s['t'])} s\n"
    )
    _print_particles(s["particles"])
    en = s["energy"]
    parts = [
        f"{key} {_fmt(en[key]['initial'])} -> {_fmt(en[key]['final'])}"
        for key in ("kinetic", "potential", "total")
    ]
    w(f"  energy (J): {', '.join(parts)} (change {_fmt(en['change'])})\n")
    err = en["numerical_error"]
    w(
        f"  numerical energy error (J): max {_fmt(err['max'])}, final {_fmt(err['final'])}; "
        f"{_fmt(err['max_relative'])} of the energy scale {_fmt(err['scale'])}\n"
    )
    scale = err["scale"]  # (work below 1e-12 of the energy scale is rounding: 0)
    works = ", ".join(f"{k} {_fmt(v, scale)}" for k, v in s["work"].items()) or "no forces"
    collided = f"; collisions {_fmt(s['collision_work'], scale)}" if "collision_work" in s else ""
    w(f"  work (J): {works}; walls {_fmt(s['boundary_work'], scale)}{collided}\n")
    for name, T in s.get("tension", {}).items():
        word = T.get("force", "tension")
        w(f"  {word} of {name} (N): {_fmt(T['initial'])} -> {_fmt(T['final'])}, "
          f"from {_fmt(T['min'])} to {_fmt(T['max'])}\n")  # fmt: skip
    _print_events(s["events"])
    contacts = s["contacts"]
    if isinstance(contacts, dict):
        last = contacts["t"]["max"]
        w(f"  {plural(contacts['count'], 'wall contact')}, last at t = {_fmt(last)} s\n")
    elif contacts:
        last = contacts[-1]["t"]
        w(f"  {plural(len(contacts), 'wall contact')}, last at t = {_fmt(last)} s\n")
    collisions = s.get("collisions")
    if isinstance(collisions, dict):
        last = collisions["t"]["max"]
        w(f"  {plural(collisions['count'], 'collision')}, last at t = {_fmt(last)} s\n")
    elif collisions:
        last = collisions[-1]["t"]
        w(f"  {plural(len(collisions), 'collision')}, last at t = {_fmt(last)} s\n")


def _print_particles(parts: Any) -> None:
    w = sys.stdout.write
    if isinstance(parts, dict):  # a summarised many
        pos, vel = parts["position"], parts["velocity"]
        w(
            f"  {parts['count']} particles, final x from {_fmt(pos['min'])} to "
            f"{_fmt(pos['max'])} m (median {_fmt(pos['median'])}), v from "
            f"{_fmt(vel['min'])} to {_fmt(vel['max'])} m/s\n"
        )
        return
    shown = parts[:10]
    width = max(len(p["name"]) for p in shown)
    xs, vs = _scale([p["position"] for p in parts]), _scale([p["velocity"] for p in parts])
    for p in shown:
        x, v = _fmt(p["position"], xs), _fmt(p["velocity"], vs)
        w(f"  {p['name']:<{width}}  x = {x} m   v = {v} m/s\n")
    if len(parts) > len(shown):
        w(f"  ... and {len(parts) - len(shown)} more particles\n")


def _print_events(events: Any) -> None:
    w = sys.stdout.write
    if isinstance(events, dict):  # a summarised many
        for name, ev in events["by_event"].items():
            t = ev["t"]
            w(
                f"  event {name}: {plural(ev['count'], 'time')}, t from {_fmt(t['min'])} to "
                f"{_fmt(t['max'])} s (median {_fmt(t['median'])})\n"
            )
        return
    for ev in events[:10]:
        w(
            f"  event {ev['name']} ({ev['particle']}, {ev['direction']}) at t = {_fmt(ev['t'])} s, "
            f"x = {_fmt(ev['position'])} m\n"
        )
    if len(events) > 10:
        w(f"  ... and {len(events) - 10} more\n")
