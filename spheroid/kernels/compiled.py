"""Compiled kernels of the discrete spheroid (optional, needs numba: ``pip install .[fast]``).

The numpy implementation of :mod:`spheroid.model.discretization` is the reference; this module
evaluates the same quantities cell by cell in loops compiled by ``numba.njit``:

* :func:`dae_residual`: the semi-explicit system ``M x' = Phi(x)`` (growth rates
  ``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta`` with the resorption damping and,
  for ``growth_gradient > 0``, the gradient regularisation of the growth law, the
  discrete force balance of ``eq:full-sphere-stress-balance`` and the kinematic recurrence) and
  the scale of every row;
* :func:`dae_jacobian`: ``d Phi / d x`` in LAPACK band storage ``(l, u) = (5, 5)``;
* :func:`band_factor` / :func:`band_solve`: a banded LU with partial pivoting (the algorithm of
  LAPACK ``dgbtf2``/``dgbtrs``, same storage, same pivots), so that a whole Newton iteration of
  the integrator runs without returning to Python;
* :func:`band_factor_columns` / :func:`band_solve_columns`: the same LU for the BDF-DAE's
  iteration matrix, bandwidths fixed to ``(LOWER, UPPER)``, in column-major band storage (each
  column of the band contiguous) with reciprocal pivots.

The per-cell model (stresses, mechanical growth rates, their partial derivatives, the growth
penalty ``h``) is not written here: it is the generated :mod:`symbolic._generated_scalar`,
compiled as is, in the form that takes ``exp(q)`` and ``exp(2b)`` (``cell_values_exp``,
``cell_partials_exp``), with the logarithmic form for cells beyond the range where the products
of exponentials are safe. A cell's geometry is taken from the node radii ``exp(rho)`` by sums
and quotients, and the four exponentials of every cell are evaluated in one vectorised block
(:func:`_exp_block`). ``tests/test_spheroid_compiled.py`` checks that both paths agree to
``1e-12``.

Compiled code is cached on disk (``cache=True``). Numba writes the cache next to this file, or,
where the package directory is read-only, in its user-wide cache directory; ``NUMBA_CACHE_DIR``
overrides both.

The state ``x`` is in the per-cell ordering ``(lR_k, lT_k, q_k, rho_k)`` of
:meth:`spheroid.model.discretization.Discretization.combine`; the model enters as the arrays of
:func:`model_arrays`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from symbolic import _generated_scalar as _scalar

from ..model.layout import LOWER, UPPER, model_arrays
from .closure import keyed_cache, kernel

__all__ = ["model_arrays", "dae_residual", "dae_jacobian", "band_factor", "band_solve",
           "band_factor_columns", "band_solve_columns", "BAND_ROWS", "LOWER", "UPPER"]

_LOG2 = math.log(2.0)
_LOG3 = math.log(3.0)

_cell_values = keyed_cache(njit(_scalar.cell_values))
_cell_partials = keyed_cache(njit(_scalar.cell_partials))
_cell_values_exp = keyed_cache(njit(_scalar.cell_values_exp))
_cell_partials_exp = keyed_cache(njit(_scalar.cell_partials_exp))
_h = keyed_cache(njit(_scalar.h_logistic))
_log_slope = keyed_cache(njit(_scalar.log_slope_logistic))

# per-cell quantities stored by _cells, one column each
_LOG_G, _B, _U, _R_SQ, _KIN, _T_R, _T_T, _M_R, _M_T, _THETA, _PHI, _Q = range(12)
_NCOL = 12
# the columns in which dae_residual keeps, for the pass of the gradient regularisation, the
# logistic of log|G| (the residual does not use theta and phi)
_S, _SC = _THETA, _PHI
# entries of the parameter vector of model_arrays
_KAPPA, _MU, _CHI, _LOAD, _LOG_FLOOR, _FLOOR_WIDTH, _ELL, _ELL_G = range(8)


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
def _anisotropy(rho_in, rho, sigma, ell):
    """``sigma S(r_c/ell)`` of a cell and its derivatives with respect to ``rho_{k-1}`` and
    ``rho_k`` (``S(x) = 1 - exp(-x^2)``, ``r_c^3 = (r_{k-1}^3 + r_k^3)/2``); ``sigma`` and zeros
    for ``ell = 0``."""
    if ell <= 0.0:
        return sigma, 0.0, 0.0
    cubes = _logaddexp(3.0 * rho_in, 3.0 * rho)
    x_sq = math.exp(2.0 * ((cubes - _LOG2) / 3.0 - math.log(ell)))
    slope = sigma * 2.0 * x_sq * math.exp(-x_sq)
    return (-sigma * math.expm1(-x_sq), slope * math.exp(3.0 * rho_in - cubes),
            slope * math.exp(3.0 * rho - cubes))


# the linear-space form of a cell (:func:`_cell`) is taken where none of its products can leave
# the range of normal floating-point numbers: |q| and |2b| below _EXP_RANGE (so that
# |A|^2 alpha_theta^-4 stays below e^600), |rho| below _RHO_RANGE (r^3 below e^600), |log v|
# and |log(|G| V0)| below _LOG_V_RANGE, |log|G|| below _LOG_G_RANGE
_EXP_RANGE = 150.0
_HOOP_SQ_MIN, _HOOP_SQ_MAX = math.exp(-_EXP_RANGE), math.exp(_EXP_RANGE)
_RHO_RANGE = 200.0
_LOG_V_RANGE = 600.0
_LOG_G_RANGE = 700.0


@kernel()
def _cell_in_logs(l_t, q, rho_in, rho, log_v, log_mean, sigma0, kappa, mu, ell):
    """:func:`_cell`'s values for any state (``-inf`` for the centre's ``rho_in``): the
    geometry by ``logaddexp`` and the stresses and rates by :func:`_scalar.cell_values`, the
    same operations as the numpy reference."""
    pair = _logaddexp(rho_in, rho)
    b = pair - (_LOG2 + log_mean) - l_t
    outer = _logaddexp(3.0 * rho_in, _LOG3 + log_v)
    sigma, _, _ = _anisotropy(rho_in, rho, sigma0, ell)
    t_r, t_t, m_r, m_t = _cell_values(q, b, kappa, mu, sigma)
    return (b, math.exp(log_v - pair), math.exp(2.0 * rho), rho - outer / 3.0, t_r, t_t, m_r,
            m_t, math.exp(rho_in - pair), math.exp(3.0 * rho_in - outer))


@kernel(inline="always")
def _cell(l_r, l_t, q, rho, rho_in, r_in, cube_in, in_range, log_v0, v0, log_mean, sigma0,
          kappa, mu, ell, full, r, e, hoop_exp, det_a):
    """The quantities of a cell of :class:`~spheroid.model.discretization.Linearization`,
    ``(log|G|, s, sc, b, U, r_k^2, kinematic residual, T_R, T_theta, m_R, m_theta, theta, phi,
    r_k)`` (``s, sc`` of :func:`_logistic`)
    (``b``, ``theta`` and ``phi``, which only the Jacobian needs, if ``full``, else zeros),
    from its state ``(lR, lT, q, rho)``, ``rho_{k-1}`` and, if ``in_range``, ``r_{k-1}`` and its
    cube, its constants (:func:`model_arrays`), the parameters (scalar arguments only: a call
    per cell passes no array) and the exponentials of :func:`_exponents` (``r = exp(rho)``,
    ``e = exp(-|log|G||)``, ``hoop_exp``, ``det_a = exp(q)``), which need only be right where
    the arguments are in the range of the linear-space form.

    They are formed from the radii ``r = exp(rho)``, ``|A| = exp(q)``, ``alpha_theta^2 =
    exp(2 b)`` (from ``r_{k-1} + r_k``, without its logarithm) and ``exp(-|log|G||)`` (which
    also gives the volume ``v = |A| |G| V0``) by products and quotients: four exponentials per
    cell (and a logarithm where
    the kinematic recurrence is far from satisfied, :func:`_kinematic`) where the logarithmic
    form takes thirteen. A cell whose values could leave the floating-point
    range that way (see ``_EXP_RANGE``) is taken by :func:`_cell_in_logs`."""
    log_g = l_r + 2.0 * l_t
    log_v = q + log_g + log_v0
    sum_r = r_in + r
    # alpha_theta^2 = ((r_{k-1} + r_k) / (R_{k-1} + R_k))^2 exp(-2 lT), log_mean the log of the
    # mean of the reference radii
    hoop_sq = sum_r * sum_r * hoop_exp
    if not (in_range and abs(rho) < _RHO_RANGE and abs(q) < _EXP_RANGE
            and abs(log_v) < _LOG_V_RANGE and abs(log_g) < _LOG_G_RANGE
            and abs(log_g + log_v0) < _LOG_V_RANGE
            and _HOOP_SQ_MIN < hoop_sq < _HOOP_SQ_MAX):
        b, u, r_sq, kin, t_r, t_t, m_r, m_t, theta, phi = _cell_in_logs(
            l_t, q, rho_in, rho, log_v, log_mean, sigma0, kappa, mu, ell)
        s, sc = _logistic(log_g)
        return log_g, s, sc, b, u, r_sq, kin, t_r, t_t, m_r, m_t, theta, phi, math.exp(rho)
    if log_g > 0:  # as _logistic
        s, sc, growth = 1.0 / (1.0 + e), e / (1.0 + e), 1.0 / e
    else:
        s, sc, growth = e / (1.0 + e), 1.0 / (1.0 + e), e
    v = det_a * (growth * v0)
    outer = cube_in + 3.0 * v
    if ell > 0.0:
        sigma, _, _ = _anisotropy(rho_in, rho, sigma0, ell)
    else:
        sigma = sigma0
    t_r, t_t, m_r, m_t = _cell_values_exp(q, det_a, hoop_sq, kappa, mu, sigma)
    b = theta = phi = 0.0
    if full:
        b = 0.5 * math.log(hoop_sq)
        theta = r_in / sum_r
        phi = cube_in / outer
    return (log_g, s, sc, b, v / sum_r, r * r, _kinematic(rho, r, outer), t_r, t_t, m_r, m_t,
            theta, phi, r)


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


@kernel()
def _exponents(x, per_cell):
    """The four exponentials of every cell that :func:`_cell` takes, in one array of ``4n``:
    ``exp(rho_k)``, ``exp(-|log|G_k||)``, ``exp(-2 (lT_k + log(R_{k-1} + R_k)))`` and
    ``exp(q_k)``, by :func:`_exp_block`."""
    n = per_cell.shape[1]
    ex = np.empty(4 * n)
    for k in range(n):
        l_r, l_t = x[4 * k], x[4 * k + 1]
        ex[k] = x[4 * k + 3]
        ex[n + k] = -abs(l_r + 2.0 * l_t)
        ex[2 * n + k] = -2.0 * (l_t + _LOG2 + per_cell[1, k])
        ex[3 * n + k] = x[4 * k + 2]
    _exp_block(ex)
    return ex


@kernel()
def _cells(x, per_cell, par, w):
    """Fill ``w`` (shape ``(n, 12)``) with the quantities of every cell (:func:`_cell`) at the
    state ``x``, for the Jacobian; returns the exponentials of :func:`_exponents`."""
    n = per_cell.shape[1]
    kappa, mu, ell = par[_KAPPA], par[_MU], par[_ELL]
    ex = _exponents(x, per_cell)
    rho_in = -np.inf
    r_in = cube_in = 0.0
    in_range = True  # whether r_in and cube_in hold r_{k-1} and its cube
    for k in range(n):
        rho = x[4 * k + 3]
        l_r, l_t, q = x[4 * k], x[4 * k + 1], x[4 * k + 2]
        (w[k, _LOG_G], _, _, w[k, _B], w[k, _U], w[k, _R_SQ], w[k, _KIN], w[k, _T_R],
         w[k, _T_T], w[k, _M_R], w[k, _M_T], w[k, _THETA], w[k, _PHI], r) = _cell(
            l_r, l_t, q, rho, rho_in, r_in, cube_in, in_range, per_cell[0, k], per_cell[3, k],
            per_cell[1, k], per_cell[2, k], kappa, mu, ell, True, ex[k], ex[n + k],
            ex[2 * n + k], ex[3 * n + k])
        w[k, _Q] = q
        rho_in, r_in, cube_in = rho, r, r * r * r
        in_range = abs(rho) < _RHO_RANGE
    return ex


@kernel()
def _logistic(log_g):
    """``(s, sc) = (g/(1+g), 1/(1+g))`` from ``log g``, with one exponential that cannot
    overflow."""
    if log_g > 0:
        e = math.exp(-log_g)
        return 1.0 / (1.0 + e), e / (1.0 + e)
    e = math.exp(log_g)
    return e / (1.0 + e), 1.0 / (1.0 + e)


@kernel()
def _damping(log_g, raw_r, raw_t, log_floor, width):
    """Resorption damping factor of a cell and its derivative with respect to ``log|G|``."""
    xf = (log_g - log_floor) / width
    if xf < 1.0 and raw_r + 2.0 * raw_t < 0:
        xa = min(max(xf, 0.0), 1.0)
        dfactor = 6.0 * xa * (1.0 - xa) / width if 0.0 < xa < 1.0 else 0.0
        return xa * xa * (3.0 - 2.0 * xa), dfactor
    return 1.0, 0.0


@kernel()
def _deviatoric(log_g, factor, log_floor, width):
    """``f_d`` and its derivative (:meth:`~spheroid.model.discretization.Discretization.deviatoric_factor`)."""
    xa = min(max(2.0 * (log_g - log_floor) / width - 1.0, 0.0), 1.0)
    if xa >= 1.0:
        return 1.0, 0.0
    ddev = 12.0 * xa * (1.0 - xa) / width if 0.0 < xa < 1.0 else 0.0
    return xa * xa * (3.0 - 2.0 * xa), ddev


@kernel()
def _mix(log_g, factor, dfactor, raw_r, raw_t, log_floor, width):
    """The damped rates as ``P raw`` (:meth:`~spheroid.model.discretization.Discretization.mixing`):
    ``(P_RR, P_RT, P_TR, P_TT, G_R, G_T)``."""
    dev, ddev = _deviatoric(log_g, factor, log_floor, width)
    a, c = dev, (factor - dev) / 3.0
    da, dc = ddev, (dfactor - ddev) / 3.0
    return (a + c, 2.0 * c, c, a + 2.0 * c,
            (da + dc) * raw_r + 2.0 * dc * raw_t, dc * raw_r + (da + 2.0 * dc) * raw_t)


@kernel()
def _gradient(x, k, n, ell_g, v0, log_floor, width):
    """The gradient regularisation of the growth law in the rates of cell ``k``
    (:meth:`~spheroid.model.discretization.Discretization.gradient_rates`, the tensor Laplacian
    ``ell_g^2 (Delta lR - 4 (lR - lT)/R^2, Delta lT + 2 (lR - lT)/R^2)`` of the growth laws
    ``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta`` in finite volumes) from the
    ``lR, lT`` of the cell and its neighbours in ``x``: ``(g_R, g_theta, inner, outer,
    centre, d_inner, d_outer)``, the coefficients those rates are linear in (``inner``,
    ``outer`` of the cell's faces at ``R = k/n`` and ``(k+1)/n``, ``k`` counted from 0, each
    times the fade of the neighbour across it (:func:`_fade`: no flux into dead tissue), and 0
    at ``R = 0`` and ``R = 1``; ``v0 = V0`` of the cell) and the derivatives of ``inner``,
    ``outer`` with respect to the neighbour's ``log|G|``."""
    d_coef = ell_g * ell_g
    h = 1.0 / n
    per_volume = d_coef / v0
    l_r, l_t = x[4 * k], x[4 * k + 1]
    lap_r = lap_t = inner = outer = d_inner = d_outer = 0.0
    if k > 0:
        node = k / n
        face = node * node / h * per_volume
        live, dlive = _fade(x[4 * k - 4] + 2.0 * x[4 * k - 3], log_floor, width)
        inner, d_inner = face * live, face * dlive
        lap_r += inner * (x[4 * k - 4] - l_r)
        lap_t += inner * (x[4 * k - 3] - l_t)
    if k < n - 1:
        node = (k + 1) / n
        face = node * node / h * per_volume
        live, dlive = _fade(x[4 * k + 4] + 2.0 * x[4 * k + 5], log_floor, width)
        outer, d_outer = face * live, face * dlive
        lap_r += outer * (x[4 * k + 4] - l_r)
        lap_t += outer * (x[4 * k + 5] - l_t)
    centre = d_coef * h / v0
    d = l_r - l_t
    return (lap_r - 4.0 * centre * d, lap_t + 2.0 * centre * d, inner, outer, centre, d_inner,
            d_outer)


