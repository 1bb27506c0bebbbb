"""The one-call entry point: :func:`simulate` builds a Problem and executes it."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Unpack

from ..forces import Force
from ..result import Result
from ..system import System
from .executors import Engine, choose_engine, execute
from .problem import Problem, RunOptions

__all__ = ["simulate"]


def simulate(
    system: System,
    forces: Sequence[Force] = (),
    *,
    engine: Engine = "auto",
    progress: Callable[[float], None] | None = None,
    **options: Unpack[RunOptions],
) -> Result:
    """Integrate a system of point masses.

    The parameters after ``forces`` are keywords; those but ``engine`` and
    ``progress`` are :class:`~vecmech.engine.problem.RunOptions`, the one set that
    :meth:`~vecmech.Problem.build` and scenario files share.

    Parameters
    ----------
    system : System
        Initial state; it is not modified.
    forces : sequence of Force
        Superposed forces.
    method : str or Integrator
        ``euler``, ``euler-cromer``, ``verlet``, ``forest-ruth``, ``rk4``, ``rk45``
        or ``ias15``.
    dt : float
        Step (s); for ``rk45`` and ``ias15`` the first trial step.
    t_end : float, optional
        End time (s). At least one of ``t_end`` and ``max_steps`` is required;
        the run completes at whichever comes first.
    max_steps : int, optional
    events : sequence of Plane
    boundary : Box, optional
    collisions : Collisions, optional
        Contacts between the particles that have a radius (the numpy driver).
    constraints : sequence of Constraint
        Rods, strings, pulleys and surfaces (the numpy driver, with a splitting
        method: see :mod:`vecmech.constraints`); each one's tension or normal
        force is in ``Result.tension`` and its work in the ledger under its name.
    record_every : int
        Record every n-th step; the initial and final states are always recorded.
    rtol, atol : float
        Tolerances of ``rk45``.
    epsilon : float
        The step-size parameter of ``ias15`` (see :class:`vecmech.IAS15`).
    progress : callable, optional
        Called now and then with the fraction of the run done (0 to 1), for a
        progress bar; it must not raise.
    record : {"steps", "ends"}
        ``steps`` records every ``record_every``-th step; ``ends`` only the initial
        and final states (events and contacts are kept either way), so a large
        batch allocates no trajectory.
    max_energy_error : float, optional
        Stop with a :class:`SimulationError` as soon as the integrator's own
        energy error, ``|ΔKE − Σ work − boundary work|`` over the energy scale
        ``max(|E0|, largest kinetic energy so far)``, passes this (checked every
        step). Energy that drag, damping or walls really take is not an error and
        never trips it.
    max_energy_drift : float, optional
        The older name of ``max_energy_error`` (same meaning); give one of them.
    timeout : float, optional
        Wall-clock bound (s) on the run; passing it is a :class:`SimulationError`.
    engine : {"auto", "numpy", "compiled"}
        ``auto`` runs large batches of independent particles under fields (uniform
        gravity, constant, drag, Lorentz; freezing events) in one compiled loop, and
        everything else with the numpy driver; ``numpy`` always uses the driver,
        ``compiled`` the compiled loop whenever the problem allows (the two agree
        to rounding; these are for checking one against the other). See
        :func:`vecmech.engine.choose_engine`.

    Returns
    -------
    Result

    Raises
    ------
    ValidationError
        Invalid input, before any step is taken.
    SimulationError
        A non-finite state or a step size collapse; ``err.result`` holds what was
        recorded up to the last good state.
    """
    problem = Problem.build(system, forces, **options)
    choose_engine(problem, engine)  # an unknown engine fails before any step
    return execute(problem, engine, progress=progress)
