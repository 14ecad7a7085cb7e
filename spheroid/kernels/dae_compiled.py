"""BDF-DAE with each whole step compiled (optional, needs numba: ``pip install .[fast]``).

The method is exactly that of :mod:`spheroid.integrate.dae` (variable-order BDF in backward-difference
form, one simplified Newton iteration on ``M (x - x_pred + psi) = c Phi(x)`` with the banded
matrix ``M - c dPhi/dx``, error control on the growth variables, the same step-size and order
rules); :func:`bdf_step` is a line-by-line transcription of :meth:`spheroid.integrate.dae.BDFDAE.step`
that calls the compiled residual, Jacobian and banded LU of :mod:`spheroid.kernels.compiled`, so a step
makes one call from Python instead of some two hundred numpy calls. The numpy class stays the
reference; ``tests/test_spheroid_compiled.py`` checks that both give the same run.

The stepper that drives these functions from Python is
:class:`spheroid.integrate.dae_kernels.CompiledBDFDAE`; :mod:`spheroid.kernels.aot` compiles the same functions
ahead of time, so that a run need not import numba.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.layout import (
    _ATOL,
    _H,
    _JAC_CURRENT,
    _LU_VALID,
    _N_EQUAL,
    _NEWTON,
    _NEWTON_TOL,
    _NFEV,
    _NJEV,
    _NLU,
    _ORDER,
    _RTOL,
    _T,
    _T_BOUND,
    FINISHED,
    JACOBIAN_OVERFLOW,
    RUNNING,
    SINGULAR,
    STEP_TOO_SMALL,
)
from . import compiled
from .compiled import (
    LOWER,
    UPPER,
    band_factor,
    band_factor_columns,
    band_solve_columns,
    dae_jacobian,
    dae_residual,
)
from .bdf_constants import (
    ALPHA,
    ERROR_CONST,
    GAMMA,
    MAX_FACTOR,
    MAX_ORDER,
    MIN_FACTOR,
    NEWTON_MAXITER,
)
from .closure import kernel

__all__ = ["bdf_step", "RUNNING", "FINISHED", "STEP_TOO_SMALL", "JACOBIAN_OVERFLOW",
           "SINGULAR"]


@kernel()
def _rescale_matrix(order, factor):
    m = np.zeros((order + 1, order + 1))
    for j in range(order + 1):
        m[0, j] = 1.0
    for i in range(1, order + 1):
        for j in range(1, order + 1):
            m[i, j] = (i - 1 - factor * j) / i
    for i in range(1, order + 1):  # cumulative product down the columns
        for j in range(order + 1):
            m[i, j] *= m[i - 1, j]
    return m


#: columns of the differences transformed at a time by _change_step
_CHUNK = 128


@kernel()
def _change_step(dd, order, factor):
    # the products in loops, not BLAS (numba's matrix product would load scipy's BLAS, which
    # a process on the ahead-of-time module of spheroid.kernels.aot does not otherwise import)
    r, u = _rescale_matrix(order, factor), _rescale_matrix(order, 1.0)
    k = order + 1
    transform = np.zeros((k, k))
    for i in range(k):
        for j in range(k):
            s = 0.0
            for m in range(k):
                s += r[i, m] * u[m, j]
            transform[i, j] = s
    size = dd.shape[1]
    old = np.empty((k, _CHUNK))
    for start in range(0, size, _CHUNK):  # by blocks of columns, contiguous inner loops
        stop = min(start + _CHUNK, size)
        for m in range(k):
            for c in range(start, stop):
                old[m, c - start] = dd[m, c]
        for i in range(k):
            for c in range(start, stop):
                dd[i, c] = 0.0
            for m in range(k):
                tmi = transform[m, i]
                for c in range(start, stop):
                    dd[i, c] += tmi * old[m, c - start]


@kernel()
def _norm_growth(factor, v, scale):
    """RMS of ``factor v / scale`` over the growth variables (rows ``4k, 4k+1``)."""
    total = 0.0
    for i in range(0, v.size, 4):
        total += (factor * v[i] / scale[i]) ** 2 + (factor * v[i + 1] / scale[i + 1]) ** 2
    return math.sqrt(total / (v.size // 2))


@kernel()
def _newton(x_pred, psi, c, inv_scale, fs, ist, lu, piv, per_cell, par, w, phi, rowscale,
            x, d, step, x_eval, phi_eval):
    """One simplified Newton iteration (:meth:`spheroid.integrate.dae.BDFDAE._newton`); returns
    ``(converged, iterations)``, the solution in ``x`` and ``x - x_pred`` in ``d``, and, if it
    converged, the last evaluated iterate and its ``Phi`` in ``x_eval``, ``phi_eval`` (the
    state the outcome checks look at; a failed iteration leaves them). ``inv_scale`` holds
    ``1 / scale``."""
    newton_tol = fs[_NEWTON_TOL]
    size = x.size
    for i in range(size):
        x[i] = x_pred[i]
        d[i] = 0.0
    norm_old = -1.0
    rate = -1.0
    for k in range(NEWTON_MAXITER):
        ist[_NFEV] += 1
        if not dae_residual(x, per_cell, par, w, phi, rowscale):
            return False, k + 1
        for i in range(0, size, 4):  # growth rows 4k, 4k+1; equilibrium rows 4k+2, 4k+3
            step[i] = c * phi[i] - psi[i] - d[i]
            step[i + 1] = c * phi[i + 1] - psi[i + 1] - d[i + 1]
            step[i + 2] = -phi[i + 2]
            step[i + 3] = -phi[i + 3]
        band_solve_columns(lu, piv, step)
        ist[_NEWTON] += 1
        total = 0.0
        for i in range(size):
            total += (step[i] * inv_scale[i]) ** 2
        if not math.isfinite(total):
            for i in range(size):
                if not math.isfinite(step[i]):
                    return False, k + 1
        norm = math.sqrt(total / size)
        if norm <= 1e-3 * newton_tol:
            _converged(x, d, step, phi, x_eval, phi_eval)
            return True, k + 1
        if norm_old >= 0.0:
            rate = norm / norm_old
        if rate >= 0.0 and (rate >= 1.0 or
                            rate ** (NEWTON_MAXITER - k) / (1 - rate) * norm > newton_tol):
            return False, k + 1
        if norm == 0.0 or (rate >= 0.0 and rate / (1 - rate) * norm < newton_tol):
            _converged(x, d, step, phi, x_eval, phi_eval)
            return True, k + 1
        for i in range(size):
            x[i] += step[i]
            d[i] += step[i]
        norm_old = norm
    return False, NEWTON_MAXITER


@kernel()
def _converged(x, d, step, phi, x_eval, phi_eval):
    """The last Newton update of a converged iteration, the evaluated iterate kept."""
    for i in range(x.size):
        x_eval[i] = x[i]
        phi_eval[i] = phi[i]
        x[i] += step[i]
        d[i] += step[i]


@kernel()
def _iteration_matrix(jac, c, lu, piv):
    """Factorise ``[I - c J_F ; J_E]`` into ``lu``; returns LAPACK's ``info``."""
    size = jac.shape[1]
    lu[:LOWER, :] = 0.0
    for i in range(jac.shape[0]):
        for j in range(size):
            row = j + i - UPPER
            lu[LOWER + i, j] = -c * jac[i, j] if row % 4 < 2 else jac[i, j]
    for j in range(size):
        if j % 4 < 2:
            lu[LOWER + UPPER, j] += 1.0
    return band_factor(lu, piv, LOWER, UPPER)


