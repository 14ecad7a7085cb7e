"""Newton's method on the steady-state system (S1): :func:`solve_steady` and its result.

On (S1) with the banded ``dPhi/dx`` (``(l, u) = (5, 5)``, LAPACK ``dgbtrf``/``dgbtrs``), steps
limited to ``max_step`` in the (all logarithmic) unknowns and an Armijo backtracking on the
residual scaled by the size of the terms of each row, as in :mod:`spheroid.model.elastic`.
Resorbed cells make (S1) singular: the option ``freeze_resorbed`` replaces their rate rows by the
limit they tend to (docs/numerics.md, "Steady states").
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from symbolic.errors import ParameterError, SolverError, check_int, check_real

from ..model.discretization import Discretization
from .system import Evaluation, SteadySystem, floor_values, linear_stability, resorbed_cells

__all__ = ["SteadyState", "check_state", "diagnose", "frozen_system", "newton_solve",
           "solve_steady"]

@dataclass(frozen=True)
class SteadyState:
    """A steady state of the spheroid (or the last iterate of a failed solve).

    Attributes
    ----------
    x : combined state in the per-cell ordering ``(lR_k, lT_k, q_k, rho_k)``.
    mu : ``mu*`` of this state.
    residual : max over the rows of ``|Phi| / scale`` (S1).
    iterations : Newton iterations.
    converged : True iff ``residual <= tol``.
    status : ``"converged"``, ``"singular"`` (the Jacobian is numerically singular: see the module
        docstring on resorbed cells), ``"max_iterations"``, ``"line_search"``,
        ``"frozen_regrows"`` (a frozen cell would grow back), or ``"non_finite"``.
    message : what happened, and what to try.
    eigenvalues : of (S2) restricted to the living cells, by decreasing real part (None if not
        computed).
    max_real : largest real part of them; ``stable`` iff it is ``< 0`` (None if not computed,
        or if it is within round-off of 0, :data:`NEUTRAL_TOLERANCE`: a neutral direction).
    frozen : mask of cells whose growth was frozen at the resorption floor.
    resorbed : mask of cells with ``|G| < resorbed_size`` that shrink.
    smallest_pivot : ``min |U_ii| / max |U_ii|`` of the last banded LU.
    factorizations, solves, seconds : work.
    """

    x: np.ndarray
    mu: float
    residual: float
    iterations: int
    converged: bool
    status: str
    message: str
    eigenvalues: np.ndarray | None
    max_real: float | None
    stable: bool | None
    frozen: np.ndarray
    resorbed: np.ndarray
    smallest_pivot: float
    factorizations: int
    solves: int
    seconds: float
    n: int = field(init=False)

    def __post_init__(self):
        object.__setattr__(self, "n", self.x.size // 4)

    @property
    def success(self) -> bool:
        return self.converged

    @property
    def log_g(self) -> np.ndarray:
        """``log|G|`` per cell."""
        return self.x[0::4] + 2.0 * self.x[1::4]

    @property
    def det_g(self) -> np.ndarray:
        return np.exp(self.log_g)

    @property
    def volume(self) -> float:
        """Current volume over that of the stress-free initial ball, ``r_N^3``."""
        return float(np.exp(3.0 * self.x[-1]))


def check_state(disc: Discretization, x0) -> np.ndarray:
    x0 = np.array(x0, dtype=float)
    if x0.shape != (4 * disc.n,) or not np.all(np.isfinite(x0)):
        raise ParameterError(f"`x0` must be {4 * disc.n} finite values (disc.combine(y, z))")
    return x0


def frozen_system(disc: Discretization, x: np.ndarray, freeze_resorbed: bool,
                   resorbed_size: float) -> tuple[SteadySystem, np.ndarray, np.ndarray]:
    """The system, the start moved onto the floor for frozen cells, and the resorbed mask."""
    resorbed = resorbed_cells(disc, x, resorbed_size=resorbed_size)
    if not freeze_resorbed or not np.any(resorbed):
        return SteadySystem(disc), x, resorbed
    cells = np.flatnonzero(resorbed)
    values = floor_values(disc, x, cells)
    x = x.copy()
    x[4 * cells], x[4 * cells + 1] = values[:, 0], values[:, 1]
    return SteadySystem(disc, resorbed, values), x, resorbed


def _newton_step(system: SteadySystem, ev: Evaluation):
    """Full Newton step of (S1) and the LU it used; (None, lu) if the LU is singular."""
    lu = system.factor(system.jacobian(ev))
    if lu is None:
        return None, None
    step = -system.solve(lu, ev.phi)
    if not np.all(np.isfinite(step)):
        return None, lu
    return step, lu


def _line_search(system: SteadySystem, ev: Evaluation, step: np.ndarray):
    """Armijo backtracking on ``|Phi / scale|^2`` with the current iterate's scales."""
    merit = float(np.dot(ev.relative, ev.relative))
    lam = 1.0
    for _ in range(40):
        trial = system.evaluate(ev.x + lam * step, ev.mu)
        if trial is not None:
            scaled = trial.phi / ev.scale
            if float(np.dot(scaled, scaled)) <= (1.0 - 1e-4 * lam) * merit:
                return trial
        lam *= 0.5
    return None


