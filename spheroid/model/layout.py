"""The state layout of the discrete spheroid, owned here and used by every kernel and by results.

* The combined state ``x`` holds four slots per cell, ``(lR_k, lT_k, q_k, rho_k)``
  (:data:`SLOTS`, :data:`LR` ... :data:`RHO`); the growth state ``y = (lR_1..lR_n, lT_1..lT_n)``
  and the elastic state ``z = (q_1, rho_1, q_2, ...)`` are its two halves (:func:`combine`,
  :func:`split`, :func:`sub_index`).
* The model enters the kernels as the arrays of :func:`model_arrays`: per-cell constants
  (rows ``PC_*``) and parameters (entries ``P_*``); the kernels' per-cell table has the columns
  ``C_*``.
* The Jacobian ``d Phi / d x`` is banded with :data:`LOWER`, :data:`UPPER` in ``x``; the state of
  a compiled BDF step lives in two vectors indexed by ``_T ...`` and ``_ORDER ...``.

This module needs numpy only, so a run on the ahead-of-time kernels imports neither numba nor
the just-in-time kernels.
"""

from __future__ import annotations

import numpy as np

__all__ = ["SLOTS", "LR", "LT", "Q", "RHO", "LOWER", "UPPER", "combine", "split", "sub_index",
           "model_arrays", "WORK_COLUMNS", "TABLE_COLUMNS", "RUNNING", "FINISHED",
           "STEP_TOO_SMALL", "JACOBIAN_OVERFLOW", "SINGULAR"]

#: slots per cell of the combined state, and their places
SLOTS = 4
LR, LT, Q, RHO = range(SLOTS)
LOWER, UPPER = 5, 5  # bandwidths of d Phi / d x in the per-cell ordering

#: rows of the per-cell constants of model_arrays
PC_LOG_V0, PC_LOG_MEAN, PC_SIGMA, PC_V0 = range(4)
#: entries of the parameter vector of model_arrays
P_KAPPA, P_MU, P_CHI, P_LOAD, P_LOG_FLOOR, P_FLOOR_WIDTH, P_ELL, P_ELL_G = range(8)

#: columns of the kernels' per-cell table: the cell quantities of the Jacobian's work array ...
(C_LOG_G, C_B, C_U, C_R_SQ, C_KIN, C_T_R, C_T_T, C_M_R, C_M_T, C_THETA, C_PHI,
 C_Q) = range(12)
WORK_COLUMNS = 12
#: ... and those of the full table (kernels.assembly.cell_table): the cell's anisotropy, raw
#: rates, damping factors and the gradient regularisation's rates and fade factor
(C_SIGMA, C_RAW_R, C_RAW_T, C_FACTOR, C_DFACTOR, C_DEV, C_GRAD_R, C_GRAD_T,
 C_FADE) = range(12, 21)
TABLE_COLUMNS = 21

#: float state of a BDF step: time, step, end time, tolerances, Newton tolerance
_T, _H, _T_BOUND, _RTOL, _ATOL, _NEWTON_TOL = range(6)
#: integer state: order, equal steps, Jacobian current, LU valid, counts
_ORDER, _N_EQUAL, _JAC_CURRENT, _LU_VALID, _NFEV, _NJEV, _NLU, _NEWTON = range(8)
#: return codes of the compiled BDF step
RUNNING, FINISHED, STEP_TOO_SMALL, JACOBIAN_OVERFLOW, SINGULAR = 0, 1, -1, -2, -3


def combine(y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The combined state ``x`` (per cell ``lR, lT, q, rho``) from ``y`` and ``z``; also for a
    stack of states (leading axes kept)."""
    y, z = np.asarray(y, dtype=float), np.asarray(z, dtype=float)
    n = y.shape[-1] // 2
    x = np.empty(y.shape[:-1] + (SLOTS * n,))
    x[..., LR::SLOTS], x[..., LT::SLOTS] = y[..., :n], y[..., n:]
    x[..., Q::SLOTS], x[..., RHO::SLOTS] = z[..., 0::2], z[..., 1::2]
    return x


def split(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`combine`: ``(y, z)``."""
    x = np.asarray(x, dtype=float)
    y = np.concatenate((x[..., LR::SLOTS], x[..., LT::SLOTS]), axis=-1)
    z = np.empty(x.shape[:-1] + (x.shape[-1] // 2,))
    z[..., 0::2], z[..., 1::2] = x[..., Q::SLOTS], x[..., RHO::SLOTS]
    return y, z


def sub_index(n: int) -> tuple[np.ndarray, np.ndarray]:
    """For every index of ``x``: whether it is a growth unknown (or rate row), and its index in
    ``y`` (growth) or ``z`` (elastic; the force balance and kinematic rows likewise)."""
    k = np.repeat(np.arange(n), SLOTS)
    slot = np.tile(np.arange(SLOTS), n)
    growth = slot < Q
    index = np.where(growth, k + n * (slot == LT), 2 * k + (slot == RHO))
    return growth, index


def model_arrays(disc) -> tuple[np.ndarray, np.ndarray]:
    """``(per_cell, par)`` of a :class:`~spheroid.model.discretization.Discretization`: the
    per-cell constants ``(log V0_k, log((R_{k-1}+R_k)/2), sigma_k, V0_k)`` as a ``(4, n)`` array
    and the parameters ``(kappa, mu, chi, p_ext, log g_floor, floor width, ell, ell_g)``;
    ``ell = 0`` is the paper's uniform ``sigma``, ``ell > 0`` the anisotropy in the current
    configuration; ``ell_g`` the length of the gradient regularisation of the growth law (0, the
    paper's model: no term)."""
    log_volumes = np.asarray(disc.log_volumes, dtype=float)
    per_cell = np.ascontiguousarray(np.stack((log_volumes, disc.log_mean_nodes,
                                              np.asarray(disc.sigma, dtype=float),
                                              np.exp(log_volumes))))
    p = disc.params
    ell = p.ell if p.anisotropy == "current" else 0.0
    par = np.array([p.kappa, p.mu, p.chi, disc.load, disc.log_floor, disc.floor_width, ell,
                    p.growth_gradient])
    return per_cell, par
