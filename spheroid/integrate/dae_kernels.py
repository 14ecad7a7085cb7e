"""BDF-DAE whose steps run in compiled code, ahead-of-time or just-in-time.

:class:`CompiledBDFDAE` is :class:`spheroid.integrate.dae.BDFDAE` with :meth:`~CompiledBDFDAE.step` one
call of the compiled ``bdf_step`` (:mod:`spheroid.kernels.dae_compiled`, a transcription of
:meth:`spheroid.integrate.dae.BDFDAE.step`), taken from a :class:`spheroid.kernels.aot.Kernels`: the cached
ahead-of-time module of :mod:`spheroid.kernels.aot` (no numba in the process) or numba's dispatchers.
Both are the same functions, so both give the same run; this module itself imports neither
numba nor scipy.
"""

from __future__ import annotations

import math

import numpy as np

from symbolic.errors import SolverError

from ..kernels import aot
from .dae import BDFDAE
from ..model.layout import (
    _H,
    _NEWTON,
    _NFEV,
    _NJEV,
    _NLU,
    _ORDER,
    _T,
    FINISHED,
    JACOBIAN_OVERFLOW,
    LOWER,
    SINGULAR,
    STEP_TOO_SMALL,
    UPPER,
    model_arrays,
)
from .stepping import Stepper

__all__ = ["CompiledBDFDAE"]

_FAILURES = {
    STEP_TOO_SMALL: "BDF-DAE: the step size fell below {h_min:.1e} at t = {t:.6g} (a fold or "
                    "discontinuity of the elastic equilibrium)",
    JACOBIAN_OVERFLOW: "BDF-DAE: the Jacobian overflowed (a cell is stretched or crushed beyond "
                       "floating-point range)",
    SINGULAR: "BDF-DAE: singular iteration matrix (zero pivot in the banded LU)",
}


class _Start(BDFDAE):
    """The numpy class's start (consistent derivative, first step size) with the banded LU of
    the kernels in place of LAPACK's, so that the start needs no scipy."""

    def __init__(self, kernels, *args, **kwargs):
        self._kernels = kernels
        super().__init__(*args, **kwargs)

    def _factor(self, ab):
        lu = np.zeros((2 * self._lower + self._upper + 1, ab.shape[1]))
        lu[self._lower:] = ab
        piv = np.zeros(ab.shape[1], dtype=np.int64)
        self.nlu += 1
        if self._kernels.band_factor(lu, piv, self._lower, self._upper) != 0:
            raise SolverError(_FAILURES[SINGULAR])
        return lu, piv

    def _solve(self, lu_piv, rhs):
        lu, piv = lu_piv
        out = np.array(rhs, dtype=float)
        self._kernels.band_solve(lu, piv, self._lower, self._upper, out)
        return out


class CompiledBDFDAE(Stepper):
    """:class:`spheroid.integrate.dae.BDFDAE` whose :meth:`step` runs in compiled code.

    Parameters
    ----------
    disc, t0, y0, z0, t_bound, rtol, atol : as for :class:`spheroid.integrate.dae.BDFDAE`.
    kernels : :class:`spheroid.kernels.aot.Kernels` (default: numba's just-in-time kernels).

    The start (consistent derivative, first step size) is the numpy class's own; the arrays of
    the integration then live in this object and ``bdf_step`` updates them in place. The
    attributes are those of :class:`spheroid.integrate.stepping.Stepper`.
    """

    def __init__(self, disc, t0, y0, z0, t_bound, *, rtol=1e-6, atol=1e-9, kernels=None):
        kernels = aot.kernels("numba") if kernels is None else kernels
        self.kernels = kernels
        start = _Start(kernels, disc, t0, y0, z0, t_bound, rtol=rtol, atol=atol)
        self.disc = disc
        size = start.x.size
        self.x = start.x.copy()
        self.differences = start.differences
        self.jac = np.ascontiguousarray(start.jac)
        self._per_cell, self._par = model_arrays(disc)
        self._w = np.empty((disc.n, 12))
        self._phi = np.empty(size)
        self._rowscale = np.empty(size)
        # the iteration matrix's factors, column-major (spheroid.kernels.compiled.band_factor_columns)
        self._lu_work = np.zeros((size, 2 * LOWER + UPPER + 1))
        self._piv = np.zeros(size, dtype=np.int64)
        self._fs = np.array([start.t, start.h, start.t_bound, rtol, atol, start.newton_tol])
        self._ist = np.array([start.order, 0, 1, 0, start.nfev, start.njev, start.nlu, 0],
                             dtype=np.int64)
        self._x_eval = self.x.copy()
        self._phi_eval = np.ascontiguousarray(disc.dae_residual(start.lin)[0])
        self.status = "running"

    def step(self) -> None:
        """Advance by one accepted step (raises :class:`SolverError` if that is impossible)."""
        if self.status != "running":
            raise SolverError("BDF-DAE: the integration has finished")
        t = self.t
        code = self.kernels.bdf_step(self.x, self.differences, self.jac, self._lu_work,
                                     self._piv, self._fs, self._ist, self._per_cell, self._par,
                                     self._w, self._phi, self._rowscale, self._x_eval,
                                     self._phi_eval)
        if code < 0:
            raise SolverError(_FAILURES[code].format(h_min=1e-12 * max(1.0, abs(t)), t=t))
        if code == FINISHED:
            self.status = "finished"

    def may_be_terminal(self, volume0, options, chi) -> bool:
        key = (volume0, id(options), chi)  # the same objects at every step of a run
        if getattr(self, "_terminal_key", None) != key:
            collapse = (math.log(options.collapse_volume) if options.collapse_volume > 0
                        else -np.inf)
            self._thresholds = np.array([collapse, math.log(options.unbounded_volume),
                                         math.log(options.certain_growth_size),
                                         options.steady_rate, math.log(options.resorbed_size)])
            self._terminal_key = key
        return bool(self.kernels.may_be_terminal(self._x_eval, self._phi_eval,
                                                 math.log(volume0), self._thresholds, chi))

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
