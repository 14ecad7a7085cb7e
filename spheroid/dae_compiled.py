"""BDF-DAE with each whole step compiled (optional, needs numba: ``pip install .[fast]``).

The method is exactly that of :mod:`spheroid.dae` (variable-order BDF in backward-difference
form, one simplified Newton iteration on ``M (x - x_pred + psi) = c Phi(x)`` with the banded
matrix ``M - c dPhi/dx``, error control on the growth variables, the same step-size and order
rules); :func:`bdf_step` is a line-by-line transcription of :meth:`spheroid.dae.BDFDAE.step`
that calls the compiled residual, Jacobian and banded LU of :mod:`spheroid.compiled`, so a step
makes one call from Python instead of some two hundred numpy calls. The numpy class stays the
reference; ``tests/test_spheroid_compiled.py`` checks that both give the same run.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import compiled
from .compiled import LOWER, UPPER, band_factor, band_solve, dae_jacobian, dae_residual
from .dae import _ALPHA, _ERROR_CONST, _GAMMA, BDFDAE, MAX_FACTOR, MAX_ORDER, MIN_FACTOR, \
    NEWTON_MAXITER
from symbolic.errors import SolverError
from .stepping import Stepper

__all__ = ["CompiledBDFDAE", "bdf_step"]

# scalar state: floats and integers
_T, _H, _T_BOUND, _RTOL, _ATOL, _NEWTON_TOL = range(6)
_ORDER, _N_EQUAL, _JAC_CURRENT, _LU_VALID, _NFEV, _NJEV, _NLU, _NEWTON = range(8)
#: return codes of bdf_step
RUNNING, FINISHED, STEP_TOO_SMALL, JACOBIAN_OVERFLOW, SINGULAR = 0, 1, -1, -2, -3


@njit(cache=True)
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


@njit(cache=True)
def _change_step(dd, order, factor):
    transform = _rescale_matrix(order, factor) @ _rescale_matrix(order, 1.0)
    dd[: order + 1] = transform.T @ dd[: order + 1]


@njit(cache=True)
def _norm_growth(v, scale):
    """RMS of ``v / scale`` over the growth variables (rows ``4k, 4k+1``)."""
    total = 0.0
    count = 0
    for i in range(v.size):
        if i % 4 < 2:
            total += (v[i] / scale[i]) ** 2
            count += 1
    return math.sqrt(total / count)


@njit(cache=True)
def _newton(x_pred, psi, c, scale, fs, ist, lu, piv, per_cell, par, w, phi, rowscale,
            x, d, step, x_eval, phi_eval):
    """One simplified Newton iteration (:meth:`spheroid.dae.BDFDAE._newton`); returns
    ``(converged, iterations)``, the solution in ``x`` and ``x - x_pred`` in ``d``."""
    newton_tol = fs[_NEWTON_TOL]
    size = x.size
    x[:] = x_pred
    d[:] = 0.0
    norm_old = -1.0
    rate = -1.0
    for k in range(NEWTON_MAXITER):
        ist[_NFEV] += 1
        if not dae_residual(x, per_cell, par, w, phi, rowscale):
            return False, k + 1
        x_eval[:] = x
        phi_eval[:] = phi
        for i in range(size):
            step[i] = c * phi[i] - psi[i] - d[i] if i % 4 < 2 else -phi[i]
        band_solve(lu, piv, LOWER, UPPER, step)
        ist[_NEWTON] += 1
        total = 0.0
        for i in range(size):
            if not math.isfinite(step[i]):
                return False, k + 1
            total += (step[i] / scale[i]) ** 2
        norm = math.sqrt(total / size)
        if norm <= 1e-3 * newton_tol:
            x += step
            d += step
            return True, k + 1
        if norm_old >= 0.0:
            rate = norm / norm_old
        if rate >= 0.0 and (rate >= 1.0 or
                            rate ** (NEWTON_MAXITER - k) / (1 - rate) * norm > newton_tol):
            return False, k + 1
        x += step
        d += step
        if norm == 0.0 or (rate >= 0.0 and rate / (1 - rate) * norm < newton_tol):
            return True, k + 1
        norm_old = norm
    return False, NEWTON_MAXITER


@njit(cache=True)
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


@njit(cache=True)
def bdf_step(x, dd, jac, lu, piv, fs, ist, per_cell, par, w, phi, rowscale, x_eval, phi_eval):
    """Advance by one accepted step; a transcription of :meth:`spheroid.dae.BDFDAE.step`.

    ``fs = (t, h, t_bound, rtol, atol, newton_tol)`` and ``ist = (order, equal steps,
    Jacobian current, LU valid, nfev, njev, nlu, Newton iterations)`` are updated in place, as are
    the state ``x``, the differences ``dd``, the Jacobian ``jac`` and its factors ``lu, piv``.
    ``x_eval, phi_eval`` receive the last evaluated Newton iterate and its ``Phi``. Returns
    ``RUNNING``, ``FINISHED`` or a negative failure code.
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
        for i in range(size):
            s = 0.0
            for j in range(order + 1):
                s += dd[j, i]
            x_pred[i] = s
            scale[i] = atol + rtol * abs(s)
            p = 0.0
            for j in range(1, order + 1):
                p += dd[j, i] * _GAMMA[j]
            psi[i] = p / _ALPHA[order]
        c = h / _ALPHA[order]
        converged = False
        while not converged:
            if ist[_LU_VALID] == 0:
                ist[_NLU] += 1
                if _iteration_matrix(jac, c, lu, piv) != 0:
                    return SINGULAR
                ist[_LU_VALID] = 1
            converged, n_iter = _newton(x_pred, psi, c, scale, fs, ist, lu, piv, per_cell, par,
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
            continue
        for i in range(size):
            scale[i] = atol + rtol * abs(x_new[i])
        error_norm = _norm_growth(_ERROR_CONST[order] * d, scale)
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
    x[:] = x_new
    ist[_JAC_CURRENT] = 0
    dd[order + 2] = d - dd[order + 1]
    dd[order + 1] = d
    for i in range(order, -1, -1):
        dd[i] += dd[i + 1]
    if t_new >= fs[_T_BOUND]:
        return FINISHED
    ist[_N_EQUAL] += 1
    if ist[_N_EQUAL] < order + 1:
        return RUNNING
    # order selection from the error estimates of orders order-1, order, order+1
    norms = np.array([np.inf, error_norm, np.inf])
    if order > 1:
        norms[0] = _norm_growth(_ERROR_CONST[order - 1] * dd[order], scale)
    if order < MAX_ORDER:
        norms[2] = _norm_growth(_ERROR_CONST[order + 1] * dd[order + 2], scale)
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


@njit(cache=True)
def _may_be_terminal(x_eval, phi_eval, log_volume0, thresholds, chi):
    """Whether :func:`spheroid.outcome.classify_state` can decide anything at this observation:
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
        if log_g < thresholds[4] and max(r_r, r_t) < 0:
            continue  # resorbed
        living += 1
        fastest = max(fastest, abs(r_r), abs(r_t))
        if certain:
            s, sc = compiled._logistic(log_g)
            floor = chi * compiled._h(s, sc) + 0.5 * chi
            certain = log_g >= thresholds[2] and min(r_r, r_t) - floor > 0
    return living == 0 or certain or fastest < thresholds[3]


_FAILURES = {
    STEP_TOO_SMALL: "BDF-DAE: the step size fell below {h_min:.1e} at t = {t:.6g} (a fold or "
                    "discontinuity of the elastic equilibrium)",
    JACOBIAN_OVERFLOW: "BDF-DAE: the Jacobian overflowed (a cell is stretched or crushed beyond "
                       "floating-point range)",
    SINGULAR: "BDF-DAE: singular iteration matrix (zero pivot in the banded LU)",
}


class CompiledBDFDAE(Stepper):
    """:class:`spheroid.dae.BDFDAE` whose :meth:`step` runs in compiled code.

    The start (consistent derivative, first step size) is the numpy class's own; the arrays of
    the integration then live in this object and :func:`bdf_step` updates them in place. The
    attributes are those of :class:`spheroid.stepping.Stepper`.
    """

    def __init__(self, disc, t0, y0, z0, t_bound, *, rtol=1e-6, atol=1e-9):
        start = BDFDAE(disc, t0, y0, z0, t_bound, rtol=rtol, atol=atol)
        self.disc = disc
        size = start.x.size
        self.x = start.x.copy()
        self.differences = start.differences
        self.jac = np.ascontiguousarray(start.jac)
        self._per_cell, self._par = compiled.model_arrays(disc)
        self._w = np.empty((disc.n, 12))
        self._phi = np.empty(size)
        self._rowscale = np.empty(size)
        self._lu_work = np.zeros((2 * LOWER + UPPER + 1, size))
        self._piv = np.zeros(size, dtype=np.int64)
        self._fs = np.array([start.t, start.h, start.t_bound, rtol, atol, start.newton_tol])
        self._ist = np.array([start.order, 0, 1, 0, start.nfev, start.njev, start.nlu, 0],
                             dtype=np.int64)
        self._x_eval = self.x.copy()
        self._phi_eval, _ = disc.dae_residual(start.lin)
        self.status = "running"

    def step(self) -> None:
        """Advance by one accepted step (raises :class:`SolverError` if that is impossible)."""
        if self.status != "running":
            raise SolverError("BDF-DAE: the integration has finished")
        t = self.t
        code = bdf_step(self.x, self.differences, self.jac, self._lu_work, self._piv, self._fs,
                        self._ist, self._per_cell, self._par, self._w, self._phi, self._rowscale,
                        self._x_eval, self._phi_eval)
        if code < 0:
            raise SolverError(_FAILURES[code].format(h_min=1e-12 * max(1.0, abs(t)), t=t))
        if code == FINISHED:
            self.status = "finished"

    def may_be_terminal(self, volume0, options, chi) -> bool:
        key = (volume0, options, chi)
        if getattr(self, "_terminal_key", None) != key:
            collapse = (math.log(options.collapse_volume) if options.collapse_volume > 0
                        else -np.inf)
            self._thresholds = np.array([collapse, math.log(options.unbounded_volume),
                                         math.log(options.certain_growth_size),
                                         options.steady_rate, math.log(options.resorbed_size)])
            self._terminal_key = key
        return bool(_may_be_terminal(self._x_eval, self._phi_eval, math.log(volume0),
                                     self._thresholds, chi))

    def state(self):
        return self.disc.split(self.x)

    def observed(self):
        """``(rho_N, rates, log_g)`` at the last evaluated Newton iterate."""
        xe, pe = self._x_eval, self._phi_eval
        return float(xe[-1]), np.stack((pe[0::4], pe[1::4])), xe[0::4] + 2.0 * xe[1::4]

    t = property(lambda self: float(self._fs[_T]))
    h = property(lambda self: float(self._fs[_H]))
    order = property(lambda self: int(self._ist[_ORDER]))
    nfev = property(lambda self: int(self._ist[_NFEV]))
    njev = property(lambda self: int(self._ist[_NJEV]))
    nlu = property(lambda self: int(self._ist[_NLU]))
    newton_iterations = property(lambda self: int(self._ist[_NEWTON]))
    y = property(lambda self: self.disc.split(self.x)[0])
    z = property(lambda self: self.disc.split(self.x)[1])
