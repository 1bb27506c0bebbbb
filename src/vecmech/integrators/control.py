"""Step-size control, apart from the methods it steers (as diffrax separates solver
and controller): the next step from the last one's scaled error."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ErrorController"]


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
