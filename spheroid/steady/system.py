"""The steady-state system (S1) of the discrete spheroid and the stability (S2) of its zeros.

A steady state is a zero of the combined system of :mod:`spheroid.model.discretization`,

.. math:: \\Phi(x; \\mu) = \\begin{pmatrix} F(y, z; \\mu) \\\\ E(y, z) \\end{pmatrix} = 0,
          \\qquad x = (\\log\\gamma_{R,k}, \\log\\gamma_{\\theta,k}, q_k, \\rho_k)_{k=1..N},
          \\tag{S1}

growth rates zero *and* elastic equilibrium (rows ``4k, 4k+1`` and ``4k+2, 4k+3`` of
:meth:`Discretization.dae_residual`). Only the rate rows depend on ``mu``:
``d Phi_rate / d mu`` is the resorption damping factor of the cell (1 for a living cell).

The growth dynamics on the equilibrium manifold ``E = 0`` is ``dy/dt = F(y, z(y))`` with the
Jacobian (implicit-function theorem, as in :mod:`spheroid.solver`)

.. math:: \\frac{dF}{dy} = F_y - F_z E_z^{-1} E_y , \\tag{S2}

a dense ``2N x 2N`` matrix; the steady state is linearly stable iff all its eigenvalues have
negative real part. ``det dPhi/dx = det E_z det (S2)``, so the banded Jacobian of (S1) is singular
exactly where (S2) has a zero eigenvalue: at a fold of the branch, or along a neutral direction.
Resorbed cells make (S1) singular; docs/numerics.md ("Steady states") says how, with measurements.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.linalg import solve_banded
from scipy.linalg.lapack import dgbtrf, dgbtrs

from symbolic.errors import SolverError

from ..model.discretization import Discretization, Linearization
from ..model.layout import LR, LT, SLOTS

__all__ = ["Evaluation", "NEUTRAL_TOLERANCE", "SteadySystem", "floor_values", "reduced_jacobian",
           "resorbed_cells", "linear_stability"]

_LOWER, _UPPER = Discretization.DAE_LOWER, Discretization.DAE_UPPER

@dataclass
class Evaluation:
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
    last_pivot : smallest relative pivot of the last LU (:meth:`factor`), NaN before the first.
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
        self.last_pivot = math.nan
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
            # the kernels of the base discretisation: looking them up again per mu* costs
            # more than an evaluation of (S1)
            disc = Discretization(self.disc.grid, replace(self.disc.params, mu=mu),
                                  load=self.disc.load,
                                  resorption_floor=math.exp(self.disc.log_floor),
                                  kernels=self.disc.kernels)
            self._discs[mu] = disc
        return disc

    def evaluate(self, x: np.ndarray, mu: float) -> Evaluation | None:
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
        return Evaluation(x, float(mu), lin, phi, scale)

    def jacobian(self, ev: Evaluation) -> np.ndarray:
        """``dPhi/dx`` in band storage ``(l, u) = (5, 5)``, frozen rows made identity rows."""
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

    def dphi_dmu(self, ev: Evaluation) -> np.ndarray:
        """``d Phi / d mu``: the damping factor of each cell on its two rate rows, 0 elsewhere
        (``m_R``, ``m_theta`` contain ``+mu``; the damping's switch is a kink, not differentiated)."""
        _, factor, _ = self.at(ev.mu).damping(ev.lin)
        out = np.zeros(self.size)
        out[LR::SLOTS] = out[LT::SLOTS] = np.where(self.frozen, 0.0, factor)
        return out

    def raw_rates(self, ev: Evaluation) -> np.ndarray:
        """Undamped ``d log|G|/dt`` per cell (``F_R + 2 F_theta`` before the resorption damping)."""
        raw, _, _ = self.at(ev.mu).damping(ev.lin)
        return raw[0] + 2.0 * raw[1]

    # ------------------------------------------------------------------ banded algebra
    def factor(self, ab: np.ndarray):
        """LU of a banded matrix (LAPACK ``dgbtrf``); None if a pivot is exactly zero.

        The smallest relative pivot of this LU is kept in :attr:`last_pivot` in either case
        (0.0 for an exactly zero pivot, as at a cell whose rate rows vanish identically).
        """
        work = np.zeros((2 * _LOWER + _UPPER + 1, ab.shape[1]))
        work[_LOWER:] = ab
        lu, piv, info = dgbtrf(work, _LOWER, _UPPER)
        self.factorizations += 1
        if info < 0:
            raise SolverError(f"steady state: LAPACK dgbtrf info {info}")
        # dgbtrf completes the factorisation when a pivot is exactly zero (info > 0)
        self.last_pivot = 0.0 if info > 0 else self.smallest_pivot((lu, piv))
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
    :mod:`spheroid.integrate.outcome`, applied to the undamped rates (they keep their sign at the floor,
    where the damped ones vanish)."""
    y, z = disc.split(x)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        lin = disc.linearize(y, z)
        raw, _, _ = disc.damping(lin)
    return (lin.log_g < math.log(resorbed_size)) & (np.max(raw, axis=0) < 0)


def floor_values(disc: Discretization, x: np.ndarray, cells: np.ndarray) -> np.ndarray:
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


def linear_stability(disc: Discretization, lin: Linearization, living: np.ndarray):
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