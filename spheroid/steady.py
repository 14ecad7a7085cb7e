"""Steady states of the discrete spheroid and their continuation in ``mu*`` (beyond the paper).

A steady state is a zero of the combined system of :mod:`spheroid.discretization`,

.. math:: \\Phi(x; \\mu) = \\begin{pmatrix} F(y, z; \\mu) \\\\ E(y, z) \\end{pmatrix} = 0,
          \\qquad x = (\\log\\gamma_{R,k}, \\log\\gamma_{\\theta,k}, q_k, \\rho_k)_{k=1..N},
          \\tag{S1}

growth rates zero *and* elastic equilibrium (rows ``4k, 4k+1`` and ``4k+2, 4k+3`` of
:meth:`Discretization.dae_residual`). Only the rate rows depend on ``mu``:
``d Phi_rate / d mu`` is the resorption damping factor of the cell (1 for a living cell).

Stability
---------
The growth dynamics on the equilibrium manifold ``E = 0`` is ``dy/dt = F(y, z(y))`` with the
Jacobian (implicit-function theorem, as in :mod:`spheroid.solver`)

.. math:: \\frac{dF}{dy} = F_y - F_z E_z^{-1} E_y , \\tag{S2}

a dense ``2N x 2N`` matrix; the steady state is linearly stable iff all its eigenvalues have
negative real part. ``det dPhi/dx = det E_z det (S2)``, so the banded Jacobian of (S1) is singular
exactly where (S2) has a zero eigenvalue: at a fold of the branch, or along a neutral direction.

Newton's method
---------------
On (S1) with the banded ``dPhi/dx`` (``(l, u) = (4, 5)``, LAPACK ``dgbtrf``/``dgbtrs``), steps
limited to ``max_step`` in the (all logarithmic) unknowns and an Armijo backtracking on the
residual scaled by the size of the terms of each row, as in :mod:`spheroid.elastic`.

Pseudo-arclength continuation
-----------------------------
With ``X = (x, mu)`` and the unit tangent ``t`` of the branch at the last point ``X_0`` in the
weighted scalar product ``<a, b> = a_x . b_x / (4N) + a_mu b_mu`` (an RMS over the unknowns, so
that step lengths do not grow with ``N``), the predictor is ``X_p = X_0 + ds t`` and the corrector
solves

.. math:: \\Phi(x, \\mu) = 0, \\qquad \\langle t, X - X_p \\rangle = 0 \\tag{S3}

by Newton's method. Its matrix ``[[J, p], [c^T, d]]`` (``J = dPhi/dx`` banded, ``p = dPhi/dmu``,
``c = t_x/(4N)``, ``d = t_mu``) is solved by block elimination (bordering) with the banded LU of
``J`` alone: two banded solves per iteration,

.. math:: J w_1 = p, \\quad J w_2 = f, \\quad
          \\delta\\mu = \\frac{g - c \\cdot w_2}{d - c \\cdot w_1}, \\quad
          \\delta x = w_2 - \\delta\\mu\\, w_1 , \\tag{S4}

followed by one step of iterative refinement when the bordered residual is not at round-off
(block elimination loses accuracy as ``J`` approaches singularity near a fold). The new tangent
solves ``J t_x + p t_mu = 0``, ``<t_old, t> = 1`` (one more factorisation and solve), which keeps its
orientation. The step ``ds`` grows after a fast corrector and shrinks after a slow or failed one.

Fold
----
A fold (limit point) in ``mu`` is where the tangent's ``mu`` component changes sign,

.. math:: t_\\mu(s_f) = 0 . \\tag{S5}

It is bracketed between two points and located by the Illinois variant of regula falsi on
``t_mu(s)`` (each evaluation a corrector from the bracket's first point with the same predictor
direction); near the fold ``mu(s) = mu_f + mu''(s-s_f)^2/2``, so the ``mu`` of a point is off by
about ``t_mu^2 / (2 |mu''|)`` and the search stops when that estimate is below ``tol_mu``; the
reported ``mu_fold`` is the vertex of that parabola. The tangent at the fold is the null vector
of ``J``; its growth components say whether the fold is *global* (spread over the body: the
collapse of the homogeneous sphere at ``mu_collapse = -5 chi/54 - c_hat`` when ``sigma* = 0``)
or *local* (concentrated in a few cells).

Resorbed cells and the centre (DESIGN.md, point 5)
--------------------------------------------------
With ``sigma* != 0`` and the paper's unregularised model, the runs of :func:`simulate` end with a
resorbed core: cells parked just above the resorption floor ``|G| = 1e-9`` by the damping factor
``S(x)``, ``x = (log|G| - log g_floor)/log 100``, whose value *and* derivative vanish at the floor,
next to crushed remnants (``|A| ~ 1e-18``, ``T_R ~ -1e18``). Such a cell has no steady state above
the floor (its rates are ``raw_i S(x) < 0`` with ``raw ~ -40``; it creeps to the floor like
``x ~ 1/t``), and its two rate rows are nearly parallel and vanish, with their derivatives, at the
floor: (S1) is singular there. Measured (kappa = 1, p_ext = -1, chi = 6.5, sigma* = 0.15,
mu* = 2, end states of runs; ``tests/test_steady.py``):

* N = 25 (cell 0 resorbed, ``x = 3e-4``) and N = 50 (cells 0, 1): the smallest relative pivot of
  the banded LU is ``3e-16`` (``2e-16``), (S2) has eigenvalues ``2e-17`` (``-3e-16, -6e-15``): a
  neutral direction per resorbed cell, so no stability verdict exists; the Newton direction is
  dominated by it and the line search fails at the first (second) iteration. The result is
  ``status = "singular"`` with the resorbed cells named; nothing is forced.
* The option ``freeze_resorbed=True`` (default off) removes that singularity on purpose: the
  rate rows of every resorbed cell (``|G| < resorbed_size`` and shrinking, as in
  :mod:`spheroid.outcome`) are replaced by ``lR, lT = const`` with ``log|G| = log g_floor`` (at the
  run's anisotropy ``lR - lT``): the cell is treated as the limit it tends to, and only the
  living cells' growth and all elastic unknowns are solved for. A frozen cell must keep a negative
  raw growth rate (else it would regrow), which is checked (``status = "frozen_regrows"``). The
  stability verdict is then that of the living cells (eigenvalues of (S2) restricted to them).
  Newton converges in 1-2 iterations to stable states (max Re = -0.27 at N = 25, -0.23 at 50).
* The regularised model (``core_radius = 0.1``) has no resorbed cell at ``N = 50`` and needs no
  freezing (max Re = -0.23); at ``N = 16`` the core lies inside the first cell, which is resorbed.

Local folds and the resorption front (DESIGN.md, point 6)
---------------------------------------------------------
With ``sigma* = 0.15`` the stable branch from ``mu* = 2`` does not end at a global fold: it ends
at a *local* one (null vector in the innermost living cells, participation 0.03-0.13) just below
the start: ``mu = 1.6621`` (N = 25), ``1.7942`` (N = 50), ``1.8249`` (N = 50, core 0.1),
``1.4294`` (N = 16). Past it the innermost living cell is resorbed and the body settles on a
branch with one more resorbed cell (runs at ``mu_fold +- 0.01`` confirm). Following the front
(:func:`collapse_fold` with ``follow_front``) gives a staircase of N local folds, one cell per
fold; the front's radius at given ``mu`` grows with N (not grid-converged), and the last fold,
that of the outermost cell alone around the crushed core, is at ``mu = 0.167217`` for every N
tried (16, 25, 50) with or without the core. That is the collapse boundary for a slowly
*decreasing* ``mu*``; the bisection of :mod:`analysis.boundary` (a run from ``g0 = 1`` at fixed
``mu*``) finds ``0.2121`` at N = 50: between the two a one-cell living shell and total collapse
are both stable (tested at N = 16), and a single cell is a grid-scale object.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg import solve_banded
from scipy.linalg.lapack import dgbtrf, dgbtrs

from .discretization import Discretization, Grid, Linearization, SpheroidParameters
from .errors import ParameterError, SolverError, check_int, check_real

__all__ = [
    "GLOBAL_PARTICIPATION",
    "Branch",
    "BranchPoint",
    "FoldResult",
    "FrontStage",
    "SteadyState",
    "SteadySystem",
    "collapse_fold",
    "continue_branch",
    "reduced_jacobian",
    "resorbed_cells",
    "solve_steady",
]

_LOWER, _UPPER = Discretization.DAE_LOWER, Discretization.DAE_UPPER


# ====================================================================== the system (S1)
@dataclass
class _Evaluation:
    """``Phi`` at one ``(x, mu)`` with its row scales and cell data."""

    x: np.ndarray
    mu: float
    lin: Linearization
    phi: np.ndarray
    scale: np.ndarray

    @property
    def relative(self) -> np.ndarray:
        return self.phi / self.scale

    @property
    def residual(self) -> float:
        return float(np.max(np.abs(self.relative)))


class SteadySystem:
    """The steady-state equations (S1) of one discretisation as functions of ``(x, mu)``.

    Parameters
    ----------
    disc : the discretisation; its ``params.mu`` is the default ``mu``.
    frozen : boolean mask of cells whose growth is frozen (their rate rows replaced by
        ``x_i - frozen_values_i = 0`` on ``lR_k, lT_k``), or None.
    frozen_values : ``(lR_k, lT_k)`` of the frozen cells, shape ``(count, 2)``.

    Attributes
    ----------
    nfev, njev, factorizations, solves : work counters.
    """

    def __init__(self, disc: Discretization, frozen: np.ndarray | None = None,
                 frozen_values: np.ndarray | None = None):
        self.disc = disc
        self.n = disc.n
        self.size = 4 * disc.n
        self.frozen = np.zeros(self.n, bool) if frozen is None else np.asarray(frozen, bool)
        self.frozen_values = (np.zeros((0, 2)) if frozen_values is None
                              else np.asarray(frozen_values, float).reshape(-1, 2))
        cells = np.flatnonzero(self.frozen)
        self._frozen_rows = np.concatenate((4 * cells, 4 * cells + 1))
        self._frozen_targets = np.concatenate((self.frozen_values[:, 0],
                                               self.frozen_values[:, 1]))
        self._discs: dict[float, Discretization] = {}
        self.nfev = self.njev = self.factorizations = self.solves = 0
        rows = np.arange(_LOWER + _UPPER + 1)[:, None]
        cols = np.arange(self.size)[None, :]
        band_row = cols - (_UPPER - rows)  # matrix row of every band entry
        self._band_valid = (band_row >= 0) & (band_row < self.size)
        self._row_of_band = np.clip(band_row, 0, self.size - 1)

    @property
    def living(self) -> np.ndarray:
        return ~self.frozen

    def at(self, mu: float) -> Discretization:
        """The discretisation with ``params.mu = mu`` (cached)."""
        mu = float(mu)
        if mu == self.disc.params.mu:
            return self.disc
        disc = self._discs.get(mu)
        if disc is None:
            if len(self._discs) > 64:
                self._discs.clear()
            disc = Discretization(self.disc.grid, replace(self.disc.params, mu=mu),
                                  load=self.disc.load,
                                  resorption_floor=math.exp(self.disc.log_floor))
            self._discs[mu] = disc
        return disc

    def evaluate(self, x: np.ndarray, mu: float) -> _Evaluation | None:
        """``Phi(x; mu)`` (S1) and its row scales; None if not finite."""
        self.nfev += 1
        disc = self.at(mu)
        y, z = disc.split(x)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            lin = disc.linearize(y, z)
            phi, scale = disc.dae_residual(lin)
        if not (np.all(np.isfinite(phi)) and np.all(np.isfinite(scale))):
            return None
        if self._frozen_rows.size:
            phi[self._frozen_rows] = x[self._frozen_rows] - self._frozen_targets
        return _Evaluation(x, float(mu), lin, phi, scale)

    def jacobian(self, ev: _Evaluation) -> np.ndarray:
        """``dPhi/dx`` in band storage ``(l, u) = (4, 5)``, frozen rows made identity rows."""
        self.njev += 1
        with np.errstate(over="ignore", invalid="ignore"):
            ab = self.at(ev.mu).dae_jacobian_banded(ev.lin)
        if self._frozen_rows.size:
            ab[np.isin(self._row_of_band, self._frozen_rows) & self._band_valid] = 0.0
            ab[_UPPER, self._frozen_rows] = 1.0
        if not np.all(np.isfinite(ab)):
            raise SolverError("steady state: the Jacobian overflowed (a cell is stretched or "
                              "crushed beyond floating-point range)")
        return ab

    def dphi_dmu(self, ev: _Evaluation) -> np.ndarray:
        """``d Phi / d mu``: the damping factor of each cell on its two rate rows, 0 elsewhere
        (``m_R``, ``m_theta`` contain ``+mu``; the damping's switch is a kink, not differentiated)."""
        _, factor, _ = self.at(ev.mu).damping(ev.lin)
        out = np.zeros(self.size)
        out[0::4] = out[1::4] = np.where(self.frozen, 0.0, factor)
        return out

    def raw_rates(self, ev: _Evaluation) -> np.ndarray:
        """Undamped ``d log|G|/dt`` per cell (``F_R + 2 F_theta`` before the resorption damping)."""
        raw, _, _ = self.at(ev.mu).damping(ev.lin)
        return raw[0] + 2.0 * raw[1]

    # ------------------------------------------------------------------ banded algebra
    def factor(self, ab: np.ndarray):
        """LU of a banded matrix (LAPACK ``dgbtrf``); None if a pivot is exactly zero."""
        work = np.zeros((2 * _LOWER + _UPPER + 1, ab.shape[1]))
        work[_LOWER:] = ab
        lu, piv, info = dgbtrf(work, _LOWER, _UPPER)
        self.factorizations += 1
        if info != 0:
            return None
        return lu, piv

    def solve(self, lu_piv, rhs: np.ndarray) -> np.ndarray:
        """``J^{-1} rhs`` for one or several right-hand sides (each counted as a banded solve)."""
        lu, piv = lu_piv
        out, info = dgbtrs(lu, _LOWER, _UPPER, rhs, piv)
        self.solves += 1 if rhs.ndim == 1 else rhs.shape[1]
        if info != 0:
            raise SolverError(f"steady state: LAPACK dgbtrs info {info}")
        return out

    @staticmethod
    def smallest_pivot(lu_piv) -> float:
        """``min |U_ii| / max |U_ii|`` of a banded LU: a cheap indicator of near-singularity."""
        diag = np.abs(lu_piv[0][_LOWER + _UPPER])
        return float(np.min(diag) / max(np.max(diag), np.finfo(float).tiny))

    def matvec(self, ab: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``J v`` from band storage."""
        out = np.zeros(self.size)
        for row in range(ab.shape[0]):
            offset = _UPPER - row  # column - row of this diagonal
            if offset >= 0:
                out[: self.size - offset] += ab[row, offset:] * v[offset:]
            else:
                out[-offset:] += ab[row, : self.size + offset] * v[: self.size + offset]
        return out


def resorbed_cells(disc: Discretization, x: np.ndarray, *, resorbed_size: float = 1e-6
                   ) -> np.ndarray:
    """Cells with ``|G| < resorbed_size`` that still shrink: the criterion of
    :mod:`spheroid.outcome`, applied to the undamped rates (they keep their sign at the floor,
    where the damped ones vanish)."""
    y, z = disc.split(x)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        lin = disc.linearize(y, z)
        raw, _, _ = disc.damping(lin)
    return (lin.log_g < math.log(resorbed_size)) & (np.max(raw, axis=0) < 0)


def _floor_values(disc: Discretization, x: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """``(lR, lT)`` of ``cells`` moved to ``log|G| = log g_floor`` keeping ``lR - lT``."""
    l_r, l_t = x[4 * cells], x[4 * cells + 1]
    anisotropy = l_r - l_t
    new_t = (disc.log_floor - anisotropy) / 3.0
    return np.column_stack((new_t + anisotropy, new_t))


# ====================================================================== stability (S2)
def reduced_jacobian(disc: Discretization, lin: Linearization,
                     living: np.ndarray | None = None) -> np.ndarray:
    """The growth Jacobian on the equilibrium manifold (S2), ``F_y - F_z E_z^{-1} E_y``.

    Parameters
    ----------
    disc, lin : the discretisation (at the right ``mu``) and the state.
    living : optional mask of cells to keep; the result is then restricted to the growth
        variables of those cells (frozen cells are constants).

    Returns
    -------
    Dense matrix in the ordering ``(lR_k, lT_k)`` of the kept cells.
    """
    n = disc.n
    with np.errstate(over="ignore", invalid="ignore"):
        f_y, f_z = disc.rate_jacobians(lin)
        e_y = disc.residual_growth_jacobian(lin)
        dz_dy = solve_banded((disc.LOWER, disc.UPPER), disc.jacobian_banded(lin), e_y,
                             check_finite=False)
    full = f_y - f_z @ dz_dy
    keep = np.arange(n) if living is None else np.flatnonzero(living)
    order = np.ravel(np.column_stack((keep, n + keep)))
    return full[np.ix_(order, order)]


#: relative size of a real part treated as 0 in the stability verdict (round-off)
NEUTRAL_TOLERANCE = 1e-12


def _stability(disc: Discretization, lin: Linearization, living: np.ndarray):
    """Eigenvalues of (S2) (sorted by decreasing real part), largest real part, verdict."""
    jac = reduced_jacobian(disc, lin, living)
    if not np.all(np.isfinite(jac)):
        return None, math.nan, None
    eig = np.linalg.eigvals(jac)
    eig = eig[np.argsort(-eig.real)]
    max_real = float(eig[0].real) if eig.size else -math.inf
    # a largest real part within round-off of 0 is a neutral direction (a resorbed cell at the
    # singular centre: measured 1e-18 to 1e-15), neither stable nor unstable
    if eig.size and abs(max_real) <= NEUTRAL_TOLERANCE * max(1.0, float(np.max(np.abs(eig)))):
        return eig, max_real, None
    return eig, max_real, bool(max_real < 0)


# ====================================================================== solve_steady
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


def _check_state(disc: Discretization, x0) -> np.ndarray:
    x0 = np.array(x0, dtype=float)
    if x0.shape != (4 * disc.n,) or not np.all(np.isfinite(x0)):
        raise ParameterError(f"`x0` must be {4 * disc.n} finite values (disc.combine(y, z))")
    return x0


def _frozen_system(disc: Discretization, x: np.ndarray, freeze_resorbed: bool,
                   resorbed_size: float) -> tuple[SteadySystem, np.ndarray, np.ndarray]:
    """The system, the start moved onto the floor for frozen cells, and the resorbed mask."""
    resorbed = resorbed_cells(disc, x, resorbed_size=resorbed_size)
    if not freeze_resorbed or not np.any(resorbed):
        return SteadySystem(disc), x, resorbed
    cells = np.flatnonzero(resorbed)
    values = _floor_values(disc, x, cells)
    x = x.copy()
    x[4 * cells], x[4 * cells + 1] = values[:, 0], values[:, 1]
    return SteadySystem(disc, resorbed, values), x, resorbed


def _newton_step(system: SteadySystem, ev: _Evaluation):
    """Full Newton step of (S1) and the LU it used; (None, lu) if the LU is singular."""
    lu = system.factor(system.jacobian(ev))
    if lu is None:
        return None, None
    step = -system.solve(lu, ev.phi)
    if not np.all(np.isfinite(step)):
        return None, lu
    return step, lu


def _line_search(system: SteadySystem, ev: _Evaluation, step: np.ndarray):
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


def _newton(system: SteadySystem, x: np.ndarray, mu: float, tol: float, step_tol: float,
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
        step, lu = _newton_step(system, ev)
        if lu is not None:
            pivot = system.smallest_pivot(lu)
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


def _diagnose(system: SteadySystem, status: str, message: str, pivot: float,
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
    x0 = _check_state(disc, x0)
    mu = disc.params.mu if mu is None else check_real("mu", mu)
    tol = check_real("tol", tol, lower=0.0, lower_open=True)
    maxiter = check_int("maxiter", maxiter, lower=1)
    max_step = check_real("max_step", max_step, lower=0.0, lower_open=True)
    system, x, resorbed = _frozen_system(disc, x0, freeze_resorbed, resorbed_size)
    ev, iterations, status, message, pivot = _newton(system, x, mu, tol, step_tol, maxiter,
                                                     max_step)
    status, message = _diagnose(system, status, message, pivot, resorbed, freeze_resorbed)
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
        eig, max_real, stable = _stability(system.at(mu), ev.lin, system.living)
        stable = stable if status == "converged" else None
    if raise_on_failure and status != "converged":
        raise SolverError(f"steady state: {message}")
    return SteadyState(x=x_out, mu=float(mu), residual=residual, iterations=iterations,
                       converged=status == "converged", status=status, message=message,
                       eigenvalues=eig, max_real=max_real, stable=stable,
                       frozen=system.frozen.copy(), resorbed=resorbed, smallest_pivot=pivot,
                       factorizations=system.factorizations, solves=system.solves,
                       seconds=time.perf_counter() - start)


# ====================================================================== continuation (S3)-(S5)
@dataclass(frozen=True)
class BranchPoint:
    """One steady state on a branch.

    Attributes
    ----------
    s : accumulated pseudo-arclength (weighted norm of the module docstring).
    mu : ``mu*``.
    volume : current volume over that of the stress-free initial ball, ``r_N^3``.
    mean_log_g : volume-weighted mean ``log|G|`` over the initial cells.
    max_real : largest real part of the eigenvalues of (S2) (the growth rate of the fastest
        perturbation); ``stable`` iff ``< 0`` (None when not computed).
    t_mu : ``mu`` component of the unit tangent (``0`` at a fold).
    residual, iterations : of the corrector.
    x : the state.
    """

    s: float
    mu: float
    volume: float
    mean_log_g: float
    max_real: float | None
    stable: bool | None
    t_mu: float
    residual: float
    iterations: int
    x: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class Branch:
    """A branch of steady states computed by pseudo-arclength continuation in ``mu*``.

    Attributes
    ----------
    points : the branch points in order (the located fold included, flagged by ``fold_index``).
    fold_found : a fold (S5) was bracketed and located; ``mu_fold`` its ``mu*`` (None if not).
    fold_index : index of the fold in ``points``.
    fold_mode_radius : initial radius ``sum_k w_k R_k`` weighted by the fold's null vector in
        the growth variables (``w`` normalised to 1): about 1/2 for the uniform mode, small for a
        fold localised at the centre. The null vector is taken as the secant ``x_b - x_a`` of the
        two branch points that bracket the fold (``x(s) = x_fold + phi (s - s_fold) + O(ds^2)``),
        not as the tangent at the located fold: there ``J`` is singular to round-off, and at
        ``sigma* = 0`` several other modes are within 1e-10 of singular too (measured, N = 50,
        chi = 9), so the tangent's direction is round-off (participation 0.04 instead of 1).
    fold_participation : ``1 / (N sum w_k^2)`` (1 for a uniform mode, ``1/N`` for one cell).
    status : ``"fold"``, ``"mu_stop"``, ``"max_points"``, ``"step_too_small"``,
        ``"singular"`` or ``"start_failed"``; ``message`` says more.
    newton_iterations, factorizations, solves, rejected_steps, seconds : work.
    frozen : mask of cells whose growth was frozen (``freeze_resorbed``).
    """

    points: tuple[BranchPoint, ...]
    fold_found: bool
    mu_fold: float | None
    fold_index: int | None
    fold_mode_radius: float | None
    fold_participation: float | None
    status: str
    message: str
    newton_iterations: int
    factorizations: int
    solves: int
    rejected_steps: int
    seconds: float
    frozen: np.ndarray

    @property
    def success(self) -> bool:
        return self.status in ("fold", "mu_stop", "max_points")

    def _array(self, name):
        return np.array([np.nan if getattr(p, name) is None else getattr(p, name)
                         for p in self.points], dtype=float)

    mu = property(lambda self: self._array("mu"))
    volume = property(lambda self: self._array("volume"))
    max_real = property(lambda self: self._array("max_real"))
    t_mu = property(lambda self: self._array("t_mu"))

    @property
    def stable(self) -> np.ndarray:
        return np.array([bool(p.stable) for p in self.points])

    def plot(self, ax=None):
        """``V`` against ``mu*``, stable points solid, unstable dashed, the fold marked;
        returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(4.5, 3.5))
        mu, vol, stable = self.mu, self.volume, self.stable
        ax.plot(np.where(stable, mu, np.nan), np.where(stable, vol, np.nan), "k-", label="stable")
        ax.plot(np.where(~stable, mu, np.nan), np.where(~stable, vol, np.nan), "k--",
                label="unstable")
        if self.fold_index is not None:
            fold = self.points[self.fold_index]
            ax.plot([fold.mu], [fold.volume], "ro", ms=5, label="fold")
        ax.set_xlabel(r"$\hat\mu^*$")
        ax.set_ylabel(r"$V / V_{ref}$")
        ax.legend(fontsize=7)
        return ax


class _Continuation:
    """State and helpers of one continuation run (tangent, corrector, fold location)."""

    def __init__(self, system: SteadySystem, tol: float, maxiter: int, max_step: float,
                 stability: bool):
        self.system = system
        self.tol, self.maxiter, self.max_step = tol, maxiter, max_step
        self.stability = stability
        self.weight = 1.0 / system.size  # <a, b> = a_x . b_x / (4N) + a_mu b_mu
        self.newton_iterations = 0

    def dot(self, a_x, a_mu, b_x, b_mu) -> float:
        return float(np.dot(a_x, b_x) * self.weight + a_mu * b_mu)

    def bordered(self, lu, ab, p, c, d, f, g):
        """Solve ``[[J, p], [c^T, d]] (u, v) = (f, g)`` by block elimination (S4), with one step
        of iterative refinement if the bordered residual is not at round-off."""
        system = self.system

        def eliminate(f_, g_):
            w = system.solve(lu, np.column_stack((p, f_)))
            w1, w2 = w[:, 0], w[:, 1]
            v_ = (g_ - c @ w2) / (d - c @ w1)
            return w2 - v_ * w1, v_

        u, v = eliminate(f, g)
        r_f = f - system.matvec(ab, u) - p * v
        r_g = g - c @ u - d * v
        size = np.max(np.abs(f)) + abs(g) + np.finfo(float).tiny
        if max(np.max(np.abs(r_f)), abs(r_g)) > 1e-12 * size:
            du, dv = eliminate(r_f, r_g)
            u, v = u + du, v + dv
        return u, v

    def linear_parts(self, ev: _Evaluation):
        system = self.system
        ab = system.jacobian(ev)
        lu = system.factor(ab)
        return ab, lu, system.dphi_dmu(ev)

    def tangent(self, ev: _Evaluation, t_old=None, direction: float = 1.0):
        """Unit tangent at a converged point: ``J t_x + p t_mu = 0`` with ``<t_old, t> = 1``
        (or ``t_mu = direction`` before the first step); None if ``J`` is singular."""
        ab, lu, p = self.linear_parts(ev)
        if lu is None:
            return None
        if t_old is None:
            t_x, t_mu = -self.system.solve(lu, p) * direction, direction
        else:
            t_x, t_mu = self.bordered(lu, ab, p, t_old[0] * self.weight, t_old[1],
                                      np.zeros(self.system.size), 1.0)
        norm = math.sqrt(self.dot(t_x, t_mu, t_x, t_mu))
        return t_x / norm, t_mu / norm

    def correct(self, x_pred, mu_pred, t):
        """Newton on (S3) from the predictor; returns (evaluation, iterations) or (None, it)."""
        system = self.system
        c, d = t[0] * self.weight, t[1]
        x, mu = x_pred.copy(), float(mu_pred)
        previous = math.inf
        for iteration in range(self.maxiter + 1):
            ev = system.evaluate(x, mu)
            if ev is None:
                return None, iteration
            if ev.residual <= self.tol:
                return ev, iteration
            if iteration == self.maxiter or ev.residual > 0.5 * previous and iteration >= 2:
                return None, iteration  # slow or diverging: the caller shrinks the step
            previous = ev.residual
            ab, lu, p = self.linear_parts(ev)
            if lu is None:
                return None, iteration
            gap = self.dot(t[0], t[1], x - x_pred, mu - mu_pred)
            dx, dmu = self.bordered(lu, ab, p, c, d, -ev.phi, -gap)
            self.newton_iterations += 1
            if not (np.all(np.isfinite(dx)) and math.isfinite(dmu)):
                return None, iteration
            biggest = max(float(np.max(np.abs(dx))), abs(dmu))
            if biggest > self.max_step:
                return None, iteration  # the predictor was too far off: shrink the step
            x, mu = x + dx, mu + dmu
        return None, self.maxiter

    def point(self, ev: _Evaluation, s: float, t_mu: float, iterations: int) -> BranchPoint:
        system = self.system
        max_real = stable = None
        if self.stability:
            _, max_real, stable = _stability(system.at(ev.mu), ev.lin, system.living)
        volumes = system.disc.grid.volumes
        mean = float(np.sum(ev.lin.log_g * volumes) / np.sum(volumes))
        return BranchPoint(s=s, mu=ev.mu, volume=float(np.exp(3.0 * ev.lin.rho[-1])),
                           mean_log_g=mean, max_real=max_real, stable=stable, t_mu=t_mu,
                           residual=ev.residual, iterations=iterations, x=ev.x.copy())

    # ------------------------------------------------------------------ fold (S5)
    def locate_fold(self, start: tuple, end: tuple, tol_mu: float, maxiter: int = 40):
        """Illinois regula falsi on ``t_mu(sigma)`` between two bracketing points.

        ``start = (ev, t, s)`` is the earlier point with its tangent and arclength, ``end =
        (ev, t, sigma)`` the later one with its step ``sigma`` along ``start``'s tangent. Returns
        ``(ev, t, sigma, mu_fold, converged)``, the point nearest the fold and the vertex
        estimate of the fold's ``mu`` (module docstring).
        """
        ev_a, t_a, _ = start
        ev_b, t_b, sigma_b = end

        def slope(t):  # d mu / d sigma along the branch, sigma the projection on t_a
            return t[1] / self.dot(t_a[0], t_a[1], t[0], t[1])

        lo = [0.0, slope(t_a), ev_a, t_a]
        hi = [sigma_b, slope(t_b), ev_b, t_b]
        side = 0
        best = min((lo, hi), key=lambda e: abs(e[1]))
        for _ in range(maxiter):
            curvature = (hi[1] - lo[1]) / (hi[0] - lo[0])
            sigma = hi[0] - hi[1] / curvature
            ev, _ = self.correct(ev_a.x + sigma * t_a[0], ev_a.mu + sigma * t_a[1], t_a)
            if ev is None:
                break
            t = self.tangent(ev, t_a)
            if t is None:
                break
            entry = [sigma, slope(t), ev, t]
            if abs(entry[1]) < abs(best[1]):
                best = entry
            error = entry[1] ** 2 / (2.0 * abs(curvature))
            if error < tol_mu:
                mu_fold = ev.mu - entry[1] ** 2 / (2.0 * curvature)
                return ev, t, sigma, mu_fold, True
            if (entry[1] > 0) == (hi[1] > 0):
                hi = entry
                if side == 1:
                    lo[1] *= 0.5  # Illinois: the retained end would stall regula falsi
                side = 1
            else:
                lo = entry
                if side == -1:
                    hi[1] *= 0.5
                side = -1
        curvature = (hi[1] - lo[1]) / (hi[0] - lo[0])
        return best[2], best[3], best[0], best[2].mu - best[1] ** 2 / (2 * curvature), False


def _fold_mode(disc: Discretization, t_x: np.ndarray) -> tuple[float, float]:
    """Radius and participation of the null vector's growth part (see :class:`Branch`)."""
    w = t_x[0::4] ** 2 + t_x[1::4] ** 2
    w = w / max(float(np.sum(w)), np.finfo(float).tiny)
    return float(np.sum(w * disc.grid.centroids)), float(1.0 / (disc.n * np.sum(w * w)))


def continue_branch(disc: Discretization, x0, mu0: float, mu_stop: float, *, ds: float = 0.05,
                    ds_min: float = 1e-7, ds_max: float = 0.5, max_points: int = 400,
                    tol: float = 1e-10, tol_mu: float = 1e-9, corrector_maxiter: int = 8,
                    max_step: float = 0.5, stop_at_fold: bool = True, steps_after_fold: int = 0,
                    freeze_resorbed: bool = False, resorbed_size: float = 1e-6,
                    stability: bool = True, raise_on_failure: bool = False) -> Branch:
    """Pseudo-arclength continuation of steady states in ``mu*`` (S3)-(S5) from ``(x0, mu0)``.

    Parameters
    ----------
    disc : the discretisation (its ``params.mu`` is not used).
    x0 : a steady state at ``mu0`` or a guess of one (refined by Newton's method first).
    mu0, mu_stop : start and the end of the ``mu`` interval to follow (the direction of the first
        step points from ``mu0`` to ``mu_stop``); the run stops when the branch leaves the
        interval between them.
    ds, ds_min, ds_max : first, smallest and largest arclength step (weighted norm).
    max_points : largest number of branch points.
    tol : corrector tolerance on ``max |Phi| / scale``.
    tol_mu : accuracy of the fold's ``mu``.
    corrector_maxiter : Newton iterations per corrector before the step is halved.
    max_step : a corrector step larger than this (max-norm, log units) rejects the step.
    stop_at_fold : stop after the first fold, plus ``steps_after_fold`` further steps (on the
        other branch).
    freeze_resorbed, resorbed_size : treatment of resorbed cells (:func:`solve_steady`).
    stability : compute the eigenvalues of (S2) at every point.
    raise_on_failure : raise :class:`SolverError` if the start fails or the step becomes too
        small.

    Returns
    -------
    Branch
    """
    clock = time.perf_counter()
    x0 = _check_state(disc, x0)
    mu0, mu_stop = check_real("mu0", mu0), check_real("mu_stop", mu_stop)
    if mu_stop == mu0:
        raise ParameterError("`mu_stop` must differ from `mu0`")
    for name, value in (("ds", ds), ("ds_min", ds_min), ("ds_max", ds_max), ("tol", tol),
                        ("tol_mu", tol_mu), ("max_step", max_step)):
        check_real(name, value, lower=0.0, lower_open=True)
    max_points = check_int("max_points", max_points, lower=2)
    system, x, resorbed = _frozen_system(disc, x0, freeze_resorbed, resorbed_size)
    cont = _Continuation(system, tol, corrector_maxiter, max_step, stability)
    ev, iterations, status, message, pivot = _newton(system, x, mu0, tol, 1e-12, 60, 1.0)
    cont.newton_iterations += iterations
    status, message = _diagnose(system, status, message, pivot, resorbed, freeze_resorbed)
    points: list[BranchPoint] = []
    record = {"fold_found": False, "mu_fold": None, "fold_index": None,
              "fold_mode_radius": None, "fold_participation": None, "rejected": 0, "note": ""}

    def finish(status_, message_):
        if raise_on_failure and status_ in ("start_failed", "singular", "step_too_small",
                                            "frozen_regrows"):
            raise SolverError(f"continuation: {message_}")
        return Branch(points=tuple(points), fold_found=record["fold_found"],
                      mu_fold=record["mu_fold"], fold_index=record["fold_index"],
                      fold_mode_radius=record["fold_mode_radius"],
                      fold_participation=record["fold_participation"], status=status_,
                      message=message_ + record["note"], newton_iterations=cont.newton_iterations,
                      factorizations=system.factorizations, solves=system.solves,
                      rejected_steps=record["rejected"], seconds=time.perf_counter() - clock,
                      frozen=system.frozen.copy())

    if status != "converged":
        return finish("singular" if status == "singular" else "start_failed",
                      f"the starting steady state was not found: {message}")
    direction = 1.0 if mu_stop > mu0 else -1.0
    t = cont.tangent(ev, None, direction)
    if t is None:
        return finish("singular", "the Jacobian is exactly singular at the start")
    lo_mu, hi_mu = min(mu0, mu_stop), max(mu0, mu_stop)
    s, after = 0.0, None
    points.append(cont.point(ev, s, t[1], iterations))
    while len(points) < max_points:
        new, iterations = cont.correct(ev.x + ds * t[0], ev.mu + ds * t[1], t)
        t_new = None if new is None else cont.tangent(new, t)
        if t_new is None:
            record["rejected"] += 1
            ds *= 0.5
            if ds < ds_min:
                return finish("step_too_small", f"the arclength step fell below ds_min = "
                              f"{ds_min:g} at mu = {ev.mu:.8g} (the corrector does not converge: "
                              "the branch may end, or the Jacobian be singular there)")
            continue
        if np.any(system.frozen) and np.max(system.raw_rates(new)[system.frozen]) >= 0:
            points.append(cont.point(new, s + ds, t_new[1], iterations))
            return finish("frozen_regrows", f"at mu = {new.mu:.8g} a frozen (resorbed) cell "
                          "has a positive raw growth rate: it would regrow, so the frozen branch "
                          "ends there")
        if not record["fold_found"] and t[1] * t_new[1] < 0:
            fold = cont.locate_fold((ev, t, s), (new, t_new, ds), tol_mu)
            ev_f, t_f, sigma_f, mu_fold, located = fold
            points.append(cont.point(ev_f, s + sigma_f, t_f[1], 0))
            radius, participation = _fold_mode(disc, new.x - ev.x)  # the bracket's secant
            record.update(fold_found=located, mu_fold=mu_fold, fold_index=len(points) - 1,
                          fold_mode_radius=radius, fold_participation=participation)
            if not located:
                record["note"] = (f"; the fold was bracketed but not located to tol_mu = "
                                  f"{tol_mu:g}")
            after = steps_after_fold if stop_at_fold else None
        s += ds
        ev, t = new, t_new
        points.append(cont.point(ev, s, t[1], iterations))
        if after is not None:
            if after == 0:
                return finish("fold", f"fold at mu = {record['mu_fold']:.10g} (mode radius "
                              f"{record['fold_mode_radius']:.3g}, participation "
                              f"{record['fold_participation']:.3g})")
            after -= 1
        if not lo_mu <= ev.mu <= hi_mu:
            return finish("mu_stop", f"the branch left [{lo_mu:g}, {hi_mu:g}] at mu = "
                          f"{ev.mu:.8g}")
        if iterations <= 2:
            ds = min(1.5 * ds, ds_max)
        elif iterations >= 5:
            ds *= 0.7
    return finish("max_points", f"max_points = {max_points} reached at mu = {ev.mu:.8g}")


# ====================================================================== collapse fold
#: a fold whose null vector has a participation below this is *local* (a few cells collapse)
GLOBAL_PARTICIPATION = 0.5


@dataclass(frozen=True)
class FrontStage:
    """One local fold of the resorption front (``follow_front``): the fold's ``mu*``, the cells
    frozen on the branch that ended there, and where its null vector lives."""

    mu_fold: float
    frozen_cells: int
    mode_radius: float
    participation: float


@dataclass(frozen=True)
class FoldResult:
    """The fold that ends the stable size-control branch on its low-``mu*`` side.

    Attributes
    ----------
    mu_collapse : the continuation estimate of the collapse boundary (None if not found): the
        fold itself when it is *global*; with ``follow_front``, the last fold of the resorption
        front (after which every cell is resorbed).
    found : ``mu_collapse`` was found.
    mu_fold : the first fold below ``mu_start`` (global or local; None if there is none).
    kind : ``"global"`` (null vector spread over the body: participation >=
        :data:`GLOBAL_PARTICIPATION`) or ``"local"`` (a few central cells collapse, the body goes on
        with a larger resorbed core, DESIGN.md point 6); None without a fold.
    status : ``"fold"``, or why not: ``"local_fold"`` (only a local fold, ``follow_front`` off),
        ``"no_steady_start"`` (the run at ``mu_start`` did not end in size control),
        ``"singular"`` (the steady-state system is singular at resorbed cells: use
        ``freeze_resorbed``), ``"start_failed"``, ``"start_unstable"``, ``"front_undecided"``, or
        the status of the last :class:`Branch`.
    message : details (always set).
    mu_start : where the run and the branch started.
    start : the steady state at ``mu_start`` (None if the run did not reach one).
    branch : the first branch (None if it was not started); ``branches`` all of them
        (one per stage of the front).
    stages : the local folds passed with ``follow_front``, in order.
    after_fold_max_real : largest real part of (S2) at the first point past the first fold
        (> 0: the branch beyond is unstable, as it must be past a fold of the stable branch).
    fold_mode_radius, fold_participation : of the first fold (:class:`Branch`).
    run_seconds, continuation_seconds, seconds : timings (all simulate runs; steady solves and
        branches; everything).
    """

    mu_collapse: float | None
    found: bool
    mu_fold: float | None
    kind: str | None
    status: str
    message: str
    mu_start: float
    start: SteadyState | None
    branch: Branch | None
    branches: tuple[Branch, ...]
    stages: tuple[FrontStage, ...]
    after_fold_max_real: float | None
    fold_mode_radius: float | None
    fold_participation: float | None
    run_seconds: float
    continuation_seconds: float
    seconds: float

    @property
    def success(self) -> bool:
        return self.found


def _point_stability(disc: Discretization, frozen: np.ndarray, point: BranchPoint) -> float:
    """Largest real part of (S2) at a branch point (living cells only)."""
    system = SteadySystem(disc, frozen)
    sub = system.at(point.mu)
    return _stability(sub, sub.linearize(*disc.split(point.x)), ~frozen)[1]


def _fold_kind(branch: Branch) -> str:
    return "global" if branch.fold_participation >= GLOBAL_PARTICIPATION else "local"


class _FoldSearch:
    """The steps of :func:`collapse_fold`, with their timings."""

    def __init__(self, params: SpheroidParameters, n: int, t_end: float, tol_mu: float,
                 max_points: int, mu_stop: float):
        from .solver import simulate

        self.simulate = simulate
        self.params, self.n, self.t_end = params, n, t_end
        self.tol_mu, self.max_points, self.mu_stop = tol_mu, max_points, mu_stop
        self.disc = Discretization(Grid(n), params)
        self.run_seconds = 0.0

    def run(self, mu: float, **kwargs):
        clock = time.perf_counter()
        run = self.simulate(replace(self.params, mu=mu), n=self.n, t_end=self.t_end,
                            max_records=4, **kwargs)
        self.run_seconds += time.perf_counter() - clock
        return run

    def branch(self, x: np.ndarray, mu: float, freeze: bool) -> Branch:
        return continue_branch(self.disc, x, mu, self.mu_stop, tol_mu=self.tol_mu,
                               freeze_resorbed=freeze, stability=False,
                               max_points=self.max_points)

    def jump(self, branch: Branch, offset: float):
        """Run from the fold state at ``mu_fold - offset``: where the dynamics goes after a local
        fold (returns the run and whether every cell ended resorbed)."""
        fold = branch.points[branch.fold_index]
        y, z = self.disc.split(fold.x)
        run = self.run(branch.mu_fold - offset, y0=y, z0=z)
        x = self.disc.combine(run.y[-1], run.z[-1])
        gone = bool(np.all(resorbed_cells(self.disc, x)))
        return run, x, gone or run.outcome == "collapse"


def collapse_fold(params: SpheroidParameters, n: int, g0: float = 1.0, *,
                  mu_start: float | None = None, t_end: float = 500.0,
                  mu_stop: float | None = None, tol_mu: float = 1e-9,
                  freeze_resorbed: bool = False, follow_front: bool = False,
                  front_offset: float = 1e-3, max_stages: int | None = None,
                  max_points: int = 200, raise_on_failure: bool = False) -> FoldResult:
    """``mu_collapse`` as the fold of the stable steady-state branch (beyond the paper).

    Simulates from the uniform ``|G| = g0`` at ``mu_start`` (default ``params.mu``, which must lie
    in the size-control region) to a size-control steady state, refines it with
    :func:`solve_steady`, then continues the branch downward in ``mu*`` (:func:`continue_branch`)
    to the first fold.

    * ``sigma* = 0``: the fold is global, the homogeneous sphere's ``-5 chi/54 - c_hat`` (to
      ~1e-11 at every ``N``): ``mu_collapse``.
    * ``sigma* != 0`` (measured: kappa = 1, p_ext = -1, chi = 6.5, sigma* = 0.15, N = 25, 50,
      with or without ``core_radius = 0.1``): the paper's model has a resorbed, singular centre
      (``status = "singular"`` unless ``freeze_resorbed``), and the first fold is *local*: the
      innermost living cell collapses, at ``mu*`` just below the start (1.66 at N = 25 and 1.79 at
      N = 50 unregularised, 1.82 with the core), and the body continues with one more resorbed cell
      (confirmed by runs on either side). That fold is not the collapse boundary and is reported
      as ``status = "local_fold"``. With ``follow_front`` the front is followed through its local
      folds (after each, a run from the fold state at ``mu_fold - front_offset`` finds the next
      branch, its resorbed cells are frozen, the continuation goes on) until a run leaves no living
      cell: the last fold is the *quasi-static* collapse boundary, a history (slowly decreasing
      ``mu*``) different from that of the bisection (a run from ``g0`` at fixed ``mu*``), and lower
      than it (bistability between a thin living shell and total collapse).

    Parameters
    ----------
    params : physical parameters (``params.mu`` is the default start).
    n : grid cells.
    g0 : uniform initial ``|G|`` of the run.
    mu_start : ``mu*`` of the run and of the first branch point.
    t_end : end time of every run.
    mu_stop : lower end of the continuation (default ``mu_start - 20 (1 + chi)``).
    tol_mu : accuracy of every fold's ``mu``.
    freeze_resorbed : freeze resorbed cells (module docstring); implied by ``follow_front``.
    follow_front : follow the resorption front through its local folds (see above).
    front_offset : how far below a local fold the run that finds the next branch is made.
    max_stages : local folds followed at most (default ``2 n``).
    max_points : branch points per branch before giving up.
    raise_on_failure : raise :class:`SolverError` instead of returning ``found = False``.

    Returns
    -------
    FoldResult
    """
    clock = time.perf_counter()
    mu_start = params.mu if mu_start is None else check_real("mu_start", mu_start)
    params = replace(params, mu=mu_start)
    mu_stop = mu_start - 20.0 * (1.0 + params.chi) if mu_stop is None else mu_stop
    max_stages = 2 * n if max_stages is None else check_int("max_stages", max_stages, lower=1)
    freeze = freeze_resorbed or follow_front
    search = _FoldSearch(params, n, t_end, tol_mu, max_points, mu_stop)
    branches: list[Branch] = []
    stages: list[FrontStage] = []
    state = {"start": None, "after": None}

    def finish(status, message, mu_collapse=None):
        found = mu_collapse is not None
        if raise_on_failure and not found:
            raise SolverError(f"collapse fold: {message}")
        first = branches[0] if branches else None
        has_fold = first is not None and first.fold_index is not None
        total = time.perf_counter() - clock
        return FoldResult(
            mu_collapse=mu_collapse, found=found, mu_fold=first.mu_fold if has_fold else None,
            kind=_fold_kind(first) if has_fold else None, status=status, message=message,
            mu_start=mu_start, start=state["start"], branch=first, branches=tuple(branches),
            stages=tuple(stages), after_fold_max_real=state["after"],
            fold_mode_radius=first.fold_mode_radius if has_fold else None,
            fold_participation=first.fold_participation if has_fold else None,
            run_seconds=search.run_seconds,
            continuation_seconds=total - search.run_seconds, seconds=total)

    run = search.run(mu_start, g0=g0)
    if run.outcome != "size_control":
        return finish("no_steady_start", f"the run at mu = {mu_start:g} ended {run.outcome!r} "
                      f"({run.reason}); start inside the size-control region")
    disc = search.disc
    start = solve_steady(disc, disc.combine(run.y[-1], run.z[-1]), mu_start,
                         freeze_resorbed=freeze)
    state["start"] = start
    if not start.converged:
        status = "singular" if start.status == "singular" else "start_failed"
        return finish(status, f"steady state at mu = {mu_start:g}: {start.message}")
    if start.stable is None:
        return finish("singular", f"the steady state at mu = {mu_start:g} has a neutral "
                      f"direction (max Re lambda = {start.max_real:.3g}, round-off of 0): "
                      f"{int(np.sum(start.resorbed))} resorbed cells at the singular centre "
                      "(DESIGN.md 5); freeze_resorbed=True or follow_front=True treats them")
    if not start.stable:
        return finish("start_unstable", f"the steady state at mu = {mu_start:g} is unstable "
                      f"(max Re lambda = {start.max_real:.3g})")
    x, mu = start.x, mu_start
    while True:
        branch = search.branch(x, mu, freeze)
        branches.append(branch)
        if not branch.fold_found:
            return finish(branch.status, f"no fold located below mu = {mu:.8g} with "
                          f"{int(np.sum(branch.frozen))} resorbed cells: {branch.message}")
        if len(branches) == 1:
            state["after"] = _point_stability(disc, branch.frozen, branch.points[-1])
        if _fold_kind(branch) == "global" and not stages:
            return finish("fold", f"global fold: {branch.message}", branch.mu_fold)
        where = (f"fold at mu = {branch.mu_fold:.10g} with {int(np.sum(branch.frozen))} "
                 f"resorbed cells, mode radius {branch.fold_mode_radius:.3g}, participation "
                 f"{branch.fold_participation:.3g}")
        if not follow_front:
            return finish("local_fold", f"local {where}: the innermost living cells collapse "
                          "and the body continues with a larger resorbed core, so this is not "
                          "the collapse boundary; use follow_front=True or the bisection of "
                          "analysis.boundary")
        stages.append(FrontStage(branch.mu_fold, int(np.sum(branch.frozen)),
                                 branch.fold_mode_radius, branch.fold_participation))
        if len(stages) > max_stages:
            return finish("front_undecided", f"max_stages = {max_stages} local folds passed; "
                          f"last {where}")
        jump, x, collapsed = search.jump(branch, front_offset)
        if collapsed:
            return finish("fold", f"the front ran through the body: after the {where} no cell "
                          f"is left ({len(stages)} folds followed)", branch.mu_fold)
        if jump.outcome != "size_control":
            return finish("front_undecided", f"after the {where} the run at "
                          f"mu = {branch.mu_fold - front_offset:.8g} ended {jump.outcome!r} "
                          f"({jump.reason})")
        mu = branch.mu_fold - front_offset
