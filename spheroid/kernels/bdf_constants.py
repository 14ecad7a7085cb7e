"""The constants of the variable-order BDF method, read by both steppers.

The Python stepper (:class:`spheroid.integrate.dae.BDFDAE`) and the compiled step
(:func:`spheroid.kernels.dae_compiled.bdf_step`) take them from here: plain BDF coefficients in
backward-difference form (Shampine & Reichelt 1997, no NDF modification), the Newton iteration
limit and the bounds of a step-size change. The compiled code freezes these values, so this
module is part of the compiled code's cache key (:mod:`spheroid.kernels.closure`).
"""

import numpy as np

__all__ = ["MAX_ORDER", "NEWTON_MAXITER", "MIN_FACTOR", "MAX_FACTOR", "GAMMA", "ALPHA",
           "ERROR_CONST"]

MAX_ORDER = 5
NEWTON_MAXITER = 6
MIN_FACTOR, MAX_FACTOR = 0.2, 10.0

GAMMA = np.concatenate(([0.0], np.cumsum(1.0 / np.arange(1, MAX_ORDER + 1))))
ALPHA = GAMMA.copy()  # plain BDF: alpha_k = gamma_k
ERROR_CONST = 1.0 / np.arange(1, MAX_ORDER + 2)