@kernel(inline="always")
def _damped_rates(log_g, raw_r, raw_t, log_floor, width):
    """The raw rates ``raw_r, raw_t`` of a cell with the resorption damping."""
    factor, _ = _damping(log_g, raw_r, raw_t, log_floor, width)
    dev, _ = _deviatoric(log_g, factor, log_floor, width)
    if factor < 1.0 or dev < 1.0:
        mean = (raw_r + 2.0 * raw_t) / 3.0
        return factor * mean + dev * (raw_r - mean), factor * mean + dev * (raw_t - mean)
    return raw_r, raw_t


@kernel()
def _growth_rows(log_g, s, sc, m_r, m_t, chi, log_floor, width):
    """The damped growth rates ``(Phi_R, Phi_theta)`` of a cell from ``log|G|``, its logistic
    ``s, sc`` and its mechanical rates (``eq:full-sphere-gamma-R``,
    ``eq:full-sphere-gamma-Theta``)."""
    penalty = chi * _h(s, sc)
    raw_r, raw_t = m_r + penalty, m_t + penalty
    return _damped_rates(log_g, raw_r, raw_t, log_floor, width)


@kernel()
def _fade(log_g, log_floor, width):
    """The factor on the gradient regularisation's rates of a cell and its derivative
    (:meth:`~spheroid.model.discretization.Discretization.gradient_fade`)."""
    x = min(max((log_g - log_floor) / width, 0.0), 1.0)
    if x >= 1.0:
        return 1.0, 0.0
    dfade = 6.0 * x * (1.0 - x) / width if x > 0.0 else 0.0
    return x * x * (3.0 - 2.0 * x), dfade


