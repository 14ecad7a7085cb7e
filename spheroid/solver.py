"""Growth integration of the spheroid: method of lines with the elastic solve inside the RHS.

The ODE state is ``y = (log gamma_R, log gamma_theta)`` per cell (log-growth variables: a cell can
be resorbed, ``|G| -> 0``, or grow without bound without overflow). Every evaluation of
``dy/dt`` solves the elastic equilibrium (:mod:`spheroid.elastic`) warm-started from the previous
evaluation. Implicit integrators get the exact Jacobian by the implicit-function theorem,

.. math:: \\frac{dF}{dy} = F_y - F_z\\, E_z^{-1} E_y ,

with one banded factorisation and ``2N`` banded solves. The driver steps a
:class:`scipy.integrate.OdeSolver` one step at a time, checks the terminal conditions of
:mod:`spheroid.outcome` after every step, and records the state (thinned to at most
``max_records``).

Time is the time of the tensor growth law; with ``sigma* = 0`` and a uniform start the volume
follows the homogeneous-sphere ODE ``d log|G|/dt = 3 (mu + chi h + c_hat)`` exactly
(DESIGN.md, point 3; ``tests/test_spheroid_dynamics.py``).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_banded

from .dae import BDFDAE
from .discretization import Discretization, Grid, SpheroidParameters
from .elastic import Equilibrium, EquilibriumSolver
from symbolic.errors import (ATOL_MIN, ParameterError, SolverError, check_instance, check_int,
                             check_real, check_seed)
from .initial import initial_growth
from .outcome import OutcomeOptions, classify_state
from .limits import check_homogeneous_load
from .methods import IMPLICIT_METHODS, METHODS
from .observers import notify_run
from .presets import preset

__all__ = ["METHODS", "GrowthSystem", "SolverStats", "simulate"]

_IMPLICIT = set(IMPLICIT_METHODS)
#: steps taken on the nested formulation after BDF-DAE meets a fold, before returning to it
_DETOUR_STEPS = 20
#: first step of that detour (scipy's own choice probes a far state whose equilibrium may fail)
_DETOUR_FIRST_STEP = 1e-4


class GrowthSystem:
    """``dy/dt = F(y)`` of the discrete spheroid, with a warm-started elastic solve.

    Attributes
    ----------
    nfev, njev : right-hand-side and Jacobian evaluations.
    solver : the elastic :class:`EquilibriumSolver` (counts Newton iterations).
    """

    def __init__(self, disc: Discretization, solver: EquilibriumSolver | None = None):
        self.disc = disc
        self.solver = solver or EquilibriumSolver(disc)
        self.nfev = 0
        self.njev = 0
        self._z: np.ndarray | None = None
        self._y: np.ndarray | None = None
        self._last: Equilibrium | None = None

    def equilibrium(self, y: np.ndarray) -> Equilibrium:
        """Elastic equilibrium at ``y``, warm-started from the last one computed (and returned
        as is when ``y`` is that same state)."""
        if self._last is not None and np.array_equal(y, self._y):
            return self._last
        eq = self.solver.solve(y, self._z, self._y)
        self._z, self._y, self._last = eq.z, y.copy(), eq
        return eq

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        self.nfev += 1
        return self.disc.rates(self.equilibrium(y).lin)

    def jac(self, t: float, y: np.ndarray) -> np.ndarray:
        self.njev += 1
        lin = self.equilibrium(y).lin
        f_y, f_z = self.disc.rate_jacobians(lin)
        e_y = self.disc.residual_growth_jacobian(lin)
        dz_dy = solve_banded((self.disc.LOWER, self.disc.UPPER), self.disc.jacobian_banded(lin),
                             e_y, check_finite=False)
        return f_y - f_z @ dz_dy


class _NestedStepper:
    """A scipy OdeSolver on the nested formulation, presenting ``step, t, y, z, lin, status``."""

    def __init__(self, method, system: GrowthSystem, t0, y0, t_end, rtol, atol,
                 first_step=None):
        from scipy import integrate

        kwargs = {"rtol": rtol, "atol": atol}
        if first_step is not None:  # skip scipy's probing of a far trial state
            kwargs["first_step"] = min(first_step, t_end - t0)
        if method in _IMPLICIT:
            kwargs["jac"] = system.jac
        self.system = system
        self.solver = getattr(integrate, method)(system.rhs, t0, y0, t_end, **kwargs)
        self.lin = system.equilibrium(y0).lin
        self.z = system._z

    def step(self) -> None:
        message = self.solver.step()
        if self.solver.status == "failed":
            raise SolverError(f"integrator failed at t = {self.solver.t:g}: {message}")
        eq = self.system.equilibrium(self.solver.y)
        self.lin, self.z = eq.lin, eq.z

    t = property(lambda self: self.solver.t)
    y = property(lambda self: self.solver.y)
    status = property(lambda self: self.solver.status)


@dataclass(frozen=True)
class SolverStats:
    """Work done by a run."""

    steps: int
    nfev: int
    njev: int
    newton_iterations: int
    elastic_solves: int
    seconds: float
    lu_factorizations: int = 0
    fallback_at: float | None = None

    @property
    def newton_per_solve(self) -> float:
        return self.newton_iterations / max(self.elastic_solves, 1)

    @property
    def newton_per_step(self) -> float:
        return self.newton_iterations / max(self.steps, 1)


def _progress_bar(t: float, t_end: float, start: float) -> None:
    width = 30
    done = int(width * min(t / t_end, 1.0))
    sys.stderr.write(f"\r[{'#' * done}{'.' * (width - done)}] t = {t:.4g} / {t_end:g}"
                     f"  {time.perf_counter() - start:.1f} s")
    sys.stderr.flush()


def simulate(params: SpheroidParameters | None = None, *, n: int | None = None,
             t_end: float = 100.0, g0: float = 1.0, noise: float = 0.0, seed: int | None = None,
             y0: np.ndarray | None = None, z0: np.ndarray | None = None,
             method: str = "BDF-DAE", rtol: float | None = None, atol: float | None = None,
             accuracy: str | None = None, outcome: OutcomeOptions | None = None,
             max_steps: int = 200_000, max_records: int = 2000, progress: bool = False,
             raise_on_failure: bool = False):
    """Simulate the growing spheroid until a terminal condition or ``t_end``.

    Parameters
    ----------
    params : physical parameters (default: the paper's Fig. 6 scenario).
    n : number of grid cells (``>= 8``; default from ``accuracy``).
    t_end : end time (time of the tensor growth law).
    g0, noise, seed : initial growth (see :func:`spheroid.initial.initial_growth`).
    y0 : explicit initial state ``(log gamma_R, log gamma_theta)`` per cell (overrides g0/noise).
    z0 : elastic state of ``y0`` (``SpheroidRun.z[-1]`` of the run that ended there), a warm
        start for continuing a run.
    method : integrator, one of :data:`METHODS`. The default, ``"BDF-DAE"``
        (:mod:`spheroid.dae`), integrates growth and equilibrium together; the others run scipy's
        integrators on the nested formulation. Implicit methods approach a stiff steady state
        cleanly; an explicit method runs at its stability limit there and leaves rates of about
        ``lambda_max * rtol`` (measured ``1e-5`` at ``rtol = 1e-6`` for ``sigma* = -0.4``), above
        the steady-state threshold.
    rtol, atol : integrator tolerances on the log-growth variables (default from ``accuracy``).
    accuracy : ``"fast"``, ``"default"`` (the default) or ``"accurate"``
        (:mod:`spheroid.presets`); explicit ``n``, ``rtol``, ``atol`` override it.
    outcome : thresholds of the terminal conditions (default: :class:`OutcomeOptions` with the
        steady-state threshold of ``accuracy``).
    max_steps : step limit (the run ends ``undecided`` beyond it).
    max_records : the stored states are thinned to at most this many.
    progress : draw a progress bar on stderr.
    raise_on_failure : raise :class:`SolverError` instead of returning an ``undecided`` run
        when the integrator or the elastic solve fails.

    Returns
    -------
    spheroid.result.SpheroidRun
    """
    call = dict(locals())  # the arguments, for the observers of spheroid.observers
    from .result import SpheroidRun

    params = SpheroidParameters() if params is None else params
    if not isinstance(params, SpheroidParameters):
        raise ParameterError("`params` must be a SpheroidParameters")
    check_homogeneous_load(params.kappa, params.load)
    settings = preset(accuracy)
    n = settings.n if n is None else n
    rtol = settings.rtol if rtol is None else rtol
    atol = settings.atol if atol is None else atol
    grid = Grid(n)
    t_end = check_real("t_end", t_end, lower=0.0, lower_open=True)
    rtol = check_real("rtol", rtol, lower=1e-13, upper=0.1)
    atol = check_real("atol", atol, lower=ATOL_MIN, upper=1.0)
    max_steps = check_int("max_steps", max_steps, lower=1)
    max_records = check_int("max_records", max_records, lower=2)
    check_seed("seed", seed)
    if method not in METHODS:
        raise ParameterError(f"`method` must be one of {', '.join(METHODS)}, got {method!r}")
    outcome = OutcomeOptions(steady_rate=settings.steady_rate) if outcome is None else outcome
    check_instance("outcome", outcome, OutcomeOptions)
    if y0 is None:
        y0 = initial_growth(grid, g0, noise, seed)
    else:
        try:
            y0 = np.array(y0, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"`y0` must be {2 * n} finite log-growth values") from None
        if y0.shape != (2 * n,) or not np.all(np.isfinite(y0)):
            raise ParameterError(f"`y0` must be {2 * n} finite log-growth values")

    disc = Discretization(grid, params)
    system = GrowthSystem(disc)
    if z0 is not None:
        try:
            z0 = np.array(z0, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"`z0` must be {2 * n} finite values") from None
        if z0.shape != (2 * n,) or not np.all(np.isfinite(z0)):
            raise ParameterError(f"`z0` must be {2 * n} finite values")
        system._z, system._y = z0, y0.copy()
    start = time.perf_counter()
    last_draw = -1.0
    first = system.equilibrium(y0)
    volume0 = float(np.exp(3.0 * first.z[-1]))
    if method == "BDF-DAE":
        stepper = BDFDAE(disc, 0.0, y0, first.z, t_end, rtol=rtol, atol=atol)
    else:
        stepper = _NestedStepper(method, system, 0.0, y0, t_end, rtol, atol)
    dae_counts = [0, 0, 0, 0]  # (nfev, njev, nlu, newton) of finished DAE segments
    fallback_at = None  # time of the first fold stepped over on the nested formulation
    detour_steps = 0  # steps left on the nested formulation before returning to BDF-DAE

    times, states, elastic = [0.0], [y0.copy()], [first.z.copy()]
    verdict_outcome, reason, steps = None, "", 0
    while verdict_outcome is None:
        if steps >= max_steps:
            verdict_outcome, reason = "undecided", f"step limit max_steps = {max_steps} reached"
            break
        try:
            stepper.step()
        except SolverError as exc:
            if isinstance(stepper, BDFDAE):
                # a fold of the equilibrium (module docstring of spheroid.dae): step over it on
                # the nested formulation, which re-solves the equilibrium on its new branch
                for i, count in enumerate((stepper.nfev, stepper.njev, stepper.nlu,
                                           stepper.newton_iterations)):
                    dae_counts[i] += count
                fallback_at = stepper.t if fallback_at is None else fallback_at
                system._z, system._y, system._last = stepper.z, stepper.y.copy(), None
                try:
                    stepper = _NestedStepper("BDF", system, stepper.t, stepper.y, t_end, rtol,
                                             atol, first_step=_DETOUR_FIRST_STEP)
                except SolverError as detour_failure:
                    if raise_on_failure:
                        raise
                    verdict_outcome = "undecided"
                    reason = f"solver failure: {exc}; stepping over it failed: {detour_failure}"
                    break
                detour_steps = _DETOUR_STEPS
                continue
            if raise_on_failure:
                raise
            verdict_outcome, reason = "undecided", f"solver failure: {exc}"
            break
        if method == "BDF-DAE" and not isinstance(stepper, BDFDAE):
            detour_steps -= 1
            if detour_steps <= 0 and stepper.status == "running":
                stepper = BDFDAE(disc, stepper.t, stepper.y, stepper.z, t_end, rtol=rtol,
                                 atol=atol)
        steps += 1
        lin = stepper.lin
        times.append(stepper.t)
        states.append(stepper.y.copy())
        elastic.append(stepper.z.copy())
        if len(times) > max_records:  # keep the first and last, thin the rest by half
            keep = list(range(0, len(times) - 1, 2)) + [len(times) - 1]
            times = [times[i] for i in keep]
            states = [states[i] for i in keep]
            elastic = [elastic[i] for i in keep]
        rates = disc.rates(lin).reshape(2, n)
        penalty, _ = disc.growth_penalty(lin.log_g)
        asymptotic = rates - penalty - 0.5 * params.chi  # chi h(inf) = -chi/2
        verdict = classify_state(float(np.exp(3.0 * lin.rho[-1])) / volume0, rates, lin.log_g,
                                 asymptotic, outcome)
        verdict_outcome, reason = verdict.outcome, verdict.reason
        if verdict_outcome is None and stepper.status == "finished":
            verdict_outcome, reason = "undecided", f"end time t_end = {t_end:g} reached"
        now = time.perf_counter()
        if progress and (now - last_draw > 0.5 or verdict_outcome is not None):
            _progress_bar(stepper.t, t_end, start)
            last_draw = now
    if progress:
        sys.stderr.write("\n")
    seconds = time.perf_counter() - start
    nfev, njev = system.nfev, system.njev
    newton, solves = system.solver.total_iterations, system.solver.solves
    if isinstance(stepper, BDFDAE):
        for i, count in enumerate((stepper.nfev, stepper.njev, stepper.nlu,
                                   stepper.newton_iterations)):
            dae_counts[i] += count
    nfev, njev, nlu = nfev + dae_counts[0], njev + dae_counts[1], dae_counts[2]
    newton += dae_counts[3]
    stats = SolverStats(steps, nfev, njev, newton, solves, seconds, nlu, fallback_at)
    run = SpheroidRun(params=params, grid=grid, method=method, rtol=rtol, atol=atol,
                      outcome_options=outcome, t=np.array(times), y=np.array(states),
                      z=np.array(elastic), volume0=volume0, outcome=verdict_outcome,
                      reason=reason, stats=stats)
    notify_run(run, call)
    return run