@kernel()
def _iteration_matrix_columns(jac, c, lut, piv):
    """:func:`_iteration_matrix` into the column-major band storage of
    :func:`spheroid.kernels.compiled.band_factor_columns` (``lut`` of shape ``(4n, BAND_ROWS)``)."""
    size = jac.shape[1]
    neg_c = -c
    for j in range(size):
        for i in range(LOWER):
            lut[j, i] = 0.0
        first = (j - UPPER) % 4  # row j - UPPER + i of A is a growth row if (first + i) % 4 < 2
        for i in range(LOWER + UPPER + 1):
            lut[j, LOWER + i] = (neg_c if (first + i) % 4 < 2 else 1.0) * jac[i, j]
        if j % 4 < 2:
            lut[j, LOWER + UPPER] += 1.0
    return band_factor_columns(lut, piv)


@kernel()
def bdf_step(x, dd, jac, lu, piv, fs, ist, per_cell, par, w, phi, rowscale, x_eval, phi_eval):
    """Advance by one accepted step; a transcription of :meth:`spheroid.integrate.dae.BDFDAE.step`.

    ``fs = (t, h, t_bound, rtol, atol, newton_tol)`` and ``ist = (order, equal steps,
    Jacobian current, LU valid, nfev, njev, nlu, Newton iterations)`` are updated in place, as are
    the state ``x``, the differences ``dd``, the Jacobian ``jac`` and the factors ``lu, piv`` of
    the iteration matrix (column-major band storage, ``lu`` of shape ``(4n, BAND_ROWS)``,
    :func:`spheroid.kernels.compiled.band_factor_columns`).
    ``x_eval, phi_eval`` receive the last evaluated iterate of the converged Newton iteration
    and its ``Phi``. Returns ``RUNNING``, ``FINISHED`` or a negative failure code.
    """
    size = x.size
    t, order = fs[_T], ist[_ORDER]
    remaining = fs[_T_BOUND] - t
    if fs[_H] > remaining:
        _change_step(dd, order, remaining / fs[_H])
        fs[_H] = remaining
        ist[_LU_VALID] = 0
    h_min = 1e-12 * max(1.0, abs(t))
    rtol, atol = fs[_RTOL], fs[_ATOL]
    x_pred = np.empty(size)
    psi = np.empty(size)
    scale = np.empty(size)
    inv_scale = np.empty(size)
    x_new = np.empty(size)
    d = np.empty(size)
    step = np.empty(size)
    error_norm = 0.0
    n_iter = 0
    while True:
        h = fs[_H]
        if h < h_min:
            return STEP_TOO_SMALL
        order = ist[_ORDER]
        t_new = t + h
        # the sums of the differences row by row (contiguous), in the reference's order
        for i in range(size):
            x_pred[i] = 0.0 + dd[0, i]
            psi[i] = 0.0
        for j in range(1, order + 1):
            gamma = GAMMA[j]
            for i in range(size):
                x_pred[i] += dd[j, i]
                psi[i] += dd[j, i] * gamma
        alpha = ALPHA[order]
        for i in range(size):
            inv_scale[i] = 1.0 / (atol + rtol * abs(x_pred[i]))
            psi[i] /= alpha
        c = h / ALPHA[order]
        converged = False
        while not converged:
            if ist[_LU_VALID] == 0:
                ist[_NLU] += 1
                if _iteration_matrix_columns(jac, c, lu, piv) != 0:
                    return SINGULAR
                ist[_LU_VALID] = 1
            converged, n_iter = _newton(x_pred, psi, c, inv_scale, fs, ist, lu, piv, per_cell, par,
                                        w, phi, rowscale, x_new, d, step, x_eval, phi_eval)
            if not converged:
                if ist[_JAC_CURRENT] == 1:
                    break
                ist[_NFEV] += 1
                if not dae_residual(x_pred, per_cell, par, w, phi, rowscale):
                    break
                ist[_NJEV] += 1
                if not dae_jacobian(x_pred, per_cell, par, w, jac):
                    return JACOBIAN_OVERFLOW
                ist[_JAC_CURRENT] = 1
                ist[_LU_VALID] = 0
        if not converged:
            fs[_H] = h * 0.5
            _change_step(dd, order, 0.5)
            ist[_LU_VALID] = 0
            # the algebraic rows of the iteration matrix do not tend to I as h -> 0: a Jacobian
            # taken at the failed step's prediction must be taken again at the halved step's
            ist[_JAC_CURRENT] = 0
            continue
        for i in range(size):
            scale[i] = atol + rtol * abs(x_new[i])
        error_norm = _norm_growth(ERROR_CONST[order], d, scale)
        safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
        if error_norm > 1.0:
            factor = max(MIN_FACTOR, safety * error_norm ** (-1.0 / (order + 1)))
            fs[_H] = h * factor
            _change_step(dd, order, factor)
            ist[_LU_VALID] = 0
            continue
        break
    # accept
    fs[_T] = t_new
    ist[_JAC_CURRENT] = 0
    for i in range(size):
        x[i] = x_new[i]
        dd[order + 2, i] = d[i] - dd[order + 1, i]
        dd[order + 1, i] = d[i]
    for j in range(order, -1, -1):
        for i in range(size):
            dd[j, i] += dd[j + 1, i]
    if t_new >= fs[_T_BOUND]:
        return FINISHED
    ist[_N_EQUAL] += 1
    if ist[_N_EQUAL] < order + 1:
        return RUNNING
    # order selection from the error estimates of orders order-1, order, order+1
    norms = np.array([np.inf, error_norm, np.inf])
    if order > 1:
        norms[0] = _norm_growth(ERROR_CONST[order - 1], dd[order], scale)
    if order < MAX_ORDER:
        norms[2] = _norm_growth(ERROR_CONST[order + 1], dd[order + 2], scale)
    best, best_factor = 0, -1.0
    for i in range(3):
        f = 0.0 if norms[i] == np.inf else (np.inf if norms[i] == 0.0
                                            else norms[i] ** (-1.0 / (order + i)))
        if f > best_factor:
            best, best_factor = i, f
    ist[_ORDER] = order + best - 1
    factor = min(MAX_FACTOR, safety * best_factor)
    fs[_H] *= factor
    _change_step(dd, ist[_ORDER], factor)
    ist[_N_EQUAL] = 0
    ist[_LU_VALID] = 0
    return RUNNING