@kernel()
def _growth_rows_gradient(log_g, s, sc, m_r, m_t, chi, log_floor, width, grad_r, grad_t):
    """:func:`_growth_rows` plus the rates ``grad_r, grad_t`` of the gradient regularisation
    (:func:`_gradient`), faded out across the floor's band (:func:`_fade`)."""
    rate_r, rate_t = _growth_rows(log_g, s, sc, m_r, m_t, chi, log_floor, width)
    fade, _ = _fade(log_g, log_floor, width)
    return rate_r + fade * grad_r, rate_t + fade * grad_t


@kernel()
def _add(ab, r, c, v):
    ab[UPPER + r - c, c] += v


@kernel()
def _gradient_jacobian(ab, x, k, n, factor, dfactor, grad):
    """The gradient regularisation's entries in the rows of cell ``k`` of ``d Phi / d x``
    (``ab``): its linear operator (:func:`_gradient`, ``grad`` its values) times the fade factor
    (:func:`_fade`), the factor's derivative with respect to ``log|G|`` times its rates, and the
    derivatives of the neighbours' fades on the faces."""
    g_r, g_t, inner, outer, centre, d_inner, d_outer = grad
    own = -(inner + outer)
    lr, lt = 4 * k, 4 * k + 1
    for block in range(2):
        row, other = 4 * k + block, 4 * k + 1 - block
        rate = g_r if block == 0 else g_t
        couple = -4.0 * centre if block == 0 else -2.0 * centre
        _add(ab, row, row, factor * (own + couple))
        _add(ab, row, other, factor * -couple)
        if k > 0:
            _add(ab, row, row - 4, factor * inner)
            slope = factor * d_inner * (x[row - 4] - x[row])
            _add(ab, row, lr - 4, slope)
            _add(ab, row, lt - 4, 2.0 * slope)
        if k < n - 1:
            _add(ab, row, row + 4, factor * outer)
            slope = factor * d_outer * (x[row + 4] - x[row])
            _add(ab, row, lr + 4, slope)
            _add(ab, row, lt + 4, 2.0 * slope)
        _add(ab, row, lr, dfactor * rate)
        _add(ab, row, lt, 2.0 * dfactor * rate)


