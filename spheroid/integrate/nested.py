"""The nested formulation: the growth ODE ``dy/dt = F(y)`` with the elastic equilibrium solved
inside every evaluation, for scipy's integrators.

Implicit integrators get the exact Jacobian by the implicit-function theorem,
``dF/dy = F_y - F_z E_z^{-1} E_y``; scipy's BDF, with compiled kernels, works with the banded
iteration matrix of the combined system instead of the dense ``dF/dy``
(:class:`_BandedNested`). The driver (:func:`spheroid.solver.simulate`) uses these steppers for
the scipy methods and for the detour over a fold of the elastic equilibrium.
"""

from __future__ import annotations

import numpy as np

from symbolic.errors import SolverError

from ..model.discretization import Discretization
from ..model.elastic import Equilibrium, EquilibriumSolver
from ..model.layout import LOWER, LR, LT, SLOTS, UPPER, WORK_COLUMNS
from .methods import IMPLICIT_METHODS
from .stepping import Stepper

__all__ = ["GrowthSystem"]

_IMPLICIT = set(IMPLICIT_METHODS)


class GrowthSystem:
    """``dy/dt = F(y)`` of the discrete spheroid, with a warm-started elastic solve.

    Attributes
    ----------
    nfev, njev : right-hand-side and Jacobian evaluations.
    solver : the elastic :class:`EquilibriumSolver` (counts Newton iterations).
    """

    def __init__(self, disc: Discretization, solver: EquilibriumSolver | None = None):
        self.disc = disc
        self.solver = solver or EquilibriumSolver(disc)
        self.nfev = 0
        self.njev = 0
        self._z: np.ndarray | None = None
        self._y: np.ndarray | None = None
        self._last: Equilibrium | None = None

    def warm_start(self, y: np.ndarray, z: np.ndarray) -> None:
        """Take ``z``, the elastic state of ``y``, as the warm start of the next solve."""
        self._z, self._y, self._last = np.array(z, dtype=float), np.array(y, dtype=float), None

    def equilibrium(self, y: np.ndarray, guess: np.ndarray | None = None) -> Equilibrium:
        """Elastic equilibrium at ``y``, warm-started from the last one computed (and returned
        as is when ``y`` is that same state); ``guess``: a first Newton start tried before it
        (:meth:`spheroid.model.elastic.EquilibriumSolver.solve`)."""
        if self._last is not None and np.array_equal(y, self._y):
            return self._last
        eq = self.solver.solve(y, self._z, self._y, guess=guess)
        self._z, self._y, self._last = eq.z, y.copy(), eq
        return eq

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        self.nfev += 1
        return self.disc.rates(self.equilibrium(y).lin)

    def jac(self, t: float, y: np.ndarray) -> np.ndarray:
        self.njev += 1
        lin = self.equilibrium(y).lin
        f_y, f_z = self.disc.rate_jacobians(lin)
        e_y = self.disc.residual_growth_jacobian(lin)
        from scipy.linalg import solve_banded

        dz_dy = solve_banded((self.disc.LOWER, self.disc.UPPER), self.disc.jacobian_banded(lin),
                             e_y, check_finite=False)
        return f_y - f_z @ dz_dy


class _BandedJacobian:
    r"""``dF/dy`` of the nested formulation kept implicit, as the banded ``dPhi/dx`` of the
    combined system at ``(y, z(y))`` (:func:`spheroid.kernels.assembly.dae_jacobian`).

    scipy's BDF only forms ``I - c J``, factorises it and solves with it. ``c J`` and
    ``I - c J`` are represented here by ``(band, c)``: by the implicit-function theorem,
    ``(I - c F_y + c F_z E_z^{-1} E_y) v = b`` is the growth part of the banded system

    .. math:: \begin{pmatrix} I - c F_y & -c F_z \\ E_y & E_z \end{pmatrix}
              \begin{pmatrix} v \\ w \end{pmatrix} = \begin{pmatrix} b \\ 0 \end{pmatrix},

    the iteration matrix of the combined BDF-DAE in the per-cell ordering (``O(N)`` to
    factorise, where the dense ``2N x 2N`` matrix costs ``O(N^3)``).
    """

    __array_ufunc__ = None  # ``ndarray - self`` and ``float * self`` come here

    def __init__(self, band: np.ndarray, c: float = 1.0):
        self.band, self.c = band, c

    def __rmul__(self, c):
        return _BandedJacobian(self.band, self.c * float(c))


