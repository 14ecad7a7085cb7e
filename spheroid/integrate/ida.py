"""SUNDIALS IDA on the discrete spheroid (optional, needs scikit-sundae: ``pip install .[ida]``).

IDA integrates the same semi-explicit DAE as :mod:`spheroid.integrate.dae`,

.. math:: F(x, x') = \\begin{pmatrix} y' - \\dot y(y, z) \\\\ E(y, z) \\end{pmatrix} = 0,

(``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta`` for the growth rows, the discrete
force balance and kinematics for the elastic rows) with its banded direct solver on
``dF/dx + c_j dF/dx'``, assembled from the same banded Jacobian ``d Phi / d x``. With numba the
residual and Jacobian are the compiled kernels of :mod:`spheroid.kernels.compiled`, otherwise the numpy
reference. IDA runs in one-step mode, so the driver checks the terminal conditions after every
internal step, as for the other integrators.
"""

from __future__ import annotations

import numpy as np

from symbolic.errors import ParameterError, SolverError

from .dae import BDFDAE
from .stepping import Stepper

__all__ = ["IDAStepper"]


class IDAStepper(Stepper):
    """One-step IDA from a consistent state ``(y0, z0)`` (see :class:`spheroid.integrate.stepping.Stepper`).

    Parameters
    ----------
    disc : the discretisation.
    t0, y0, z0, t_bound : start time, consistent initial state, end time.
    rtol, atol : tolerances (IDA controls all variables; ``atol`` applies to each).
    compiled : evaluate with :mod:`spheroid.kernels.compiled` (needs numba).
    """

    def __init__(self, disc, t0, y0, z0, t_bound, *, rtol=1e-6, atol=1e-9, compiled=False):
        try:
            from sksundae.ida import IDA
        except ImportError:
            raise ParameterError("`method` = 'IDA' needs scikit-sundae "
                                 "(pip install sizecontrol[ida])") from None
        start = BDFDAE(disc, t0, y0, z0, t_bound, rtol=rtol, atol=atol)  # consistent x'(t0)
        xp0 = start.differences[1] / start.h
        self.disc, self.t_bound = disc, float(t_bound)
        self.x = start.x.copy()
        size = self.x.size
        self._diff = np.zeros(size, dtype=bool)
        self._diff[0::4] = self._diff[1::4] = True
        self._phi = np.empty(size)
        self._scale = np.empty(size)
        self._ab = np.empty((disc.DAE_LOWER + disc.DAE_UPPER + 1, size))
        if compiled:
            from ..kernels import compiled as kernels

            self._per_cell, self._par = kernels.model_arrays(disc)
            self._w = np.empty((disc.n, 12))
            self._kernels = kernels
        else:
            self._kernels = None
        self.nfev = self.njev = 0
        self.status = "running"
        self._solver = IDA(self._residual, jacfn=self._jacobian, rtol=rtol, atol=atol,
                           algebraic_idx=np.flatnonzero(~self._diff), linsolver="band",
                           lband=disc.DAE_LOWER, uband=disc.DAE_UPPER, max_num_steps=100_000)
        self._solver.init_step(float(t0), self.x, xp0)
        self.t = float(t0)
        self._observe()

    # ------------------------------------------------------------------ model
    def _evaluate(self, x) -> bool:
        """``Phi(x)`` into ``self._phi``; whether it is finite."""
        self.nfev += 1
        if self._kernels is not None:
            return self._kernels.dae_residual(x, self._per_cell, self._par, self._w, self._phi,
                                              self._scale)
        y, z = self.disc.split(x)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            self._lin = self.disc.linearize(y, z)
            self._phi[:], _ = self.disc.dae_residual(self._lin)
        return bool(np.all(np.isfinite(self._phi)))

    def _residual(self, t, x, xp, res):
        self._evaluate(np.asarray(x))
        res[:] = np.where(self._diff, xp - self._phi, self._phi)

    def _jacobian(self, t, x, xp, res, cj, jj):
        self.njev += 1
        x = np.ascontiguousarray(x)
        if self._kernels is not None:
            self._kernels.dae_jacobian(x, self._per_cell, self._par, self._w, self._ab)
        else:
            y, z = self.disc.split(x)
            with np.errstate(over="ignore", invalid="ignore"):
                self._ab[:] = self.disc.dae_jacobian_banded(self.disc.linearize(y, z))
        upper, size = self.disc.DAE_UPPER, x.size
        for row_in_ab in range(self._ab.shape[0]):
            offset = upper - row_in_ab  # column - row
            cols = np.arange(max(0, offset), min(size, size + offset))
            rows = cols - offset
            values = self._ab[row_in_ab, cols]
            jj[rows, cols] = np.where(self._diff[rows], -values, values)
        jj[np.flatnonzero(self._diff), np.flatnonzero(self._diff)] += cj

    # ------------------------------------------------------------------ protocol
    def step(self) -> None:
        if self.status != "running":
            raise SolverError("IDA: the integration has finished")
        out = self._solver.step(self.t_bound, method="onestep", tstop=self.t_bound)
        if not out.success:
            raise SolverError(f"IDA failed at t = {self.t:.6g}: {out.message}")
        self.t = float(out.t[-1]) if np.ndim(out.t) else float(out.t)
        self.x = np.array(out.y).reshape(-1).copy()
        if self.t >= self.t_bound:
            self.status = "finished"
        self._observe()

    def _observe(self) -> None:
        if not self._evaluate(self.x):
            raise SolverError(f"IDA: non-finite residual at t = {self.t:.6g}")
        self._observed_phi = self._phi.copy()

    def observed(self):
        x, phi = self.x, self._observed_phi
        return float(x[-1]), np.stack((phi[0::4], phi[1::4])), x[0::4] + 2.0 * x[1::4]

    def state(self):
        return self.disc.split(self.x)

    y = property(lambda self: self.disc.split(self.x)[0])
    z = property(lambda self: self.disc.split(self.x)[1])