@kernel()
def dae_residual(x, per_cell, par, w, phi, scale):
    """``Phi(x)`` and its row scales into ``phi`` and ``scale``; returns whether every entry of
    ``phi`` is finite. Same values as
    :meth:`~spheroid.model.discretization.Discretization.dae_residual`, in one pass from the centre
    outwards: the force balance of cell ``k`` (``eq:full-sphere-stress-balance``, row
    ``4k+2``) is written once cell ``k+1`` is known; with the gradient regularisation of the
    growth law, whose rates couple each cell to both neighbours, a second pass then writes the
    growth rows. ``w`` is the Jacobian's work array (both kernels take the same arguments):
    only that second pass uses it, for each cell's mechanical rates and logistic."""
    n = per_cell.shape[1]
    load, chi, log_floor, width = par[_LOAD], par[_CHI], par[_LOG_FLOOR], par[_FLOOR_WIDTH]
    kappa, mu, ell, ell_g = par[_KAPPA], par[_MU], par[_ELL], par[_ELL_G]
    const = 1.0 + kappa + abs(load)
    rho_in = -np.inf
    r_in = cube_in = 0.0
    in_range = True
    nonfinite = 0.0  # stays 0 while every entry is finite (v - v is NaN for inf and NaN)
    hoop_in = t_r_in = r_sq_in = 0.0  # of cell k-1
    ex = _exponents(x, per_cell)
    for k in range(n):
        rho = x[4 * k + 3]
        log_g, s, sc, _, u, r_sq, kin, t_r, t_t, m_r, m_t, _, _, r = _cell(
            x[4 * k], x[4 * k + 1], x[4 * k + 2], rho, rho_in, r_in, cube_in, in_range,
            per_cell[0, k], per_cell[3, k], per_cell[1, k], per_cell[2, k], kappa, mu, ell, False,
            ex[k], ex[n + k], ex[2 * n + k], ex[3 * n + k])
        rate_r, rate_t = _growth_rows(log_g, s, sc, m_r, m_t, chi, log_floor, width)
        if ell_g > 0.0:  # for the second pass
            w[k, _LOG_G], w[k, _S], w[k, _SC], w[k, _M_R], w[k, _M_T] = log_g, s, sc, m_r, m_t
        phi[4 * k], phi[4 * k + 1], phi[4 * k + 3] = rate_r, rate_t, kin
        scale[4 * k] = scale[4 * k + 1] = scale[4 * k + 3] = 1.0
        nonfinite += (rate_r - rate_r) + (rate_t - rate_t) + (kin - kin)
        hoop = 2.0 * (t_t - t_r) * u
        if k > 0:  # the force balance of cell k-1, whose outer neighbour is cell k
            balance = r_sq_in * (t_r_in - t_r) + hoop_in + hoop
            phi[4 * k - 2] = balance
            scale[4 * k - 2] = (r_sq_in * (abs(t_r_in) + abs(t_r) + const)
                                + abs(hoop_in) + abs(hoop))
            nonfinite += balance - balance
        hoop_in, t_r_in, r_sq_in = hoop, t_r, r_sq
        rho_in, r_in, cube_in = rho, r, r * r * r
        in_range = abs(rho) < _RHO_RANGE
    # the edge: outer stress p_ext, no outer neighbour
    balance = r_sq_in * (t_r_in - load) + hoop_in + 0.0
    phi[4 * n - 2] = balance
    scale[4 * n - 2] = r_sq_in * (abs(t_r_in) + abs(load) + const) + abs(hoop_in) + 0.0
    nonfinite += balance - balance
    if ell_g > 0.0:
        nonfinite += _gradient_pass(x, per_cell, par, w, phi)
    return nonfinite == 0.0


