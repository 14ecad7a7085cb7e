"""The discrete spheroid, written once: its residual, Jacobian and per-cell table, compiled.

The semi-explicit DAE ``M x' = Phi(x)`` of :mod:`spheroid.model.discretization` (growth rates
``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta`` with the resorption damping and the
gradient regularisation of the growth law; the force balance of
``eq:full-sphere-stress-balance``; the kinematic recurrence) is evaluated here cell by cell:

* :func:`dae_residual` -- ``Phi(x)`` and the scale of every row;
* :func:`dae_jacobian` -- ``d Phi / d x`` in LAPACK band storage ``(l, u) = (5, 5)``;
* :func:`cell_table` -- every per-cell quantity (stresses, rates, damping factors), which the
  numpy-facing :class:`~spheroid.model.discretization.Linearization` and the results read.

The per-cell model (stresses, mechanical rates, their partial derivatives, ``h``) is the
generated :mod:`symbolic._generated_scalar`. The state is in the layout of
:mod:`spheroid.model.layout`; the model enters as its :func:`~spheroid.model.layout.model_arrays`.
Each function is a numba kernel whose ``.py_func`` is the same code uncompiled (the test
reference, ``tests/test_spheroid_compiled.py``); the numerics of the cell evaluation (a
linear-space form with four exponentials per cell, a logarithmic form beyond its safe range)
are described in docs/numerics.md, "Compiled kernels".
"""

from __future__ import annotations

import math

import numpy as np

from symbolic import _generated_scalar as _scalar

from ..model.layout import (
    C_B,
    C_DEV,
    C_DFACTOR,
    C_FACTOR,
    C_FADE,
    C_GRAD_R,
    C_GRAD_T,
    C_KIN,
    C_LOG_G,
    C_M_R,
    C_M_T,
    C_PHI,
    C_Q,
    C_R_SQ,
    C_RAW_R,
    C_RAW_T,
    C_SIGMA,
    C_T_R,
    C_T_T,
    C_THETA,
    C_U,
    LR,
    LT,
    P_CHI,
    P_ELL,
    P_ELL_G,
    P_FLOOR_WIDTH,
    P_KAPPA,
    P_LOAD,
    P_LOG_FLOOR,
    P_MU,
    PC_LOG_MEAN,
    PC_LOG_V0,
    PC_SIGMA,
    PC_V0,
    Q,
    RHO,
    SLOTS,
    UPPER,
)
from .closure import kernel
from .elementary import _exp_block, _kinematic, _logaddexp

__all__ = ["dae_residual", "dae_jacobian", "cell_table"]

_LOG2 = math.log(2.0)
_LOG3 = math.log(3.0)

_cell_values = kernel(error_model="python")(_scalar.cell_values)
_cell_partials = kernel(error_model="python")(_scalar.cell_partials)
_cell_values_exp = kernel(error_model="python")(_scalar.cell_values_exp)
_cell_partials_exp = kernel(error_model="python")(_scalar.cell_partials_exp)
_h = kernel(error_model="python")(_scalar.h_logistic)
_log_slope = kernel(error_model="python")(_scalar.log_slope_logistic)

# the columns in which dae_residual keeps, for the pass of the gradient regularisation, the
# logistic of log|G| (the residual does not use theta and phi)
_S, _SC = C_THETA, C_PHI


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
def _exponents(x, per_cell):
    """The four exponentials of every cell that :func:`_cell` takes, in one array of ``4n``:
    ``exp(rho_k)``, ``exp(-|log|G_k||)``, ``exp(-2 (lT_k + log(R_{k-1} + R_k)))`` and
    ``exp(q_k)``, by :func:`_exp_block`."""
    n = per_cell.shape[1]
    ex = np.empty(4 * n)
    for k in range(n):
        l_r, l_t = x[SLOTS * k + LR], x[SLOTS * k + LT]
        ex[k] = x[SLOTS * k + RHO]
        ex[n + k] = -abs(l_r + 2.0 * l_t)
        ex[2 * n + k] = -2.0 * (l_t + _LOG2 + per_cell[PC_LOG_MEAN, k])
        ex[3 * n + k] = x[SLOTS * k + Q]
    _exp_block(ex)
    return ex