class _BandedIdentity:
    """The ``I`` of scipy's ``I - c J`` for a :class:`_BandedJacobian` ``J``."""

    def __sub__(self, scaled: _BandedJacobian):
        return scaled


class _BandedNested:
    """Banded Jacobian, factorisation and solve of the nested formulation for scipy's BDF,
    evaluated with compiled kernels (:class:`spheroid.kernels.aot.Kernels`, default numba's)."""

    def __init__(self, system: GrowthSystem, kernels=None):
        from ..kernels import aot

        kernels = aot.kernels("numba") if kernels is None else kernels
        self.system, self._compiled, self._factor = system, kernels, kernels.iteration_matrix
        disc = system.disc
        self._per_cell, self._par = disc.arrays
        self._w = np.empty((disc.n, WORK_COLUMNS))
        self._size = 4 * disc.n

    def jac(self, t: float, y: np.ndarray) -> _BandedJacobian:
        system, compiled = self.system, self._compiled
        system.njev += 1
        eq = system.equilibrium(y)
        x = system.disc.combine(y, eq.z)
        band = np.zeros((LOWER + UPPER + 1, self._size))
        if not compiled.dae_jacobian(x, self._per_cell, self._par, self._w, band):
            raise SolverError("nested BDF: the Jacobian overflowed (a cell is stretched or "
                              "crushed beyond floating-point range)")
        return _BandedJacobian(band)

    def lu(self, matrix: _BandedJacobian):
        lu = np.zeros((2 * LOWER + UPPER + 1, self._size))
        piv = np.zeros(self._size, dtype=np.int64)
        if self._factor(matrix.band, matrix.c, lu, piv) != 0:
            raise SolverError("nested BDF: singular iteration matrix (zero pivot in the "
                              "banded LU)")
        return lu, piv

    def solve_lu(self, factors, b: np.ndarray) -> np.ndarray:
        lu, piv = factors
        n = self.system.disc.n
        rhs = np.zeros(self._size)
        rhs[LR::SLOTS], rhs[LT::SLOTS] = b[:n], b[n:]
        self._compiled.band_solve(lu, piv, LOWER, UPPER, rhs)
        return np.concatenate((rhs[LR::SLOTS], rhs[LT::SLOTS]))


class _NestedStepper(Stepper):
    """A scipy OdeSolver on the nested formulation as a :class:`~spheroid.integrate.stepping.Stepper`
    (its evaluations are counted by the :class:`GrowthSystem`). With ``banded``, compiled
    kernels (:class:`spheroid.kernels.aot.Kernels`), scipy's BDF works with the banded matrices of
    :class:`_BandedNested` in place of the dense
    ``dF/dy`` (same linear systems, so the same steps to round-off)."""

    def __init__(self, method, system: GrowthSystem, t0, y0, t_end, rtol, atol,
                 first_step=None, banded=None):
        from scipy import integrate

        kwargs = {"rtol": rtol, "atol": atol}
        if first_step is not None:  # skip scipy's probing of a far trial state
            kwargs["first_step"] = min(first_step, t_end - t0)
        kernels, banded = banded, banded is not None and method == "BDF"
        if method in _IMPLICIT:
            # a placeholder for the banded path: the real Jacobian is installed below
            kwargs["jac"] = (lambda t, y: np.zeros((y.size, y.size))) if banded else system.jac
        self.system = system
        self.solver = getattr(integrate, method)(system.rhs, t0, y0, t_end, **kwargs)
        if banded:
            nested, solver = _BandedNested(system, kernels), self.solver
            solver.jac = nested.jac
            solver.J = nested.jac(t0, solver.y)
            solver.lu, solver.solve_lu, solver.I = nested.lu, nested.solve_lu, _BandedIdentity()
        eq = system.equilibrium(y0)
        self.lin, self.z = eq.lin, eq.z

    def step(self) -> None:
        message = self.solver.step()
        if self.solver.status == "failed":
            raise SolverError(f"integrator failed at t = {self.solver.t:g}: {message}")
        eq = self.system.equilibrium(self.solver.y)
        self.lin, self.z = eq.lin, eq.z

    def observed(self):
        disc, lin = self.system.disc, self.lin
        return float(lin.rho[-1]), disc.rates(lin).reshape(2, disc.n), lin.log_g

    t = property(lambda self: self.solver.t)
    y = property(lambda self: self.solver.y)
    status = property(lambda self: self.solver.status)