@kernel()
def _gradient_pass(x, per_cell, par, w, phi):
    """The growth rows of :func:`dae_residual` with the gradient regularisation
    (:func:`_growth_rows_gradient`), from the values its first pass left in ``w``; returns 0 if
    they are all finite."""
    n = per_cell.shape[1]
    chi, log_floor, width, ell_g = par[_CHI], par[_LOG_FLOOR], par[_FLOOR_WIDTH], par[_ELL_G]
    nonfinite = 0.0
    for k in range(n):
        grad_r, grad_t, _, _, _, _, _ = _gradient(x, k, n, ell_g, per_cell[3, k], log_floor,
                                                  width)
        rate_r, rate_t = _growth_rows_gradient(w[k, _LOG_G], w[k, _S], w[k, _SC], w[k, _M_R],
                                               w[k, _M_T], chi, log_floor, width, grad_r, grad_t)
        phi[4 * k], phi[4 * k + 1] = rate_r, rate_t
        nonfinite += (rate_r - rate_r) + (rate_t - rate_t)
    return nonfinite


@kernel()
def dae_jacobian(x, per_cell, par, w, ab):
    """``d Phi / d x`` at ``x`` into ``ab`` (band storage, ``(11, 4n)``); returns whether it is
    finite. Same values as
    :meth:`~spheroid.model.discretization.Discretization.dae_jacobian_banded`."""
    n = per_cell.shape[1]
    ex = _cells(x, per_cell, par, w)
    ab[:, :] = 0.0
    chi, load, kappa = par[_CHI], par[_LOAD], par[_KAPPA]
    log_floor, width, ell_g = par[_LOG_FLOOR], par[_FLOOR_WIDTH], par[_ELL_G]
    for k in range(n):
        lr, lt, q, rho = 4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 3
        q_k, b_k = w[k, _Q], w[k, _B]
        if abs(q_k) < _EXP_RANGE and abs(2.0 * b_k) < _EXP_RANGE:
            partials = _cell_partials_exp(q_k, ex[3 * n + k], math.exp(2.0 * b_k), kappa)
        else:
            partials = _cell_partials(q_k, b_k, kappa)
        dtr_dq, dtr_db, dtt_dq, dtt_db, dmr_dq, dmr_db, dmt_dq, dmt_db = partials
        d = w[k, _T_T] - w[k, _T_R]
        dd_dq, dd_db = dtt_dq - dtr_dq, dtt_db - dtr_db
        th, r_sq, log_g = w[k, _THETA], w[k, _R_SQ], w[k, _LOG_G]
        s, sc = _logistic(log_g)
        penalty, dpen = chi * _h(s, sc), chi * _log_slope(s, sc)
        raw_r, raw_t = w[k, _M_R] + penalty, w[k, _M_T] + penalty
        if ell_g > 0.0:  # the regularisation, faded out across the band (_growth_rows_gradient)
            grad = _gradient(x, k, n, ell_g, per_cell[3, k], log_floor, width)
            fade, dfade = _fade(log_g, log_floor, width)
            _gradient_jacobian(ab, x, k, n, fade, dfade, grad)
        factor, dfactor = _damping(log_g, raw_r, raw_t, log_floor, width)
        p_rr, p_rt, p_tr, p_tt, g_r, g_t = _mix(log_g, factor, dfactor, raw_r, raw_t, log_floor,
                                                width)
        rho_prev = x[4 * k - 1] if k > 0 else -np.inf
        _, ds_in, ds_out = _anisotropy(rho_prev, x[rho], per_cell[2, k], par[_ELL])
        # growth rates of cell k
        for block in range(2):
            row = 4 * k + block
            p_0 = p_rr if block == 0 else p_tr
            p_1 = p_rt if block == 0 else p_tt
            slope = g_r if block == 0 else g_t
            dm_dq = p_0 * dmr_dq + p_1 * dmt_dq
            dm_db = p_0 * dmr_db + p_1 * dmt_db
            weight = p_0 + p_1
            _add(ab, row, lr, weight * dpen + slope)
            _add(ab, row, lt, weight * 2.0 * dpen - dm_db + 2.0 * slope)
            _add(ab, row, q, dm_dq)
            _add(ab, row, rho, dm_db * (1.0 - th))
            if k > 0:
                _add(ab, row, rho - 4, dm_db * th)
            if ds_out != 0.0 or ds_in != 0.0:  # sigma_k(rho_{k-1}, rho_k); d rate / d sigma
                dm_ds = p_0 - 0.5 * p_1
                _add(ab, row, rho, dm_ds * ds_out)
                if k > 0:
                    _add(ab, row, rho - 4, dm_ds * ds_in)
        # cell k's terms in the force balance of its outer node k (row 4k+2)
        two_u = 2.0 * w[k, _U]
        hoop_dq = two_u * (dd_dq + d)
        hoop_in = two_u * (dd_db - d) * th
        hoop_out = two_u * (dd_db - d) * (1.0 - th)
        hoop_db = two_u * dd_db
        hoop_dv = two_u * d
        outer_stress = w[k + 1, _T_R] if k < n - 1 else load
        row = 4 * k + 2
        _add(ab, row, q, r_sq * dtr_dq + hoop_dq)
        _add(ab, row, rho, 2.0 * r_sq * (w[k, _T_R] - outer_stress)
             + r_sq * dtr_db * (1.0 - th) + hoop_out)
        if k > 0:
            _add(ab, row, rho - 4, r_sq * dtr_db * th + hoop_in)
        _add(ab, row, lr, hoop_dv)
        _add(ab, row, lt, -(r_sq * dtr_db + hoop_db) + 2.0 * hoop_dv)
        # and in the balance of its inner node k-1 (row 4k-2)
        if k > 0:
            r_in = w[k - 1, _R_SQ]
            inner = row - 4
            _add(ab, inner, rho - 4, -r_in * dtr_db * th + hoop_in)
            _add(ab, inner, q, -r_in * dtr_dq + hoop_dq)
            _add(ab, inner, rho, -r_in * dtr_db * (1.0 - th) + hoop_out)
            _add(ab, inner, lr, hoop_dv)
            _add(ab, inner, lt, -(-r_in * dtr_db + hoop_db) + 2.0 * hoop_dv)
        # kinematic recurrence of cell k (row 4k+3)
        row = 4 * k + 3
        ph = w[k, _PHI]
        dkin = -(1.0 - ph) / 3.0
        _add(ab, row, rho, 1.0)
        _add(ab, row, q, dkin)
        if k > 0:
            _add(ab, row, rho - 4, -ph)
        _add(ab, row, lr, dkin)
        _add(ab, row, lt, 2.0 * dkin)
    for i in range(ab.shape[0]):
        for j in range(ab.shape[1]):
            if not math.isfinite(ab[i, j]):
                return False
    return True


