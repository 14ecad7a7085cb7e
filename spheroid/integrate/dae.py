"""A variable-order BDF integrator for the spheroid as a differential-algebraic system.

The discrete spheroid (the growth laws ``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta``
with the stress balance ``eq:full-sphere-stress-balance``) is a semi-explicit index-1 DAE

.. math:: \\dot y = F(y, z), \\qquad 0 = E(y, z),

with the growth state ``y`` and the elastic state ``z`` (:mod:`spheroid.model.discretization`),
solved *together* by one banded Newton iteration per BDF step (orders 1-5, Shampine & Reichelt
1997), the local error controlled on ``y`` only.

The method in full (no inner Newton loop, ``O(N)`` per step): docs/numerics.md, "BDF-DAE: the
method (`spheroid/integrate/dae.py`)". Where the steps go, and what a fold of the elastic
equilibrium does to the integrator: docs/numerics.md, "Time integration: where the steps go,
folds".
"""

from __future__ import annotations

import math

import numpy as np

from symbolic.errors import SolverError

from ..kernels.bdf_constants import (
    ALPHA,
    ERROR_CONST,
    GAMMA,
    MAX_FACTOR,
    MAX_ORDER,
    MIN_FACTOR,
    NEWTON_MAXITER,
)
from ..model.discretization import Discretization, Linearization
from ..model.layout import LR, LT, SLOTS
from .stepping import Stepper

__all__ = ["DAEProblem", "SpheroidDAE", "BDFDAE"]



def _rescale_matrix(order: int, factor: float) -> np.ndarray:
    """Matrix that maps backward differences of step ``h`` to those of step ``factor h``."""
    i = np.arange(1, order + 1)[:, None]
    j = np.arange(1, order + 1)[None, :]
    m = np.zeros((order + 1, order + 1))
    m[1:, 1:] = (i - 1 - factor * j) / i
    m[0] = 1.0
    return np.cumprod(m, axis=0)


def _change_step(differences: np.ndarray, order: int, factor: float) -> None:
    """Rescale the difference array in place for a step-size change by ``factor``."""
    transform = _rescale_matrix(order, factor) @ _rescale_matrix(order, 1.0)
    differences[: order + 1] = transform.T @ differences[: order + 1]