def newton_solve(system: SteadySystem, x: np.ndarray, mu: float, tol: float, step_tol: float,
            maxiter: int, max_step: float):
    """Damped Newton on (S1); returns (evaluation, iterations, status, message, pivot)."""
    ev = system.evaluate(x, mu)
    if ev is None:
        return None, 0, "non_finite", "the starting state has a non-finite residual", math.nan
    pivot = math.nan
    for iteration in range(maxiter + 1):
        if ev.residual <= tol:
            return ev, iteration, "converged", f"residual {ev.residual:.2g} <= tol {tol:g}", pivot
        if iteration == maxiter:
            break
        step, _ = _newton_step(system, ev)
        pivot = system.last_pivot
        if step is None:
            return ev, iteration, "singular", ("the Jacobian of the steady-state system is "
                                               "singular"), pivot
        biggest = float(np.max(np.abs(step)))
        if biggest <= step_tol:
            trial = system.evaluate(ev.x + step, mu)
            if trial is not None and trial.residual <= 1e3 * tol:
                note = (f"Newton step {biggest:.2g} at the round-off floor, residual "
                        f"{trial.residual:.2g}")
                return trial, iteration + 1, "converged", note, pivot
            return ev, iteration, "singular", (f"Newton steps vanished ({biggest:.2g}) at "
                                               f"residual {ev.residual:.3g}"), pivot
        if biggest > max_step:
            step *= max_step / biggest
        trial = _line_search(system, ev, step)
        if trial is None:
            return ev, iteration, "line_search", (f"the line search failed at residual "
                                                  f"{ev.residual:.3g}"), pivot
        ev = trial
    return ev, maxiter, "max_iterations", (f"no convergence in {maxiter} Newton iterations "
                                           f"(residual {ev.residual:.3g})"), pivot


def diagnose(system: SteadySystem, status: str, message: str, pivot: float,
              resorbed: np.ndarray, freeze: bool) -> tuple[str, str]:
    """Name the singular centre when the failure comes from resorbed cells (module docstring)."""
    if status == "converged":
        return status, message
    if np.any(resorbed) and not freeze:
        cells = ", ".join(str(k) for k in np.flatnonzero(resorbed))
        return "singular", (f"{message}; smallest relative pivot {pivot:.2g}. Cells {cells} "
                            "are resorbed (|G| at the resorption floor, damped rates whose "
                            "derivative vanishes there): the steady-state system is singular at "
                            "them and has no root above the floor. Try freeze_resorbed=True or "
                            "the regularised model (core_radius > 0)")
    if pivot < 1e-12:
        return "singular", (f"{message}; smallest relative pivot {pivot:.2g}: the Jacobian is "
                            "numerically singular (a fold of the branch or a neutral direction)")
    return status, message + "; try a better initial guess (the end state of a simulate run)"


def solve_steady(disc: Discretization, x0, mu: float | None = None, *, tol: float = 1e-10,
                 step_tol: float = 1e-12, maxiter: int = 60, max_step: float = 1.0,
                 freeze_resorbed: bool = False, resorbed_size: float = 1e-6,
                 stability: bool = True, raise_on_failure: bool = False) -> SteadyState:
    """Newton's method for a steady state ``Phi(x; mu) = 0`` (S1) and its stability (S2).

    Parameters
    ----------
    disc : the discretisation (grid, parameters, load).
    x0 : initial guess in the per-cell ordering, e.g. ``disc.combine(run.y[-1], run.z[-1])``.
    mu : ``mu*`` (default ``disc.params.mu``).
    tol : convergence threshold on ``max |Phi| / scale``.
    step_tol : a full Newton step below it (max-norm, log units) ends the iteration.
    maxiter : Newton iterations.
    max_step : largest change of any logarithmic unknown per iteration.
    freeze_resorbed : freeze the growth of resorbed cells at the resorption floor (module
        docstring; default off: the paper's system as it is).
    resorbed_size : ``|G|`` below which a shrinking cell counts as resorbed.
    stability : compute the eigenvalues of (S2).
    raise_on_failure : raise :class:`SolverError` instead of returning a failed result.

    Returns
    -------
    SteadyState
    """
    start = time.perf_counter()
    x0 = check_state(disc, x0)
    mu = disc.params.mu if mu is None else check_real("mu", mu)
    tol = check_real("tol", tol, lower=0.0, lower_open=True)
    maxiter = check_int("maxiter", maxiter, lower=1)
    max_step = check_real("max_step", max_step, lower=0.0, lower_open=True)
    system, x, resorbed = frozen_system(disc, x0, freeze_resorbed, resorbed_size)
    ev, iterations, status, message, pivot = newton_solve(system, x, mu, tol, step_tol, maxiter,
                                                     max_step)
    status, message = diagnose(system, status, message, pivot, resorbed, freeze_resorbed)
    if ev is None:
        x_out, residual = x, math.inf
    else:
        x_out, residual = ev.x, ev.residual
        if status == "converged" and np.any(system.frozen):
            regrow = system.raw_rates(ev)[system.frozen]
            if np.max(regrow) >= 0:
                status, message = "frozen_regrows", (
                    f"a frozen cell has a positive raw growth rate {np.max(regrow):.3g}: it "
                    "would regrow, so freezing it is not consistent here")
    eig = max_real = stable = None
    if stability and ev is not None:
        # at a failed solve the spectrum of the last iterate is evidence (a zero eigenvalue at a
        # resorbed cell), not a verdict
        eig, max_real, stable = linear_stability(system.at(mu), ev.lin, system.living)
        stable = stable if status == "converged" else None
    if raise_on_failure and status != "converged":
        raise SolverError(f"steady state: {message}")
    return SteadyState(x=x_out, mu=float(mu), residual=residual, iterations=iterations,
                       converged=status == "converged", status=status, message=message,
                       eigenvalues=eig, max_real=max_real, stable=stable,
                       frozen=system.frozen.copy(), resorbed=resorbed, smallest_pivot=pivot,
                       factorizations=system.factorizations, solves=system.solves,
                       seconds=time.perf_counter() - start)

