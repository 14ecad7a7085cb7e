"""Elementary functions of the compiled kernels: ``logaddexp`` as numpy computes it, a block
exponential that the compiler vectorises, and the kinematic residual near a solution.
"""

from __future__ import annotations

import math

import numpy as np

from .closure import kernel

_LOG2 = math.log(2.0)


@kernel()
def _logaddexp(x, y):
    """``log(e^x + e^y)`` as numpy computes it (exact for ``x = -inf``)."""
    if x == y:
        return x + _LOG2
    tmp = x - y
    if tmp > 0:
        return x + math.log1p(math.exp(-tmp))
    if tmp <= 0:
        return y + math.log1p(math.exp(tmp))
    return tmp


@kernel()
def _kinematic(rho, r, outer):
    """The kinematic residual ``rho_k - log(r_{k-1}^3 + 3 v_k) / 3`` from ``outer = r_{k-1}^3 +
    3 v_k`` and ``r = r_k = exp(rho_k)``. Near a solution ``outer / r^3 = 1 + t`` with small
    ``t``, and the residual is ``-log(1 + t) / 3 = -(2/3) atanh(t / (2 + t))``, summed here as
    its series to ``z^9`` (the next term is below ``1e-22`` relative for ``|t| < 1e-2``); the
    logarithm otherwise."""
    t = outer / (r * r * r) - 1.0
    if abs(t) < 1e-2:
        z = t / (2.0 + t)
        z2 = z * z
        return (-2.0 / 3.0) * z * (1.0 + z2 * (1.0 / 3.0 + z2 * (0.2 + z2 * (1.0 / 7.0
                                                                        + z2 / 9.0))))
    return rho - math.log(outer) / 3.0


# exp(x) = 2^k exp(r), x = k log 2 + r with |r| <= log(2)/2 (log 2 in two parts, Cody and Waite)
# and exp(r) by its Taylor polynomial to r^13 (remainder below 4e-18 relative)
_INV_LN2 = 1.0 / math.log(2.0)
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_EXP_CLAMP = 700.0
_ROUND_SHIFT = 1.5 * 2.0**52  # x + this - this is x rounded to an integer, for |x| < 2^51
_ROUND_SHIFT_BITS = int(np.array(_ROUND_SHIFT).view(np.int64))


@kernel()
def _exp_block(v):
    """``v <- exp(v)`` in place, within an ulp or so of :func:`math.exp` for ``|v| <= 700``
    (arguments beyond are clamped to +-700, NaN gives NaN or a finite value: the callers use
    only the values of arguments in range). Plain arithmetic that the compiler vectorises, where
    a loop of :func:`math.exp` calls is not: ``k`` is rounded by adding and subtracting
    ``1.5 * 2^52``, whose last bits are then ``k`` itself, so that ``2^k`` is formed by integer
    operations on that bit pattern (no rounding function, no conversion to an integer)."""
    n = v.size
    shifted = np.empty(n)
    for i in range(n):
        a = v[i]
        a = -_EXP_CLAMP if a < -_EXP_CLAMP else a
        a = _EXP_CLAMP if a > _EXP_CLAMP else a
        t = a * _INV_LN2 + _ROUND_SHIFT
        k = t - _ROUND_SHIFT
        r = (a - k * _LN2_HI) - k * _LN2_LO
        p = 1.0 / 6227020800.0
        p = p * r + 1.0 / 479001600.0
        p = p * r + 1.0 / 39916800.0
        p = p * r + 1.0 / 3628800.0
        p = p * r + 1.0 / 362880.0
        p = p * r + 1.0 / 40320.0
        p = p * r + 1.0 / 5040.0
        p = p * r + 1.0 / 720.0
        p = p * r + 1.0 / 120.0
        p = p * r + 1.0 / 24.0
        p = p * r + 1.0 / 6.0
        p = p * r + 0.5
        p = p * r + 1.0
        p = p * r + 1.0
        v[i] = p
        shifted[i] = t
    bits = shifted.view(np.int64)
    for i in range(n):
        bits[i] = (bits[i] - _ROUND_SHIFT_BITS + 1023) << 52  # 2^k
    for i in range(n):
        v[i] *= shifted[i]
