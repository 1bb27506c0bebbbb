"""Running a problem: the :class:`Problem`, its executors and the choice between them.

Data flow: :meth:`Problem.build` validates and binds a run's inputs;
:func:`choose_engine` picks the executor; :func:`execute` runs it there, either
the numpy driver (:class:`Run`, :mod:`.driver`, with its :mod:`.ledger`,
:mod:`.recorder`, :mod:`.walls` and :mod:`.locate`), the compiled per-particle
executor (:mod:`.fan`) or the compiled coupled-bodies executor (:mod:`.bodies`),
both over :mod:`vecmech.kernels`. :func:`simulate` is the
three in one call.
"""

from __future__ import annotations

from .driver import Run
from .executors import ENGINES, Engine, choose_engine, execute
from .problem import MAX_IMPLIED_STEPS, Problem
from .simulation import simulate

__all__ = [
    "ENGINES",
    "MAX_IMPLIED_STEPS",
    "Engine",
    "Problem",
    "Run",
    "choose_engine",
    "execute",
    "simulate",
]
