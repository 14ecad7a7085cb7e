"""Initial growth fields: uniform, or uniform with smooth seeded noise (the paper's Fig. 6).

The noise is a function of the initial radius ``R``, sampled at cell centroids, so grids of every
size see the same continuous initial condition (needed for convergence studies):

.. math:: \\log\\gamma_i(R) = \\tfrac13 \\log g_0 + A\\, \\xi_i(R), \\qquad
          \\xi_i(R) = \\frac{\\sum_{m=1}^{M} c_{i,m} \\cos(m \\pi R)}{\\max_R |\\sum_m c_{i,m}
          \\cos(m\\pi R)|},

with independent ``c_{i,m} ~ N(0, 1)/m`` for ``i = R, theta`` from ``numpy.random.default_rng(seed)``
and ``M = 8`` modes. Cosines keep the field smooth and even at the centre. ``A`` is the
``noise`` amplitude (relative size of the fluctuations of each growth stretch).
"""

from __future__ import annotations

import numpy as np

from symbolic.errors import MAGNITUDE_MAX, ParameterError, check_real, check_seed

from .discretization import Grid

__all__ = ["NOISE_MODES", "smooth_noise", "initial_growth"]

NOISE_MODES = 8
_FINE = np.linspace(0.0, 1.0, 4001)


def smooth_noise(radius: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One smooth random field on ``[0, 1]``, normalised to max |xi| = 1, at ``radius``."""
    m = np.arange(1, NOISE_MODES + 1)
    coefficients = rng.standard_normal(NOISE_MODES) / m
    fine = np.cos(np.pi * np.outer(_FINE, m)) @ coefficients
    values = np.cos(np.pi * np.outer(radius, m)) @ coefficients
    return values / np.max(np.abs(fine))


def initial_growth(grid: Grid, g0: float = 1.0, noise: float = 0.0,
                   seed: int | None = None) -> np.ndarray:
    """The initial ODE state ``y = (log gamma_R, log gamma_theta)`` per cell.

    Parameters
    ----------
    grid : the cells.
    g0 : initial ``|G|`` (uniform part), ``> 0``.
    noise : amplitude ``A`` of the smooth noise in ``log gamma`` (0 for a uniform start).
    seed : seed of the noise; required when ``noise > 0`` so that runs are reproducible.
    """
    g0 = check_real("g0", g0, lower=0.0, lower_open=True, upper=MAGNITUDE_MAX)
    seed = check_seed("seed", seed)
    noise = check_real("noise", noise, lower=0.0, upper=1.0)
    base = np.full(grid.n, np.log(g0) / 3.0)
    if noise == 0.0:
        return np.concatenate((base, base))
    if seed is None:
        raise ParameterError("`seed` is required when `noise` > 0 (runs must be reproducible)")
    rng = np.random.default_rng(seed)
    xi_r = smooth_noise(grid.centroids, rng)
    xi_t = smooth_noise(grid.centroids, rng)
    return np.concatenate((base + noise * xi_r, base + noise * xi_t))