@kernel()
def band_factor(lu, piv, kl, ku):
    """LU factorisation with partial pivoting of a band matrix, in place (LAPACK ``dgbtf2``).

    ``lu`` has ``2 kl + ku + 1`` rows, the matrix in rows ``kl:`` as for ``dgbtrf``; returns 0 or
    the 1-based index of the first zero pivot."""
    n = lu.shape[1]
    kv = ku + kl
    ju = 0
    info = 0
    for j in range(n):
        km = min(kl, n - 1 - j)
        jp = 0
        big = abs(lu[kv, j])
        for i in range(1, km + 1):
            if abs(lu[kv + i, j]) > big:
                big, jp = abs(lu[kv + i, j]), i
        piv[j] = j + jp
        if lu[kv + jp, j] == 0.0:
            if info == 0:
                info = j + 1
            continue
        ju = max(ju, min(j + ku + jp, n - 1))
        if jp != 0:
            for c in range(j, ju + 1):
                a, b = kv + j - c, kv + j + jp - c
                lu[a, c], lu[b, c] = lu[b, c], lu[a, c]
        pivot = lu[kv, j]
        for i in range(1, km + 1):
            lu[kv + i, j] /= pivot
        for c in range(j + 1, ju + 1):
            top = lu[kv + j - c, c]
            if top != 0.0:
                for i in range(1, km + 1):
                    lu[kv + j + i - c, c] -= lu[kv + i, j] * top
    return info