@kernel()
def _may_be_terminal(x_eval, phi_eval, log_volume0, thresholds, chi):
    """Whether :func:`spheroid.integrate.outcome.classify_state` can decide anything at this observation:
    the same tests on ``thresholds = log(collapse_volume), log(unbounded_volume),
    log(certain_growth_size), steady_rate, log(resorbed_size)`` without building the verdict."""
    log_volume = 3.0 * x_eval[-1] - log_volume0
    if log_volume < thresholds[0] or log_volume > thresholds[1]:
        return True
    n = x_eval.size // 4
    living, certain, fastest = 0, True, 0.0
    for k in range(n):
        r_r, r_t = phi_eval[4 * k], phi_eval[4 * k + 1]
        log_g = x_eval[4 * k] + 2.0 * x_eval[4 * k + 1]
        if log_g < thresholds[4] and r_r + 2.0 * r_t < thresholds[3]:
            continue  # resorbed: small and its volume not growing
        living += 1
        fastest = max(fastest, abs(r_r), abs(r_t))
        if certain:
            s, sc = compiled._logistic(log_g)
            floor = chi * compiled._h(s, sc) + 0.5 * chi
            certain = log_g >= thresholds[2] and min(r_r, r_t) - floor > 0
    return living == 0 or certain or fastest < thresholds[3]
