"""Step-size control, apart from the methods it steers (as diffrax separates solver
and controller): the next step from the last one's scaled error, and the one loop
of trial steps every adaptive executor runs."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

__all__ = ["ACCEPTED", "COLLAPSED", "STEP_FLOOR", "STOPPED", "ErrorController", "retry_loop"]

#: The smallest step an adaptive run tries, as a fraction of ``max(|t|, dt)``:
#: below it the step size has collapsed (the problem is too stiff or singular).
STEP_FLOOR = 1e-14
#: How :func:`retry_loop`'s loop ends: a step accepted, the step size collapsed,
#: or a trial that cannot go on (two bodies met).
ACCEPTED, COLLAPSED, STOPPED = 0, 1, 2


def retry_loop(trial: Any, resize: Any) -> Any:
    """The one loop of an adaptive method's trial steps, over an executor's two
    operations: ``trial(model, h)``, a trial step of size ``h`` (kept by the
    executor), returning its scaled error and whether it cannot go on; and
    ``resize(model, h, error)``, the step to try after one of size ``h`` with
    scaled error ``error``. The numpy driver makes it with its own, the compiled
    whole-system executor compiles it with its kernel's
    (:mod:`vecmech.kernels.radau`).

    ``accept(model, h, t, dt)`` tries steps from time ``t``, the first of size
    ``h``, each after a rejected one (scaled error above 1, or not finite: taken
    as 1e10) smaller by ``resize``, and returns ``(h, code, next)``: the last
    trial's size, :data:`ACCEPTED` (``next``: the step to try after it),
    :data:`STOPPED` or :data:`COLLAPSED` (``h`` below :data:`STEP_FLOOR`
    ``max(|t|, dt)``).
    """

    def accept(model, h, t, dt):  # type: ignore[no-untyped-def]
        while True:
            error, stop = trial(model, h)
            if stop:
                return h, STOPPED, h
            if math.isfinite(error) and error <= 1.0:
                return h, ACCEPTED, resize(model, h, error)
            h = resize(model, h, error if math.isfinite(error) else 1e10)
            if h < STEP_FLOOR * max(abs(t), dt):
                return h, COLLAPSED, h

    return accept


@dataclass(frozen=True)
class ErrorController:
    """The elementary controller ``h_new = h * clip(safety * err^(-1/order))``
    (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4), never growing after a
    rejected step.

    Attributes
    ----------
    order : int
        The order of the embedded estimate's solution (5 for Dormand-Prince).
    safety, min_factor, max_factor : float
    """

    order: int
    safety: float = 0.9
    min_factor: float = 0.2
    max_factor: float = 10.0

    def next_step(self, h: float, error: float) -> float:
        """Step size to try after a step of size ``h`` with scaled error ``error``
        (accepted when ``error <= 1``)."""
        if error == 0.0:
            return h * self.max_factor
        factor = self.safety * error ** (-1.0 / self.order)
        if error > 1.0:
            factor = min(factor, 1.0)
        return float(h * min(self.max_factor, max(self.min_factor, factor)))