@kernel()
def band_solve(lu, piv, kl, ku, b):
    """Solve ``A x = b`` in place with the factors of :func:`band_factor` (LAPACK ``dgbtrs``)."""
    n = lu.shape[1]
    kv = ku + kl
    for j in range(n - 1):
        lm = min(kl, n - 1 - j)
        p = piv[j]
        if p != j:
            b[p], b[j] = b[j], b[p]
        for i in range(1, lm + 1):
            b[j + i] -= lu[kv + i, j] * b[j]
    for j in range(n - 1, -1, -1):
        b[j] /= lu[kv, j]
        bj = b[j]
        for i in range(max(0, j - kv), j):
            b[i] -= lu[kv + i - j, j] * bj


# the banded LU of the BDF-DAE's iteration matrix, bandwidths (LOWER, UPPER) fixed so that the
# inner loops have constant length, in "column-major" band storage: row j of ``lut`` is column
# j of the LAPACK band array of band_factor (``lut[j, KV + r - j] = A[r, j]``, KV = LOWER +
# UPPER), so that every loop runs over contiguous memory
_KV = LOWER + UPPER
#: columns of the column-major band storage
BAND_ROWS = 2 * LOWER + UPPER + 1


@kernel()
def band_factor_columns(lut, piv):
    """:func:`band_factor` for ``(kl, ku) = (LOWER, UPPER)`` in column-major band storage
    (``lut`` of shape ``(n, BAND_ROWS)``, its first ``LOWER`` columns zero on entry); the same
    pivots, with the multipliers formed by the pivot's reciprocal, which is stored in place of
    the pivot (for :func:`band_solve_columns`). Returns 0 or the 1-based index of the first zero
    pivot."""
    n = lut.shape[0]
    ju = 0
    info = 0
    for j in range(n):
        km = min(LOWER, n - 1 - j)
        jp = 0
        big = abs(lut[j, _KV])
        if km == LOWER:  # the first largest entry by selects, without a branch per entry
            for i in range(1, LOWER + 1):
                a = abs(lut[j, _KV + i])
                larger = a > big
                jp = i if larger else jp
                big = a if larger else big
        else:
            for i in range(1, km + 1):
                if abs(lut[j, _KV + i]) > big:
                    big, jp = abs(lut[j, _KV + i]), i
        piv[j] = j + jp
        if lut[j, _KV + jp] == 0.0:
            if info == 0:
                info = j + 1
            continue
        ju = max(ju, min(j + UPPER + jp, n - 1))
        if jp != 0:
            for c in range(j, ju + 1):
                a, b = _KV + j - c, _KV + j + jp - c
                lut[c, a], lut[c, b] = lut[c, b], lut[c, a]
        inverse = 1.0 / lut[j, _KV]
        lut[j, _KV] = inverse
        if km == LOWER:  # the multipliers in local variables
            l1 = lut[j, _KV + 1] * inverse
            l2 = lut[j, _KV + 2] * inverse
            l3 = lut[j, _KV + 3] * inverse
            l4 = lut[j, _KV + 4] * inverse
            l5 = lut[j, _KV + 5] * inverse
            lut[j, _KV + 1], lut[j, _KV + 2], lut[j, _KV + 3] = l1, l2, l3
            lut[j, _KV + 4], lut[j, _KV + 5] = l4, l5
            for c in range(j + 1, ju + 1):
                base = _KV + j - c
                top = lut[c, base]
                if top != 0.0:
                    lut[c, base + 1] -= l1 * top
                    lut[c, base + 2] -= l2 * top
                    lut[c, base + 3] -= l3 * top
                    lut[c, base + 4] -= l4 * top
                    lut[c, base + 5] -= l5 * top
        else:
            for i in range(1, km + 1):
                lut[j, _KV + i] *= inverse
            for c in range(j + 1, ju + 1):
                top = lut[c, _KV + j - c]
                if top != 0.0:
                    base = _KV + j - c
                    for i in range(1, km + 1):
                        lut[c, base + i] -= lut[j, _KV + i] * top
    return info


