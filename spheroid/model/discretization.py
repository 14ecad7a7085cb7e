"""Spatial discretisation of the radially symmetric growing spheroid, seen from numpy.

The continuous problem (``eq:full-sphere-kinematic``, ``eq:full-sphere-stress-balance``,
``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta``) is discretised on ``N`` cells of the
initial radius (:class:`Grid`). The unknowns are, per cell, the log-growth variables ``lR, lT``
(the growth state ``y``) and ``q = log|A|``, ``rho = log r`` of its outer node (the elastic
state ``z``); node radii are built from positive volume increments, the equilibrium equations
are the stationarity conditions of the discrete energy, and a uniform isotropic state is kept
to round-off (docs/design.md, points 6 and 7).

The physics is written once, in the compiled kernels of :mod:`spheroid.kernels.assembly`; this
module gives the discretisation its numpy face: :class:`Discretization` holds the grid, the
parameters and the model arrays of :mod:`spheroid.model.layout`, and takes the residuals, rates
and every Jacobian block (the elastic solver's, the nested formulation's, the steady states')
from the kernels' residual, banded Jacobian and per-cell table. The derivation, the resorption
damping, the anisotropy in the current configuration and the gradient regularisation of the
growth law are in docs/numerics.md, "The discrete model in detail".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from symbolic import _generated as gen
from symbolic.errors import N_MAX, check_int, check_real

from . import layout
from .parameters import SpheroidParameters

__all__ = ["Grid", "Discretization", "Linearization", "LOG3", "resorbed_size_for"]

LOG3 = math.log(3.0)


@dataclass(frozen=True)
class Grid:
    """``n`` cells on the initial radius ``[0, 1]``, uniform in ``R``.

    Attributes
    ----------
    nodes : ``R_0 = 0, ..., R_n = 1``.
    centroids : volume centroids ``((R_{k-1}^3 + R_k^3)/2)^{1/3}`` of the cells.
    volumes : ``V0_k = (R_k^3 - R_{k-1}^3)/3`` (volume over ``4 pi``); they sum to 1/3.
    """

    n: int
    nodes: np.ndarray = field(init=False, repr=False)
    centroids: np.ndarray = field(init=False, repr=False)
    volumes: np.ndarray = field(init=False, repr=False)

    MIN_CELLS = 8

    def __post_init__(self):
        n = check_int("n", self.n, lower=self.MIN_CELLS, upper=N_MAX)
        object.__setattr__(self, "n", n)
        nodes = np.arange(n + 1, dtype=float) / n
        cubes = nodes**3
        object.__setattr__(self, "nodes", nodes)
        object.__setattr__(self, "centroids", np.cbrt(0.5 * (cubes[:-1] + cubes[1:])))
        object.__setattr__(self, "volumes", np.diff(cubes) / 3.0)

    @property
    def log_mean_nodes(self) -> np.ndarray:
        """``log((R_{k-1} + R_k)/2)``."""
        return np.log(0.5 * (self.nodes[:-1] + self.nodes[1:]))


def _column(index: int, doc: str):
    return property(lambda self: self.table[:, index], doc=doc)


class Linearization:
    """The discrete spheroid at one state ``(y, z)``: its kernel evaluations, computed once each
    when first asked for.

    Attributes
    ----------
    x : the combined state (:func:`spheroid.model.layout.combine`).
    table : the per-cell table of :func:`spheroid.kernels.assembly.cell_table`; its columns
        are also attributes (``log_g``, ``t_r``, ``t_theta``, ``m_r``, ``b``, ``sigma`` ...).
    dae : ``(Phi, row scales)`` of :func:`spheroid.kernels.assembly.dae_residual`.
    band : ``d Phi / d x`` of :func:`spheroid.kernels.assembly.dae_jacobian`, band storage.
    """

    def __init__(self, y: np.ndarray, z: np.ndarray, disc: "Discretization"):
        self.disc = disc
        self.x = layout.combine(y, z)
        self.l_r, self.l_t = self.x[layout.LR::layout.SLOTS], self.x[layout.LT::layout.SLOTS]
        self.q, self.rho = self.x[layout.Q::layout.SLOTS], self.x[layout.RHO::layout.SLOTS]

    @cached_property
    def table(self) -> np.ndarray:
        disc = self.disc
        table = np.empty((disc.n, layout.TABLE_COLUMNS))
        disc.kernels.cell_table(self.x, *disc.arrays, table)
        return table

    @cached_property
    def dae(self) -> tuple[np.ndarray, np.ndarray]:
        disc = self.disc
        phi, scale = np.empty(self.x.size), np.empty(self.x.size)
        disc.kernels.dae_residual(self.x, *disc.arrays, np.empty((disc.n, layout.WORK_COLUMNS)),
                                  phi, scale)
        return phi, scale

    @cached_property
    def band(self) -> np.ndarray:
        disc = self.disc
        ab = np.empty((layout.LOWER + layout.UPPER + 1, self.x.size))
        disc.kernels.dae_jacobian(self.x, *disc.arrays, np.empty((disc.n, layout.WORK_COLUMNS)),
                                  ab)
        return ab

    @property
    def log_g(self) -> np.ndarray:
        """``log|G| = lR + 2 lT`` per cell."""
        return self.l_r + 2.0 * self.l_t

    @property
    def log_v(self) -> np.ndarray:
        """``log v_k = log(|A| |G| V0)``, the log current volume of each cell (over ``4 pi``)."""
        return self.q + self.log_g + self.disc.log_volumes

    b = _column(layout.C_B, "``log alpha_theta`` per cell.")
    u = _column(layout.C_U, "``v_k / (r_{k-1} + r_k)`` per cell.")
    r_sq = _column(layout.C_R_SQ, "``r_k^2``, the square of the outer node's radius.")
    t_r = _column(layout.C_T_R, "Radial Cauchy stress per cell.")
    t_theta = _column(layout.C_T_T, "Hoop Cauchy stress per cell.")
    m_r = _column(layout.C_M_R, "Mechanical part of ``d lR/dt``.")
    m_theta = _column(layout.C_M_T, "Mechanical part of ``d lT/dt``.")
    kinematic = _column(layout.C_KIN, "Residual of the kinematic recurrence.")
    sigma = _column(layout.C_SIGMA, "The cell's deviatoric homeostatic stress ``sigma_k``.")
    deviatoric = _column(layout.C_DEV, "The damping ``f_d`` of the deviatoric rate.")


def resorbed_size_for(necrotic_floor: float) -> float:
    """``|G|`` below which a cell counts as resorbed with the resorption floor
    ``necrotic_floor``: ``1e-6`` (the default of :class:`~spheroid.integrate.outcome.OutcomeOptions`)
    or the top of the floor's damping band (:attr:`Discretization.floor_width`), if higher."""
    log_floor = math.log(check_real("necrotic_floor", necrotic_floor, lower=0.0,
                                    lower_open=True, upper=0.5))
    return max(1e-6, math.exp(log_floor + min(Discretization.FLOOR_WIDTH, -0.5 * log_floor)))


