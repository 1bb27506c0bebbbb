"""Exceptions raised by vecmech.

Bad input is a :class:`ValidationError` (a ``ValueError``) that names the field
and says what would be valid; a run that goes wrong is a :class:`SimulationError`
that says when (time, step) and where (particle). A clean stop such as a terminal
event is not an exception: it is ``Result.status``.
"""

from __future__ import annotations

__all__ = ["SimulationError", "ValidationError"]


class ValidationError(ValueError):
    """Invalid input: a field, a value and what would be valid.

    Attributes
    ----------
    field : str
        Dotted path of the offending field, such as ``particles[2].mass``
        (empty when the problem is not tied to one field).
    """

    #: Messages are cut to this many characters: one line, never an echo of a
    #: whole input.
    MAX_LENGTH = 400

    def __init__(self, field: str, message: str) -> None:
        if len(message) > self.MAX_LENGTH:
            message = message[: self.MAX_LENGTH - 3] + "..."
        message = message.replace("\n", " ")
        self.field = field
        self.reason = message
        super().__init__(f"{field}: {message}" if field else message)


class SimulationError(RuntimeError):
    """A run that cannot go on (for example a non-finite state).

    Attributes
    ----------
    t : float
        Simulated time of the last good state.
    step : int
        Number of completed steps.
    particle : str or None
        Name of the particle concerned, when one is.
    result : Result or None
        Everything recorded before the failure.
    """

    def __init__(self, message: str, *, t: float, step: int, particle: str | None = None) -> None:
        self.t = t
        self.step = step
        self.particle = particle
        self.result: object | None = None
        where = f" (particle {particle!r})" if particle is not None else ""
        super().__init__(f"{message} at t = {t:.9g} s, step {step}{where}")
