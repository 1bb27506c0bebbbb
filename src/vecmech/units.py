"""Physical quantities in scenario files: plain SI numbers or strings with units.

``"15 m/s"``, ``"45 deg"``, ``"50 ms"`` and ``"1 g"`` are converted to SI (angles
to radians). The common forms (a number, then SI units with a prefix, ``min``,
``h``, ``deg`` or ``rad``, multiplied, and at most one unit after a ``/``) are read
from a small table here, to the same bits as pint gives (tested); anything else,
and every error, goes to pint, whose registry is built on first need only. So a
scenario with plain numbers or common units never imports pint (0.2 s).
"""

from __future__ import annotations

import math
import re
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
    "charge": ("[current] * [time]", "C"),
    "coulomb_constant": ("[mass] * [length] ** 3 / [current] ** 2 / [time] ** 4", "N m^2/C^2"),
    "electric_field": ("[mass] * [length] / [current] / [time] ** 3", "V/m"),
    "magnetic_field": ("[mass] / [current] / [time] ** 2", "T"),
    "angle": ("", "rad"),
    "dimensionless": ("", "1"),
}


@lru_cache(maxsize=1)
def _registry() -> Any:
    import pint

    return pint.UnitRegistry()


# Unit -> (factor to SI, exponents of kg, m, s, rad). Factors are those pint uses.
_BASE: dict[str, tuple[float, tuple[int, int, int, int]]] = {
    "g": (1e-3, (1, 0, 0, 0)),
    "t": (1e3, (1, 0, 0, 0)),
    "m": (1.0, (0, 1, 0, 0)),
    "s": (1.0, (0, 0, 1, 0)),
    "min": (60.0, (0, 0, 1, 0)),
    "h": (3600.0, (0, 0, 1, 0)),
    "N": (1.0, (1, 1, -2, 0)),
    "J": (1.0, (1, 2, -2, 0)),
    "W": (1.0, (1, 2, -3, 0)),
    "rad": (1.0, (0, 0, 0, 1)),
    "deg": (math.pi / 180, (0, 0, 0, 1)),
}
_PREFIXES = {"n": 1e-9, "u": 1e-6, "µ": 1e-6, "m": 1e-3, "c": 1e-2, "k": 1e3, "M": 1e6}
_PREFIXED = ("g", "m", "s", "N", "J", "W", "rad")
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_FACTOR = r"(µ?[A-Za-z]+)(?:(?:\^|\*\*)([1-3]))?"
_SIMPLE = re.compile(
    rf"^\s*(?P<mag>{_NUMBER})\s*(?P<num>{_FACTOR}(?:\s*[* ]\s*{_FACTOR})*)?"
    rf"(?:\s*/\s*(?P<den>{_FACTOR}))?\s*$"
)
_ONE_FACTOR = re.compile(_FACTOR)
#: pint's dimensionality of each kind, as exponents of kg, m, s (angles: rad).
_KIND_DIMS: dict[str, tuple[int, int, int, int]] = {
    "mass": (1, 0, 0, 0),
    "length": (0, 1, 0, 0),
    "time": (0, 0, 1, 0),
    "velocity": (0, 1, -1, 0),
    "acceleration": (0, 1, -2, 0),
    "force": (1, 1, -2, 0),
    "linear_drag": (1, 0, -1, 0),
    "quadratic_drag": (1, -1, 0, 0),
    "stiffness": (1, 0, -2, 0),
    "angle": (0, 0, 0, 1),
}


def _unit(token: str) -> tuple[float, tuple[int, int, int, int]] | None:
    if token in _BASE:
        return _BASE[token]
    for prefix, scale in _PREFIXES.items():
        base = token[len(prefix) :]
        if token.startswith(prefix) and base in _PREFIXED:
            factor, dims = _BASE[base]
            return scale * factor, dims
    return None


def _simple_si(text: str, kind: str) -> float | None:
    """The SI value of a common quantity string of the right kind, or None (then pint
    decides, and words any error)."""
    want = _KIND_DIMS.get(kind)
    m = _SIMPLE.match(text)
    if want is None or m is None:
        return None
    magnitude = float(m["mag"])
    factor, dims = 1.0, [0, 0, 0, 0]
    numerator = _ONE_FACTOR.findall(m["num"] or "")
    denominator = _ONE_FACTOR.findall(m["den"] or "")
    for sign, factors in ((1, numerator), (-1, denominator)):
        for token, power in factors:
            unit = _unit(token)
            if unit is None:
                return None
            p = int(power or 1)
            f = unit[0] ** p
            factor = factor * f if sign > 0 else factor / f
            for k in range(4):
                dims[k] += sign * p * unit[1][k]
    if tuple(dims) != want or (kind == "angle" and not numerator):
        return None
    return magnitude * factor if factor != 1.0 else magnitude


def show(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to ``limit`` characters: messages stay one short line."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def to_si(value: Any, kind: str) -> float:
    """Convert a number or a quantity string to a float in SI units (see
    :func:`_to_si`); every failure is a ``ValueError`` with a one-line message."""
    try:
        return _to_si(value, kind)
    except ValueError:
        raise
    except (ArithmeticError, RecursionError, TypeError, SyntaxError, LookupError) as exc:
        # int literals past float range, "5 kg**1000", "(((" (tokenize's error is
        # a SyntaxError-like Exception subclass), and what pint raises on them
        what = type(exc).__name__
        raise ValueError(f"cannot read {show(value)} as a quantity ({what})") from None
    except Exception as exc:  # tokenize.TokenError is a plain Exception
        if type(exc).__name__ != "TokenError":
            raise
        raise ValueError(f"cannot read {show(value)} as a quantity (unbalanced brackets)") from None


def _to_si(value: Any, kind: str) -> float:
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
        raise ValueError(f"expected a number or a quantity in {si}, got {show(value)}")
    if isinstance(value, int | float):
        if kind == "angle":
            raise ValueError(
                f'an angle needs a unit: write "{value} deg" (or "{value} rad"), got {show(value)}'
            )
        return float(value)
    if not isinstance(value, str):
        raise ValueError(f"expected a number or a quantity string in {si}, got {show(value)}")
    fast = _simple_si(value, kind)
    if fast is not None and math.isfinite(fast):
        return fast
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
        raise ValueError(f"cannot read {show(value)} as a quantity ({show(str(exc))})") from None
    if not hasattr(q, "units"):
        raise ValueError(f"cannot read {show(value)} as a quantity")
    if kind in ("angle", "dimensionless"):
        if not q.dimensionless:
            what = "an angle" if kind == "angle" else "a number"
            raise ValueError(f"{show(value)} is not {what}")
        if kind == "angle" and q.unitless:
            raise ValueError(f'an angle needs a unit: write "{q.magnitude} deg", got {show(value)}')
        return float(q.to("radian").magnitude if kind == "angle" else q.to("").magnitude)
    if q.unitless:
        return float(q.magnitude)
    if not q.check(dim):
        raise ValueError(
            f"{show(value)} has the wrong dimension: expected {si} ({dim}), got {q.dimensionality}"
        )
    return float(q.to_base_units().magnitude)