@kernel()
def band_solve_columns(lut, piv, b):
    """Solve ``A x = b`` in place with the factors of :func:`band_factor_columns`.

    The same operations as :func:`band_solve`, in the same order; the entries that the next
    columns update are carried in local variables (the row exchange by selects), so that the
    recurrence does not wait on memory."""
    n = lut.shape[0]
    if n < 2 * _KV:
        _forward_columns(lut, piv, b, 0)
        _backward_columns(lut, b, n - 1)
        return
    # forward elimination, w0..w5 = b[j..j+5]
    w0, w1, w2, w3, w4, w5 = b[0], b[1], b[2], b[3], b[4], b[5]
    for j in range(n - LOWER - 1):
        jp = piv[j] - j
        t = w1 if jp == 1 else w0
        t = w2 if jp == 2 else t
        t = w3 if jp == 3 else t
        t = w4 if jp == 4 else t
        t = w5 if jp == 5 else t
        w1 = w0 if jp == 1 else w1
        w2 = w0 if jp == 2 else w2
        w3 = w0 if jp == 3 else w3
        w4 = w0 if jp == 4 else w4
        w5 = w0 if jp == 5 else w5
        b[j] = t
        w0 = w1 - lut[j, _KV + 1] * t
        w1 = w2 - lut[j, _KV + 2] * t
        w2 = w3 - lut[j, _KV + 3] * t
        w3 = w4 - lut[j, _KV + 4] * t
        w4 = w5 - lut[j, _KV + 5] * t
        w5 = b[j + LOWER + 1]
    j = n - LOWER - 1
    b[j], b[j + 1], b[j + 2], b[j + 3], b[j + 4], b[j + 5] = w0, w1, w2, w3, w4, w5
    _forward_columns(lut, piv, b, j)
    # back substitution, a0..a10 = b[j], b[j-1], .., b[j-10]
    a0, a1, a2, a3, a4 = b[n - 1], b[n - 2], b[n - 3], b[n - 4], b[n - 5]
    a5, a6, a7, a8, a9, a10 = b[n - 6], b[n - 7], b[n - 8], b[n - 9], b[n - 10], b[n - 11]
    for j in range(n - 1, _KV, -1):
        x = a0 * lut[j, _KV]
        b[j] = x
        a0 = a1 - lut[j, _KV - 1] * x
        a1 = a2 - lut[j, _KV - 2] * x
        a2 = a3 - lut[j, _KV - 3] * x
        a3 = a4 - lut[j, _KV - 4] * x
        a4 = a5 - lut[j, _KV - 5] * x
        a5 = a6 - lut[j, _KV - 6] * x
        a6 = a7 - lut[j, _KV - 7] * x
        a7 = a8 - lut[j, _KV - 8] * x
        a8 = a9 - lut[j, _KV - 9] * x
        a9 = a10 - lut[j, _KV - 10] * x
        a10 = b[j - _KV - 1]
    b[_KV], b[_KV - 1], b[_KV - 2], b[_KV - 3], b[_KV - 4] = a0, a1, a2, a3, a4
    b[_KV - 5], b[_KV - 6], b[_KV - 7], b[_KV - 8], b[_KV - 9] = a5, a6, a7, a8, a9
    b[_KV - 10] = a10
    _backward_columns(lut, b, _KV)


@kernel()
def _forward_columns(lut, piv, b, first):
    """Forward elimination of :func:`band_solve_columns` over the columns ``j >= first``."""
    n = lut.shape[0]
    for j in range(first, n - 1):
        p = piv[j]
        if p != j:
            b[p], b[j] = b[j], b[p]
        bj = b[j]
        for i in range(1, min(LOWER, n - 1 - j) + 1):
            b[j + i] -= lut[j, _KV + i] * bj


@kernel()
def _backward_columns(lut, b, last):
    """Back substitution of :func:`band_solve_columns` over the columns ``j <= last``."""
    for j in range(last, -1, -1):
        bj = b[j] * lut[j, _KV]
        b[j] = bj
        for i in range(1, min(_KV, j) + 1):
            b[j - i] -= lut[j, _KV - i] * bj
