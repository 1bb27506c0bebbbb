"""Physical quantities in scenario files: plain SI numbers or strings with units.

``"15 m/s"``, ``"45 deg"``, ``"50 ms"`` and ``"1 g"`` are parsed with pint and
converted to SI (angles to radians). The unit registry is created on first use
only, so files with plain numbers never pay for it.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

__all__ = ["DIMENSIONS", "to_si"]

#: Expected dimension of each kind of field, as pint dimensionality strings.
DIMENSIONS: dict[str, tuple[str, str]] = {
    # kind: (pint dimensionality, SI unit shown in messages)
    "mass": ("[mass]", "kg"),
    "length": ("[length]", "m"),
    "time": ("[time]", "s"),
    "velocity": ("[length] / [time]", "m/s"),
    "acceleration": ("[length] / [time] ** 2", "m/s^2"),
    "force": ("[mass] * [length] / [time] ** 2", "N"),
    "linear_drag": ("[mass] / [time]", "kg/s"),
    "quadratic_drag": ("[mass] / [length]", "kg/m"),
    "stiffness": ("[mass] / [time] ** 2", "N/m"),
    "gravitational_constant": ("[length] ** 3 / [mass] / [time] ** 2", "m^3/(kg s^2)"),
    "angle": ("", "rad"),
    "dimensionless": ("", "1"),
}


@lru_cache(maxsize=1)
def _registry() -> Any:
    import pint

    return pint.UnitRegistry()


def to_si(value: Any, kind: str) -> float:
    """Convert a number or a quantity string to a float in SI units.

    Parameters
    ----------
    value : float, int or str
        A plain number is taken as SI, except for angles, which need a unit.
    kind : str
        A key of :data:`DIMENSIONS`.

    Raises
    ------
    ValueError
        With a message that says what was expected.
    """
    dim, si = DIMENSIONS[kind]
    if isinstance(value, bool):
        raise ValueError(f"expected a number or a quantity in {si}, got {value!r}")
    if isinstance(value, int | float):
        if kind == "angle":
            raise ValueError(
                f'an angle needs a unit: write "{value} deg" (or "{value} rad"), got {value!r}'
            )
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"expected a number or a quantity string in {si}, got {value!r}")
    import pint

    ureg = _registry()
    try:
        q = ureg.Quantity(value.strip())
    except (
        pint.errors.PintError,
        ValueError,
        TypeError,
        SyntaxError,
        AttributeError,
        KeyError,
        AssertionError,
        ZeroDivisionError,
    ) as exc:
        raise ValueError(f"cannot read {value!r} as a quantity ({exc})") from None
    if not hasattr(q, "units"):
        raise ValueError(f"cannot read {value!r} as a quantity")
    if kind in ("angle", "dimensionless"):
        if not q.dimensionless:
            raise ValueError(f"{value!r} is not {'an angle' if kind == 'angle' else 'a number'}")
        if kind == "angle" and q.unitless:
            raise ValueError(f'an angle needs a unit: write "{q.magnitude} deg", got {value!r}')
        return float(q.to("radian").magnitude if kind == "angle" else q.to("").magnitude)
    if q.unitless:
        return float(q.magnitude)
    if not q.check(dim):
        raise ValueError(
            f"{value!r} has the wrong dimension: expected {si} ({dim}), got {q.dimensionality}"
        )
    return float(q.to_base_units().magnitude)
