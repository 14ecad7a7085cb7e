"""The data layout shared by the compiled kernels and their callers (no numba needed).

The compiled kernels, just-in-time (:mod:`spheroid.kernels.compiled`, :mod:`spheroid.kernels.dae_compiled`) or
ahead of time (:mod:`spheroid.kernels.aot`), take the model as the flat arrays of :func:`model_arrays`,
work on the banded Jacobian with bandwidths :data:`LOWER`, :data:`UPPER`, and keep the state of
a BDF step in two vectors indexed as below. This module holds that contract so that a run on the
ahead-of-time module imports neither numba nor the just-in-time kernels.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LOWER", "UPPER", "model_arrays", "RUNNING", "FINISHED", "STEP_TOO_SMALL",
           "JACOBIAN_OVERFLOW", "SINGULAR"]

LOWER, UPPER = 5, 5  # bandwidths of d Phi / d x in the per-cell ordering

#: float state of a BDF step: time, step, end time, tolerances, Newton tolerance
_T, _H, _T_BOUND, _RTOL, _ATOL, _NEWTON_TOL = range(6)
#: integer state: order, equal steps, Jacobian current, LU valid, counts
_ORDER, _N_EQUAL, _JAC_CURRENT, _LU_VALID, _NFEV, _NJEV, _NLU, _NEWTON = range(8)
#: return codes of the compiled BDF step
RUNNING, FINISHED, STEP_TOO_SMALL, JACOBIAN_OVERFLOW, SINGULAR = 0, 1, -1, -2, -3


def model_arrays(disc) -> tuple[np.ndarray, np.ndarray]:
    """``(per_cell, par)`` of a :class:`~spheroid.model.discretization.Discretization`: the per-cell
    constants ``(log V0_k, log((R_{k-1}+R_k)/2), sigma_k, V0_k)`` as a ``(4, n)`` array and the
    parameters ``(kappa, mu, chi, p_ext, log g_floor, floor width, ell, ell_g)``; ``ell = 0`` is
    the paper's uniform ``sigma``, ``ell > 0`` the anisotropy in the current configuration
    (``sigma_k`` times ``S(r_c/ell)``, :mod:`spheroid.model.discretization`); ``ell_g`` is
    ``params.growth_gradient``, the length of the gradient regularisation of the growth law
    (0, the paper's model: no term)."""
    log_volumes = np.asarray(disc.log_volumes, dtype=float)
    per_cell = np.ascontiguousarray(np.stack((log_volumes, disc.log_mean_nodes,
                                              np.asarray(disc.sigma, dtype=float),
                                              np.exp(log_volumes))))
    p = disc.params
    ell = p.ell if p.anisotropy == "current" else 0.0
    par = np.array([p.kappa, p.mu, p.chi, disc.load, disc.log_floor, disc.floor_width, ell,
                    p.growth_gradient])
    return per_cell, par