def _smoothstep(x):
    """``3x^2 - 2x^3`` on ``[0, 1]``, 1 beyond: a C1 switch from 0 to 1."""
    x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


class Discretization:
    """The discrete spheroid on a grid for given parameters: residuals, rates and Jacobians.

    Parameters
    ----------
    grid : the cells.
    params : the physical parameters.
    load : override of ``params.load`` (used to compute the unloaded state).
    resorption_floor : override of ``params.necrotic_floor``.
    kernels : the :class:`spheroid.kernels.aot.Kernels` that evaluate the model (default: those
        of ``kernels="auto"``, looked up on first use).
    """

    LOWER, UPPER = 2, 3  # bandwidths of the equilibrium Jacobian
    #: bandwidths of the combined Jacobian in the per-cell ordering (lR, lT, q, rho)
    DAE_LOWER, DAE_UPPER = layout.LOWER, layout.UPPER
    #: largest width, in log|G|, of the band above the resorption floor in which shrinking is
    #: damped (the width itself is :attr:`floor_width`)
    FLOOR_WIDTH = math.log(100.0)

    def __init__(self, grid: Grid, params: SpheroidParameters, *, load: float | None = None,
                 resorption_floor: float | None = None, kernels=None):
        self.grid = grid
        floor = params.necrotic_floor if resorption_floor is None else resorption_floor
        self.floor = check_real("resorption_floor", floor, lower=0.0, lower_open=True,
                                upper=0.5)
        self.log_floor = math.log(self.floor)
        #: width of the damping band: ``log 100``, or half the way to ``|G| = 1`` for a high
        #: floor, so that a cell with ``|G| >= sqrt(g_floor)`` is never damped
        self.floor_width = min(self.FLOOR_WIDTH, -0.5 * self.log_floor)
        self.params = params
        self._load = params.load if load is None else check_real("load", load)
        self.n = grid.n
        self.log_volumes = np.log(grid.volumes)
        self.log_mean_nodes = grid.log_mean_nodes
        if params.core_radius > 0:
            self.sigma = params.sigma * _smoothstep(grid.centroids / params.core_radius)
        else:
            self.sigma = np.full(grid.n, params.sigma)
        #: ``(per_cell, par)``: the model as the kernels take it (:func:`~spheroid.model.layout.model_arrays`)
        self.arrays = layout.model_arrays(self)
        self._kernels = kernels

    @property
    def load(self) -> float:
        """The load ``p_ext`` (settable: the elastic solver's continuation in the load ramps
        it; the kernels' parameter vector follows)."""
        return self._load

    @load.setter
    def load(self, value: float) -> None:
        self._load = check_real("load", value)
        self.arrays[1][layout.P_LOAD] = self._load

    @property
    def kernels(self):
        """The :class:`spheroid.kernels.aot.Kernels` this discretisation evaluates with."""
        if self._kernels is None:
            from ..kernels import aot

            self._kernels = aot.kernels("auto")
        return self._kernels

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_kernels"] = None  # compiled functions do not pickle: looked up again
        return state

    def with_load(self, load: float) -> "Discretization":
        """The same discretisation under the load ``load`` (0: the unloaded state)."""
        return Discretization(self.grid, self.params, load=load, resorption_floor=self.floor,
                              kernels=self._kernels)

    @property
    def resorbed_size(self) -> float:
        """``|G|`` below which a cell counts as resorbed for this floor
        (:func:`resorbed_size_for`)."""
        return resorbed_size_for(self.floor)

    # ------------------------------------------------------------------ state
    def linearize(self, y: np.ndarray, z: np.ndarray) -> Linearization:
        """The state ``(y, z)``, its kernel evaluations computed on demand."""
        return Linearization(y, z, self)

    def combine(self, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Interleave growth ``y`` and elastic ``z`` per cell (:func:`spheroid.model.layout.combine`)."""
        return layout.combine(y, z)

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of :meth:`combine`: ``(y, z)``."""
        return layout.split(x)

    @cached_property
    def _entries(self):
        """Every entry of the band storage of ``d Phi / d x``: its band row and column, and the
        sub-orderings (growth or elastic, index) of its matrix row and column."""
        size, upper = layout.SLOTS * self.n, layout.UPPER
        rows = np.arange(layout.LOWER + upper + 1)[:, None]
        cols = np.broadcast_to(np.arange(size)[None, :], (rows.size, size))
        matrix_row = cols + rows - upper
        valid = (matrix_row >= 0) & (matrix_row < size)
        band_row = np.broadcast_to(rows, valid.shape)[valid]
        col, row = cols[valid], matrix_row[valid]
        growth, index = layout.sub_index(self.n)
        return band_row, col, growth[row], index[row], growth[col], index[col]

    def _block(self, lin: Linearization, growth_rows: bool, growth_cols: bool):
        """``(row, column, value)`` of the block of ``d Phi / d x`` with growth (else elastic)
        rows and columns, indexed in ``y`` or ``z``."""
        band_row, col, row_growth, row_index, col_growth, col_index = self._entries
        pick = (row_growth == growth_rows) & (col_growth == growth_cols)
        return row_index[pick], col_index[pick], lin.band[band_row[pick], col[pick]]

    def _dense(self, lin, growth_rows, growth_cols) -> np.ndarray:
        out = np.zeros((2 * self.n, 2 * self.n))
        r, c, v = self._block(lin, growth_rows, growth_cols)
        out[r, c] = v
        return out

    # ------------------------------------------------------------------ equilibrium
    def residual(self, lin: Linearization) -> np.ndarray:
        """Equilibrium residual in the interleaved ordering ``(E_1, K_1, E_2, K_2, ...)``."""
        return self.residual_and_scale(lin)[0]

    def residual_and_scale(self, lin: Linearization) -> tuple[np.ndarray, np.ndarray]:
        """The residual and, per equation, the size of the terms it balances.

        A force balance is a small difference of terms that can be very large near a crushed or
        stretched cell, so its round-off is relative to those terms; Newton's convergence test
        divides by this scale (1 for the kinematic rows).
        """
        phi, scale = lin.dae
        _, z_phi = layout.split(phi)
        _, z_scale = layout.split(scale)
        z_scale[1::2] = 1.0
        return z_phi, z_scale

    def jacobian_banded(self, lin: Linearization) -> np.ndarray:
        """d residual / d z in ``scipy.linalg.solve_banded`` storage, ``(l, u) = (2, 3)``."""
        r, c, v = self._block(lin, False, False)
        inside = (r - c <= self.LOWER) & (c - r <= self.UPPER)  # the rest is structurally 0
        ab = np.zeros((self.LOWER + self.UPPER + 1, 2 * self.n))
        ab[self.UPPER + r[inside] - c[inside], c[inside]] = v[inside]
        return ab

    def jacobian_dense(self, lin: Linearization) -> np.ndarray:
        """The equilibrium Jacobian as a dense matrix (for tests and small problems)."""
        return self._dense(lin, False, False)

    def residual_growth_jacobian(self, lin: Linearization) -> np.ndarray:
        """d residual / d y (dense, ``2n x 2n``): how growth moves the equilibrium equations."""
        return self._dense(lin, False, True)

    def residual_growth_entries(self, lin: Linearization):
        """``(rows, cols, values)`` of the entries of d residual / d y within the band (each
        entry once): its products cost ``O(n)`` where the dense matrix costs ``O(n^2)``."""
        return self._block(lin, False, True)

    # ------------------------------------------------------------------ growth
    def penalty(self, log_g: np.ndarray) -> np.ndarray:
        """``chi h(|G|)`` (the growth penalty of ``eq:full-sphere-gamma-R``)."""
        s = np.exp(-np.logaddexp(0.0, -log_g))
        return self.params.chi * gen.h_logistic(s, np.exp(-np.logaddexp(0.0, log_g)))

    def damping(self, lin: Linearization) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Raw rates ``(F_R, F_theta)`` (shape ``(2, n)``), the resorption damping factor per
        cell and its derivative with respect to ``log|G|`` (docs/numerics.md, "Resorbed
        cells")."""
        t = lin.table
        return (np.stack((t[:, layout.C_RAW_R], t[:, layout.C_RAW_T])), t[:, layout.C_FACTOR],
                t[:, layout.C_DFACTOR])

    def gradient_rates(self, lin: Linearization) -> np.ndarray:
        """The gradient regularisation's rates before their fade across the floor's band,
        ``(d lR/dt, d lT/dt)`` per cell (length ``2n``; zeros without it)."""
        return np.concatenate((lin.table[:, layout.C_GRAD_R], lin.table[:, layout.C_GRAD_T]))

    def rates(self, lin: Linearization) -> np.ndarray:
        """``dy/dt``: ``(d lR/dt, d lT/dt)`` per cell (``eq:full-sphere-gamma-R``, ``-Theta``),
        with the resorption damping and the gradient regularisation."""
        return layout.split(lin.dae[0])[0]

    def rate_jacobians(self, lin: Linearization) -> tuple[np.ndarray, np.ndarray]:
        """``(dF/dy at fixed z, dF/dz)``, both dense ``2n x 2n`` (the damping's switch at
        ``d log|G|/dt = 0`` is a kink, not differentiated)."""
        return self._dense(lin, True, True), self._dense(lin, True, False)

    # ------------------------------------------------------------------ combined system
    def dae_residual(self, lin: Linearization) -> tuple[np.ndarray, np.ndarray]:
        """The semi-explicit system ``M x' = Phi(x)`` in the per-cell ordering: rows
        ``(F_R, F_theta)`` are the growth rates, rows ``(E, K)`` the equilibrium equations
        (``= 0``). Returns ``Phi`` and the scale of each row (1 for the rates), new arrays."""
        phi, scale = lin.dae
        return phi.copy(), scale.copy()

    def dae_jacobian_banded(self, lin: Linearization) -> np.ndarray:
        """``d Phi / d x`` in band storage ``(l, u) = (4, 5)`` (a new array)."""
        return lin.band.copy()

    # ------------------------------------------------------------------ helpers
    def uniform_guess(self, y: np.ndarray, det_a: float = 1.0) -> np.ndarray:
        """An elastic state with ``|A| = det_a`` in every cell, radii from the cell volumes."""
        n = self.n
        log_g = y[:n] + 2.0 * y[n:]
        q = np.full(n, math.log(det_a))
        log_v = q + log_g + self.log_volumes
        # r_k^3 = 3 sum_{i<=k} v_i, accumulated in logs
        log_r3 = np.logaddexp.accumulate(LOG3 + log_v)
        z = np.empty(2 * n)
        z[0::2] = q
        z[1::2] = log_r3 / 3.0
        return z
