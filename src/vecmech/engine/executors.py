"""Which executor runs a :class:`~.problem.Problem`, and running it there.

The one rule (:func:`choose_engine`), used by :func:`vecmech.simulate`, the
command line and sweeps: a compiled executor takes what it can (the per-particle
executor, :mod:`.fan`, independent particles; the whole-system executor,
:mod:`.bodies`, a few bodies under their mutual gravity or a box by the clamp
rule; the gas, :mod:`.gas`, colliding spheres in free flight in a box), with
``engine="auto"``
only runs large enough to pay for it, and never a run with an energy guard or a
timeout (it has no steps to watch); the numpy driver (:mod:`.driver`) runs
everything.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Literal

import numpy as np

from ..errors import ValidationError
from ..result import Result
from . import free_body
from .driver import Run
from .problem import Problem
from .trust import warnings_of
from .watch import watched

__all__ = ["ENGINES", "Engine", "choose_engine", "execute"]

Engine = Literal["auto", "numpy", "compiled"]
ENGINES: tuple[str, ...] = ("auto", "numpy", "compiled")
_STOPPED_BEFORE = "interrupted before the run started: only the initial state is kept"
_STOPPED_COMPILING = "interrupted while its kernel was compiling: only the initial state is kept"
_STOPPED = (
    "interrupted during the compiled run: a compiled batch keeps no state "
    "between its start and its end, so only the initial state is kept"
)


def choose_engine(problem: Problem, engine: Engine = "auto") -> str:
    """``"compiled"`` (the per-particle executor) or ``"numpy"`` (the driver).

    ``engine="numpy"`` always gives the driver, ``"compiled"`` the compiled
    executor whenever the problem allows (for checking one against the other:
    they give the same bits, but for the compiled gas's order of simultaneous
    contacts and the last bits of the drags' and the walls' work over many
    particles, summed in another order)."""
    if engine not in ENGINES:
        raise ValidationError("engine", f"must be 'auto', 'numpy' or 'compiled', got {engine!r}")
    if engine == "numpy" or problem.max_energy_error is not None or problem.timeout is not None:
        return "numpy"
    return "compiled" if _compiled_executor(problem, engine) is not None else "numpy"


def _compiled_executor(problem: Problem, engine: Engine) -> str | None:
    """``"fan"``, ``"bodies"`` or ``"gas"``: the compiled executor that takes ``problem``."""
    from . import bodies, fan, gas

    if problem.constraints is not None:  # (the numpy driver alone holds them)
        return None
    if fan.eligible(problem) and (engine == "compiled" or fan.worthwhile(problem)):
        return "fan"
    if bodies.eligible(problem) and (engine == "compiled" or bodies.worthwhile(problem)):
        return "bodies"
    if gas.eligible(problem) and (engine == "compiled" or gas.worthwhile(problem)):
        return "gas"
    return None


def execute(
    problem: Problem,
    engine: Engine = "auto",
    *,
    progress: Callable[[float], None] | None = None,
    step_hook: Callable[[Run], bool] | None = None,
    stop_requested: Callable[[], bool] | None = None,
) -> Result:
    """Run ``problem`` to its end on the executor :func:`choose_engine` picks;
    ``Result.engine`` says which ran.

    ``step_hook`` (the driver only) is called after every step with the
    :class:`Run`; ``stop_requested`` (the compiled executors) is polled every
    20 ms, a kernel that is still compiling included. A run stopped
    either way ends with status ``interrupted``.
    """
    if stop_requested is not None and stop_requested():
        return Run(problem).stopped_at_start(_STOPPED_BEFORE)
    if choose_engine(problem, engine) == "compiled":
        run = partial(_compiled, problem, engine, progress, stop_requested)
        if stop_requested is None:
            res = run()
        else:
            from ..kernels.notice import compiling, counting_compiles  # (imports numba)

            with counting_compiles():
                ended, out = watched(run, stop_requested, grace=STOP_GRACE, abandon=compiling)
            if not ended or out is None:
                return Run(problem).stopped_at_start(_STOPPED_COMPILING)
            res = out
        if isinstance(res, Result):
            if progress is not None:
                progress(1.0)
            res.check_with(partial(warnings_of, problem))
            free_body.attach(res, problem)
            return res
        if res == "stopped":
            return Run(problem).stopped_at_start(_STOPPED)
        # a state or an energy went non-finite: the driver finds where and says so
    return Run(problem, progress, step_hook).run()


#: How long a stop request waits for a compiled executor to end (each polls it
#: between its kernel's calls); past it, one that is compiling its kernel is not
#: waited for (and one that is running is, to keep what it computed).
STOP_GRACE = 1.0


def _compiled(
    problem: Problem,
    engine: Engine,
    progress: Callable[[float], None] | None,
    stop_requested: Callable[[], bool] | None,
) -> Result | str:
    """The compiled executor's result; ``"stopped"`` if asked to stop before it kept
    anything, ``"non-finite"`` if a state or an energy is not finite."""
    from . import bodies, fan, gas

    with np.errstate(over="ignore", invalid="ignore"):  # checked just below
        which = _compiled_executor(problem, engine)
        if which == "bodies":
            return bodies.run_bodies(problem, progress, stop_requested)
        if which == "gas":
            return gas.run_gas(problem, progress, stop_requested)
        res = fan.run_fan(problem, stop_requested=stop_requested)
    if res is None:
        return "stopped"
    finite = np.isfinite(res.x[-1]).all() and np.isfinite(res.v[-1]).all()
    if finite and np.isfinite(res.kinetic).all() and np.isfinite(res.potential).all():
        return res
    return "non-finite"