class DAEProblem:
    """The contract between :class:`BDFDAE` and the system it integrates.

    A semi-explicit index-1 DAE in one combined state vector ``x`` of length :attr:`size`,

    .. math:: M \\dot x = \\Phi(x), \\qquad M = \\operatorname{diag}(\\text{differential}),

    i.e. ``y' = f(y, z)`` on the rows where :attr:`differential` is true and ``0 = g(y, z)`` on
    the others, with ``dg/dz`` non-singular along the solution (index 1). The Jacobian
    ``dPhi/dx`` is banded with :attr:`lower` sub- and :attr:`upper` super-diagonals, in LAPACK
    band storage: ``ab[upper + i - j, j] = dPhi_i/dx_j``.

    Subclasses define :attr:`size`, :attr:`lower`, :attr:`upper`, :attr:`differential`,
    :meth:`residual` and :meth:`jacobian_banded`; the other methods have defaults.

    Attributes
    ----------
    size : int
        Length of ``x``.
    lower, upper : int
        Band widths of ``dPhi/dx`` below and above the diagonal.
    differential : numpy.ndarray
        Boolean mask of length :attr:`size`: the rows and unknowns of ``y``. The local error is
        controlled on these only (for an index-1 system ``z`` follows from ``y``).
    """

    size: int
    lower: int
    upper: int
    differential: np.ndarray

    def evaluate(self, x: np.ndarray):
        """What :meth:`residual`, :meth:`jacobian_banded` and :meth:`observed` need at ``x``
        (an object of the problem's choosing, computed once per iterate). Default: ``x``."""
        return x

    def residual(self, point) -> np.ndarray:
        """``Phi`` at an :meth:`evaluate` result: ``f`` on the differential rows, ``g`` on the
        algebraic rows. Non-finite entries mark a state outside the domain."""
        raise NotImplementedError

    def jacobian_banded(self, point) -> np.ndarray:
        """``dPhi/dx`` at an :meth:`evaluate` result, shape ``(lower + upper + 1, size)``."""
        raise NotImplementedError

    def combine(self, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        """The combined state from the differential part ``y`` and the algebraic part ``z``.
        Default: ``y`` and ``z`` in the order of the :attr:`differential` mask."""
        x = np.empty(self.size)
        x[self.differential], x[~self.differential] = y, z
        return x

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of :meth:`combine`: ``(y, z)``."""
        return x[self.differential], x[~self.differential]

    def observed(self, point):
        """What the driver's outcome test reads at an :meth:`evaluate` result
        (:meth:`spheroid.integrate.stepping.Stepper.observed`); only the spheroid defines it."""
        raise NotImplementedError(f"{type(self).__name__} defines no observed quantities")


class SpheroidDAE(DAEProblem):
    """The discrete spheroid as a :class:`DAEProblem`.

    The combined state interleaves growth and elastic unknowns per cell,
    ``x = (lR_k, lT_k, q_k, rho_k)`` (:meth:`Discretization.combine`); the growth rows are the
    rates ``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta``, the elastic rows the force
    balance and the kinematic recurrence; the band is ``(l, u) = (5, 5)``.

    Parameters
    ----------
    disc : Discretization
        The discretisation.
    """

    def __init__(self, disc: Discretization):
        self.disc = disc
        self.size = 4 * disc.n
        self.lower, self.upper = disc.DAE_LOWER, disc.DAE_UPPER
        self.differential = np.zeros(self.size, dtype=bool)
        self.differential[LR::SLOTS] = self.differential[LT::SLOTS] = True

    def evaluate(self, x: np.ndarray) -> Linearization:
        return self.disc.linearize(*self.disc.split(x))

    def residual(self, lin: Linearization) -> np.ndarray:
        return self.disc.dae_residual(lin)[0]

    def jacobian_banded(self, lin: Linearization) -> np.ndarray:
        return self.disc.dae_jacobian_banded(lin)

    def combine(self, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        return self.disc.combine(y, z)

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.disc.split(x)

    def observed(self, lin: Linearization):
        """``(rho_N, rates, log_g)`` at ``lin``."""
        return float(lin.rho[-1]), self.disc.rates(lin).reshape(2, self.disc.n), lin.log_g


class BDFDAE(Stepper):
    """Integrate a semi-explicit index-1 DAE from a consistent state ``(y0, z0)``.

    Parameters
    ----------
    problem : DAEProblem or Discretization
        The system; a :class:`~spheroid.model.discretization.Discretization` is wrapped in
        :class:`SpheroidDAE`.
    t0 : float
        Initial time.
    y0, z0 : numpy.ndarray
        Consistent initial state (``g(y0, z0) = 0``; for the spheroid ``E(y0, z0) = 0``), in
        the layout of ``problem.combine``.
    t_bound : float
        End time.
    rtol, atol : float
        Tolerances; the local error is controlled on the differential unknowns (for the
        spheroid the log-growth variables), the Newton iteration on all.

    Attributes
    ----------
    problem : DAEProblem
        The system.
    t, x : current time and combined state; ``lin`` the ``problem.evaluate`` result of the last
        evaluated Newton iterate (within the Newton tolerance of ``x``).
    h, order : size and BDF order of the next step.
    status : ``"running"`` or ``"finished"``.
    nfev, njev, nlu : residual evaluations, Jacobian evaluations, LU factorisations.
    """

    def __init__(self, problem: DAEProblem | Discretization, t0: float, y0: np.ndarray,
                 z0: np.ndarray, t_bound: float, *, rtol: float = 1e-6, atol: float = 1e-9):
        if isinstance(problem, Discretization):
            problem = SpheroidDAE(problem)
        self.problem = problem
        self.t, self.t_bound = float(t0), float(t_bound)
        self.rtol, self.atol = rtol, atol
        if np.size(y0) + np.size(z0) != problem.size:
            raise ValueError(f"`y0`, `z0` give {np.size(y0) + np.size(z0)} unknowns, the problem "
                             f"has {problem.size}")
        self.x = problem.combine(y0, z0)
        size = self.x.size
        self.differential = np.asarray(problem.differential, dtype=bool)
        self.nfev = self.njev = self.nlu = 0
        self.newton_iterations = 0
        self.status = "running"
        self.newton_tol = max(10 * np.finfo(float).eps / rtol, min(0.03, rtol**0.5))
        lower, upper = problem.lower, problem.upper
        self._lower, self._upper = lower, upper
        rows = np.arange(lower + upper + 1)[:, None]
        cols = np.arange(size)[None, :]
        self._band_row = cols - (upper - rows)  # matrix row of every band entry
        self._band_valid = (self._band_row >= 0) & (self._band_row < size)
        self._band_row = np.clip(self._band_row, 0, size - 1)
        self.lin, phi = self._evaluate(self.x)
        if phi is None:
            raise SolverError("BDF-DAE: the initial state has a non-finite residual")
        self.jac = self._jacobian(self.lin)
        xdot = self._consistent_derivative(phi)
        self.h = min(self._initial_step(xdot), self.t_bound - self.t)
        self.order = 1
        self.n_equal_steps = 0
        self.differences = np.zeros((MAX_ORDER + 3, size))
        self.differences[0] = self.x
        self.differences[1] = self.h * xdot
        self._lu = None
        self._jac_current = True

    def _initial_step(self, xdot: np.ndarray) -> float:
        """``0.01 |x| / |x'|`` in the scaled norm of the growth variables (1e-6 if either is
        negligible, as at a start with all ``log gamma = 0``)."""
        diff = self.differential
        scale = self.atol + self.rtol * np.abs(self.x)
        size = math.sqrt(np.mean((self.x[diff] / scale[diff]) ** 2))
        speed = math.sqrt(np.mean((xdot[diff] / scale[diff]) ** 2))
        if size < 1e-5 or speed < 1e-5:
            return 1e-6
        return 0.01 * size / speed

    # ------------------------------------------------------------------ model
    def _evaluate(self, x: np.ndarray):
        self.nfev += 1
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            lin = self.problem.evaluate(x)
            phi = self.problem.residual(lin)
        if not np.all(np.isfinite(phi)):
            return None, None
        return lin, phi

    def _jacobian(self, lin) -> np.ndarray:
        self.njev += 1
        with np.errstate(over="ignore", invalid="ignore"):
            jac = self.problem.jacobian_banded(lin)
        if not np.all(np.isfinite(jac)):
            raise SolverError("BDF-DAE: the Jacobian overflowed (a cell is stretched or crushed "
                              "beyond floating-point range)")
        return jac

    def _row_scaled(self, jac: np.ndarray, row_factor: np.ndarray) -> np.ndarray:
        """``diag(row_factor) @ J`` in band storage."""
        return jac * np.where(self._band_valid, row_factor[self._band_row], 0.0)

    def _factor(self, ab: np.ndarray):
        from scipy.linalg.lapack import dgbtrf

        lower = self._lower
        work = np.zeros((2 * lower + self._upper + 1, ab.shape[1]))
        work[lower:] = ab
        lu, piv, info = dgbtrf(work, lower, self._upper)
        self.nlu += 1
        if info != 0:
            raise SolverError(f"BDF-DAE: singular iteration matrix (LAPACK gbtrf info {info})")
        return lu, piv

    def _solve(self, lu_piv, rhs: np.ndarray) -> np.ndarray:
        from scipy.linalg.lapack import dgbtrs

        lu, piv = lu_piv
        out, info = dgbtrs(lu, self._lower, self._upper, rhs, piv)
        if info != 0:
            raise SolverError(f"BDF-DAE: LAPACK gbtrs info {info}")
        return out

    def _consistent_derivative(self, phi: np.ndarray) -> np.ndarray:
        """``x' = (F, z')`` with ``dE/dy y' + dE/dz z' = 0``."""
        ab = self._row_scaled(self.jac, (~self.differential).astype(float))
        ab[self._upper, self.differential] = 1.0  # identity rows for the growth variables
        rhs = np.where(self.differential, phi, 0.0)
        return self._solve(self._factor(ab), rhs)

    def _iteration_matrix(self, c: float):
        """LU of ``[I - c J_F ; J_E]`` (growth rows scaled by ``-c``, identity added)."""
        factor = np.where(self.differential, -c, 1.0)
        ab = self._row_scaled(self.jac, factor)
        ab[self._upper, self.differential] += 1.0
        return self._factor(ab)

    # ------------------------------------------------------------------ Newton
    def _newton(self, x_pred, psi, c, scale):
        """Solve the BDF equations from the prediction; returns (converged, x, d, iterations).

        ``self.lin`` is left at the last evaluated iterate, within the Newton tolerance of the
        returned state (it serves the outcome checks, not the integration)."""
        x, d = x_pred.copy(), np.zeros_like(x_pred)
        diff = self.differential
        norm_old, rate = None, None
        for k in range(NEWTON_MAXITER):
            lin, phi = self._evaluate(x)
            if lin is None:
                return False, x, d, k + 1
            self._newton_lin = lin
            rhs = np.where(diff, c * phi - psi - d, -phi)
            step = self._solve(self._lu, rhs)
            self.newton_iterations += 1
            if not np.all(np.isfinite(step)):
                return False, x, d, k + 1
            norm = math.sqrt(np.mean((step / scale) ** 2))
            if norm <= 1e-3 * self.newton_tol:
                # at the round-off floor of the elastic residual: nothing left to improve
                return True, x + step, d + step, k + 1
            if norm_old is not None:
                rate = norm / norm_old
            if rate is not None and (rate >= 1.0 or
                                     rate ** (NEWTON_MAXITER - k) / (1 - rate) * norm
                                     > self.newton_tol):
                return False, x, d, k + 1
            x = x + step
            d = d + step
            if norm == 0.0 or (rate is not None and rate / (1 - rate) * norm < self.newton_tol):
                return True, x, d, k + 1
            norm_old = norm
        return False, x, d, NEWTON_MAXITER

    # ------------------------------------------------------------------ step
    def step(self) -> None:
        """Advance by one accepted step (raises :class:`SolverError` if that is impossible)."""
        if self.status != "running":
            raise SolverError("BDF-DAE: the integration has finished")
        t, order = self.t, self.order
        remaining = self.t_bound - t
        if self.h > remaining:
            _change_step(self.differences, order, remaining / self.h)
            self.h = remaining
            self._lu = None
        h_min = 1e-12 * max(1.0, abs(t))
        diff = self.differential
        while True:
            if self.h < h_min:
                raise SolverError(f"BDF-DAE: the step size fell below {h_min:.1e} at t = {t:.6g} "
                                  "(a fold or discontinuity of the elastic equilibrium)")
            h, order = self.h, self.order
            t_new = t + h
            x_pred = np.sum(self.differences[: order + 1], axis=0)
            scale = self.atol + self.rtol * np.abs(x_pred)
            psi = self.differences[1: order + 1].T @ GAMMA[1: order + 1] / ALPHA[order]
            c = h / ALPHA[order]
            converged = False
            while not converged:
                if self._lu is None:
                    self._lu = self._iteration_matrix(c)
                converged, x_new, d, n_iter = self._newton(x_pred, psi, c, scale)
                if not converged:
                    if self._jac_current:
                        break
                    lin_pred, phi_pred = self._evaluate(x_pred)
                    if lin_pred is None:
                        break
                    self.jac = self._jacobian(lin_pred)
                    self._jac_current = True
                    self._lu = None
            if not converged:
                self.h *= 0.5
                _change_step(self.differences, order, 0.5)
                self._lu = None
                # the algebraic rows of the iteration matrix do not tend to I as h -> 0 (unlike
                # an ODE's): a Jacobian taken at the failed step's prediction must be taken again
                # at the halved step's
                self._jac_current = False
                continue
            scale = self.atol + self.rtol * np.abs(x_new)
            error = ERROR_CONST[order] * d
            error_norm = self._norm(error, scale, diff)
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
            if error_norm > 1.0:
                factor = max(MIN_FACTOR, safety * error_norm ** (-1.0 / (order + 1)))
                self.h *= factor
                _change_step(self.differences, order, factor)
                self._lu = None
                continue
            break
        # accept
        self.t, self.x = t_new, x_new
        self.lin = self._newton_lin
        self._jac_current = False
        dd = self.differences
        dd[order + 2] = d - dd[order + 1]
        dd[order + 1] = d
        for i in reversed(range(order + 1)):
            dd[i] += dd[i + 1]
        if self.t >= self.t_bound:
            self.status = "finished"
            return
        self.n_equal_steps += 1
        if self.n_equal_steps < order + 1:
            return
        # order selection from the error estimates of orders order-1, order, order+1
        norms = [np.inf, error_norm, np.inf]
        if order > 1:
            norms[0] = self._norm(ERROR_CONST[order - 1] * dd[order], scale, diff)
        if order < MAX_ORDER:
            norms[2] = self._norm(ERROR_CONST[order + 1] * dd[order + 2], scale, diff)
        with np.errstate(divide="ignore"):
            factors = np.array(norms) ** (-1.0 / (order + np.arange(3)))
        delta = int(np.argmax(factors)) - 1
        self.order = order + delta
        factor = min(MAX_FACTOR, safety * float(np.max(factors)))
        self.h *= factor
        _change_step(dd, self.order, factor)
        self.n_equal_steps = 0
        self._lu = None

    @staticmethod
    def _norm(error: np.ndarray, scale: np.ndarray, mask: np.ndarray) -> float:
        """RMS of ``error / scale`` over the growth variables."""
        return math.sqrt(np.mean((error[mask] / scale[mask]) ** 2))

    def observed(self):
        """``problem.observed`` at the last evaluated Newton iterate (``lin``); for the spheroid
        ``(rho_N, rates, log_g)``."""
        return self.problem.observed(self.lin)

    @property
    def disc(self) -> Discretization:
        """The spheroid discretisation (only for a :class:`SpheroidDAE` problem)."""
        return self.problem.disc

    @property
    def y(self) -> np.ndarray:
        return self.problem.split(self.x)[0]

    @property
    def z(self) -> np.ndarray:
        return self.problem.split(self.x)[1]