@kernel()
def _cells(x, per_cell, par, w):
    """Fill ``w`` (shape ``(n, 12)``) with the quantities of every cell (:func:`_cell`) at the
    state ``x``, for the Jacobian; returns the exponentials of :func:`_exponents`."""
    n = per_cell.shape[1]
    kappa, mu, ell = par[P_KAPPA], par[P_MU], par[P_ELL]
    ex = _exponents(x, per_cell)
    rho_in = -np.inf
    r_in = cube_in = 0.0
    in_range = True  # whether r_in and cube_in hold r_{k-1} and its cube
    for k in range(n):
        rho = x[SLOTS * k + RHO]
        l_r, l_t, q = x[SLOTS * k + LR], x[SLOTS * k + LT], x[SLOTS * k + Q]
        (w[k, C_LOG_G], _, _, w[k, C_B], w[k, C_U], w[k, C_R_SQ], w[k, C_KIN], w[k, C_T_R],
         w[k, C_T_T], w[k, C_M_R], w[k, C_M_T], w[k, C_THETA], w[k, C_PHI], r) = _cell(
            l_r, l_t, q, rho, rho_in, r_in, cube_in, in_range, per_cell[PC_LOG_V0, k], per_cell[PC_V0, k],
            per_cell[PC_LOG_MEAN, k], per_cell[PC_SIGMA, k], kappa, mu, ell, True, ex[k], ex[n + k],
            ex[2 * n + k], ex[3 * n + k])
        w[k, C_Q] = q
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
    (docs/numerics.md, "Gradient regularisation of the growth law", the tensor Laplacian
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
    l_r, l_t = x[SLOTS * k + LR], x[SLOTS * k + LT]
    lap_r = lap_t = inner = outer = d_inner = d_outer = 0.0
    if k > 0:
        node = k / n
        face = node * node / h * per_volume
        live, dlive = _fade(x[SLOTS * (k - 1) + LR] + 2.0 * x[SLOTS * (k - 1) + LT], log_floor, width)
        inner, d_inner = face * live, face * dlive
        lap_r += inner * (x[SLOTS * (k - 1) + LR] - l_r)
        lap_t += inner * (x[SLOTS * (k - 1) + LT] - l_t)
    if k < n - 1:
        node = (k + 1) / n
        face = node * node / h * per_volume
        live, dlive = _fade(x[SLOTS * (k + 1) + LR] + 2.0 * x[SLOTS * (k + 1) + LT], log_floor, width)
        outer, d_outer = face * live, face * dlive
        lap_r += outer * (x[SLOTS * (k + 1) + LR] - l_r)
        lap_t += outer * (x[SLOTS * (k + 1) + LT] - l_t)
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
    """The factor on the gradient regularisation's rates of a cell and its derivative with
    respect to ``log|G|``: the smoothstep of the cell's place in the floor's band (0 at the
    floor, 1 at the band's top and above), whether the cell shrinks or grows."""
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
    lr, lt = SLOTS * k + LR, SLOTS * k + LT
    for block in range(2):
        row, other = SLOTS * k + block, SLOTS * k + LT - block
        rate = g_r if block == 0 else g_t
        couple = -4.0 * centre if block == 0 else -2.0 * centre
        _add(ab, row, row, factor * (own + couple))
        _add(ab, row, other, factor * -couple)
        if k > 0:
            _add(ab, row, row - SLOTS, factor * inner)
            slope = factor * d_inner * (x[row - SLOTS] - x[row])
            _add(ab, row, lr - SLOTS, slope)
            _add(ab, row, lt - SLOTS, 2.0 * slope)
        if k < n - 1:
            _add(ab, row, row + SLOTS, factor * outer)
            slope = factor * d_outer * (x[row + SLOTS] - x[row])
            _add(ab, row, lr + SLOTS, slope)
            _add(ab, row, lt + SLOTS, 2.0 * slope)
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
    load, chi, log_floor, width = par[P_LOAD], par[P_CHI], par[P_LOG_FLOOR], par[P_FLOOR_WIDTH]
    kappa, mu, ell, ell_g = par[P_KAPPA], par[P_MU], par[P_ELL], par[P_ELL_G]
    const = 1.0 + kappa + abs(load)
    rho_in = -np.inf
    r_in = cube_in = 0.0
    in_range = True
    nonfinite = 0.0  # stays 0 while every entry is finite (v - v is NaN for inf and NaN)
    hoop_in = t_r_in = r_sq_in = 0.0  # of cell k-1
    ex = _exponents(x, per_cell)
    for k in range(n):
        rho = x[SLOTS * k + RHO]
        log_g, s, sc, _, u, r_sq, kin, t_r, t_t, m_r, m_t, _, _, r = _cell(
            x[SLOTS * k + LR], x[SLOTS * k + LT], x[SLOTS * k + Q], rho, rho_in, r_in, cube_in, in_range,
            per_cell[PC_LOG_V0, k], per_cell[PC_V0, k], per_cell[PC_LOG_MEAN, k], per_cell[PC_SIGMA, k], kappa, mu, ell, False,
            ex[k], ex[n + k], ex[2 * n + k], ex[3 * n + k])
        rate_r, rate_t = _growth_rows(log_g, s, sc, m_r, m_t, chi, log_floor, width)
        if ell_g > 0.0:  # for the second pass
            w[k, C_LOG_G], w[k, _S], w[k, _SC], w[k, C_M_R], w[k, C_M_T] = log_g, s, sc, m_r, m_t
        phi[SLOTS * k + LR], phi[SLOTS * k + LT], phi[SLOTS * k + RHO] = rate_r, rate_t, kin
        scale[SLOTS * k + LR] = scale[SLOTS * k + LT] = scale[SLOTS * k + RHO] = 1.0
        nonfinite += (rate_r - rate_r) + (rate_t - rate_t) + (kin - kin)
        hoop = 2.0 * (t_t - t_r) * u
        if k > 0:  # the force balance of cell k-1, whose outer neighbour is cell k
            balance = r_sq_in * (t_r_in - t_r) + hoop_in + hoop
            phi[SLOTS * (k - 1) + Q] = balance
            scale[SLOTS * (k - 1) + Q] = (r_sq_in * (abs(t_r_in) + abs(t_r) + const)
                                + abs(hoop_in) + abs(hoop))
            nonfinite += balance - balance
        hoop_in, t_r_in, r_sq_in = hoop, t_r, r_sq
        rho_in, r_in, cube_in = rho, r, r * r * r
        in_range = abs(rho) < _RHO_RANGE
    # the edge: outer stress p_ext, no outer neighbour
    balance = r_sq_in * (t_r_in - load) + hoop_in + 0.0
    phi[SLOTS * (n - 1) + Q] = balance
    scale[SLOTS * (n - 1) + Q] = r_sq_in * (abs(t_r_in) + abs(load) + const) + abs(hoop_in) + 0.0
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
    chi, log_floor, width, ell_g = par[P_CHI], par[P_LOG_FLOOR], par[P_FLOOR_WIDTH], par[P_ELL_G]
    nonfinite = 0.0
    for k in range(n):
        grad_r, grad_t, _, _, _, _, _ = _gradient(x, k, n, ell_g, per_cell[PC_V0, k], log_floor,
                                                  width)
        rate_r, rate_t = _growth_rows_gradient(w[k, C_LOG_G], w[k, _S], w[k, _SC], w[k, C_M_R],
                                               w[k, C_M_T], chi, log_floor, width, grad_r, grad_t)
        phi[SLOTS * k + LR], phi[SLOTS * k + LT] = rate_r, rate_t
        nonfinite += (rate_r - rate_r) + (rate_t - rate_t)
    return nonfinite


@kernel()
def dae_jacobian(x, per_cell, par, w, ab):
    """``d Phi / d x`` at ``x`` into ``ab`` (band storage, ``(LOWER + UPPER + 1, 4n)``); returns whether it is
    finite. Same values as :meth:`~spheroid.model.discretization.Discretization.dae_jacobian_banded`."""
    n = per_cell.shape[1]
    ex = _cells(x, per_cell, par, w)
    ab[:, :] = 0.0
    chi, load, kappa = par[P_CHI], par[P_LOAD], par[P_KAPPA]
    log_floor, width, ell_g = par[P_LOG_FLOOR], par[P_FLOOR_WIDTH], par[P_ELL_G]
    for k in range(n):
        lr, lt, q, rho = SLOTS * k + LR, SLOTS * k + LT, SLOTS * k + Q, SLOTS * k + RHO
        q_k, b_k = w[k, C_Q], w[k, C_B]
        if abs(q_k) < _EXP_RANGE and abs(2.0 * b_k) < _EXP_RANGE:
            partials = _cell_partials_exp(q_k, ex[3 * n + k], math.exp(2.0 * b_k), kappa)
        else:
            partials = _cell_partials(q_k, b_k, kappa)
        dtr_dq, dtr_db, dtt_dq, dtt_db, dmr_dq, dmr_db, dmt_dq, dmt_db = partials
        d = w[k, C_T_T] - w[k, C_T_R]
        dd_dq, dd_db = dtt_dq - dtr_dq, dtt_db - dtr_db
        th, r_sq, log_g = w[k, C_THETA], w[k, C_R_SQ], w[k, C_LOG_G]
        s, sc = _logistic(log_g)
        penalty, dpen = chi * _h(s, sc), chi * _log_slope(s, sc)
        raw_r, raw_t = w[k, C_M_R] + penalty, w[k, C_M_T] + penalty
        if ell_g > 0.0:  # the regularisation, faded out across the band (_growth_rows_gradient)
            grad = _gradient(x, k, n, ell_g, per_cell[PC_V0, k], log_floor, width)
            fade, dfade = _fade(log_g, log_floor, width)
            _gradient_jacobian(ab, x, k, n, fade, dfade, grad)
        factor, dfactor = _damping(log_g, raw_r, raw_t, log_floor, width)
        p_rr, p_rt, p_tr, p_tt, g_r, g_t = _mix(log_g, factor, dfactor, raw_r, raw_t, log_floor,
                                                width)
        rho_prev = x[SLOTS * (k - 1) + RHO] if k > 0 else -np.inf
        _, ds_in, ds_out = _anisotropy(rho_prev, x[rho], per_cell[PC_SIGMA, k], par[P_ELL])
        # growth rates of cell k
        for block in range(2):
            row = SLOTS * k + block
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
                _add(ab, row, rho - SLOTS, dm_db * th)
            if ds_out != 0.0 or ds_in != 0.0:  # sigma_k(rho_{k-1}, rho_k); d rate / d sigma
                dm_ds = p_0 - 0.5 * p_1
                _add(ab, row, rho, dm_ds * ds_out)
                if k > 0:
                    _add(ab, row, rho - SLOTS, dm_ds * ds_in)
        # cell k's terms in the force balance of its outer node k (row 4k+2)
        two_u = 2.0 * w[k, C_U]
        hoop_dq = two_u * (dd_dq + d)
        hoop_in = two_u * (dd_db - d) * th
        hoop_out = two_u * (dd_db - d) * (1.0 - th)
        hoop_db = two_u * dd_db
        hoop_dv = two_u * d
        outer_stress = w[k + 1, C_T_R] if k < n - 1 else load
        row = SLOTS * k + Q
        _add(ab, row, q, r_sq * dtr_dq + hoop_dq)
        _add(ab, row, rho, 2.0 * r_sq * (w[k, C_T_R] - outer_stress)
             + r_sq * dtr_db * (1.0 - th) + hoop_out)
        if k > 0:
            _add(ab, row, rho - SLOTS, r_sq * dtr_db * th + hoop_in)
        _add(ab, row, lr, hoop_dv)
        _add(ab, row, lt, -(r_sq * dtr_db + hoop_db) + 2.0 * hoop_dv)
        # and in the balance of its inner node k-1 (row 4k-2)
        if k > 0:
            r_in = w[k - 1, C_R_SQ]
            inner = row - SLOTS
            _add(ab, inner, rho - SLOTS, -r_in * dtr_db * th + hoop_in)
            _add(ab, inner, q, -r_in * dtr_dq + hoop_dq)
            _add(ab, inner, rho, -r_in * dtr_db * (1.0 - th) + hoop_out)
            _add(ab, inner, lr, hoop_dv)
            _add(ab, inner, lt, -(-r_in * dtr_db + hoop_db) + 2.0 * hoop_dv)
        # kinematic recurrence of cell k (row 4k+3)
        row = SLOTS * k + RHO
        ph = w[k, C_PHI]
        dkin = -(1.0 - ph) / 3.0
        _add(ab, row, rho, 1.0)
        _add(ab, row, q, dkin)
        if k > 0:
            _add(ab, row, rho - SLOTS, -ph)
        _add(ab, row, lr, dkin)
        _add(ab, row, lt, 2.0 * dkin)
    for i in range(ab.shape[0]):
        for j in range(ab.shape[1]):
            if not math.isfinite(ab[i, j]):
                return False
    return True


@kernel()
def cell_table(x, per_cell, par, table):
    """Every per-cell quantity at ``x`` into ``table`` (shape ``(n, TABLE_COLUMNS)``, columns
    ``C_*`` of :mod:`spheroid.model.layout`): those of the Jacobian's work array, the cell's
    anisotropy ``sigma_k``, its raw rates ``m + chi h``, the resorption damping ``f``, its
    derivative and ``f_d``, and the gradient regularisation's rates and fade factor (0 without
    it); returns whether all are finite."""
    n = per_cell.shape[1]
    chi, log_floor, width, ell_g = par[P_CHI], par[P_LOG_FLOOR], par[P_FLOOR_WIDTH], par[P_ELL_G]
    _cells(x, per_cell, par, table)
    total = 0.0
    for k in range(n):
        rho_prev = x[SLOTS * (k - 1) + RHO] if k > 0 else -np.inf
        sigma, _, _ = _anisotropy(rho_prev, x[SLOTS * k + RHO], per_cell[PC_SIGMA, k], par[P_ELL])
        log_g = table[k, C_LOG_G]
        s, sc = _logistic(log_g)
        penalty = chi * _h(s, sc)
        raw_r, raw_t = table[k, C_M_R] + penalty, table[k, C_M_T] + penalty
        factor, dfactor = _damping(log_g, raw_r, raw_t, log_floor, width)
        dev, _ = _deviatoric(log_g, factor, log_floor, width)
        grad_r = grad_t = 0.0
        if ell_g > 0.0:
            grad_r, grad_t, _, _, _, _, _ = _gradient(x, k, n, ell_g, per_cell[PC_V0, k],
                                                      log_floor, width)
        fade, _ = _fade(log_g, log_floor, width)
        table[k, C_SIGMA], table[k, C_RAW_R], table[k, C_RAW_T] = sigma, raw_r, raw_t
        table[k, C_FACTOR], table[k, C_DFACTOR], table[k, C_DEV] = factor, dfactor, dev
        table[k, C_GRAD_R], table[k, C_GRAD_T], table[k, C_FADE] = grad_r, grad_t, fade
    for k in range(n):
        for c in range(table.shape[1]):
            total += table[k, c] - table[k, c]
    return total == 0.0
