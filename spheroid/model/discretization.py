"""Spatial discretisation of the radially symmetric growing spheroid.

The continuous problem (``eq:full-sphere-kinematic``, ``eq:full-sphere-stress-balance``,
``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta``) is discretised on ``N`` cells
``R_{k-1} < R < R_k`` of the initial (Lagrangian) radius, ``R_0 = 0``, ``R_N = 1``.

Unknowns
--------
* growth, per cell and piecewise constant: ``lR_k = log gamma_R``, ``lT_k = log gamma_theta``
  (so ``log|G|_k = lR_k + 2 lT_k``); these are the ODE state;
* elastic state, per cell: ``q_k = log|A|_k`` and ``rho_k = log r_k`` (current radius of the
  outer node of the cell).

Kinematics
----------
The current volume of a cell (over ``4 pi``) is ``v_k = |A|_k |G|_k V0_k`` with
``V0_k = (R_k^3 - R_{k-1}^3)/3``, and the node radii follow from the *positive increments*

.. math:: r_k^3 = r_{k-1}^3 + 3 v_k, \\qquad
          \\rho_k = \\tfrac13 \\operatorname{logaddexp}(3\\rho_{k-1}, \\log 3 v_k),

so a cell's thickness is never formed as a difference of nearly equal radii: a cell that is
resorbed (``|G| -> 0``) or crushed keeps full relative precision (docs/design.md, point 6). The hoop
stretch of a cell is taken at the arithmetic-mean radius,
``alpha_theta,k = (r_{k-1}+r_k) / ((R_{k-1}+R_k) gamma_theta,k)``, and ``alpha_R = |A|/alpha_theta^2``
(``log alpha_theta = b_k``).

Equilibrium
-----------
The equations are the stationarity conditions of the discrete energy

.. math:: \\Pi = \\sum_k W_{el}(|A|_k, \\alpha_{\\theta,k}) |G|_k V0_k - p_{ext} r_N^3/3,

divided by ``r_j^2``: for every node ``j = 1..N``

.. math:: T_{R,j} - T_{R,j+1} + \\frac{2}{r_j^2}\\Big(\\frac{v_j D_j}{r_{j-1}+r_j}
          + \\frac{v_{j+1} D_{j+1}}{r_j+r_{j+1}}\\Big) = 0, \\qquad D = T_\\theta - T_R,

with ``T_{R,N+1}`` replaced by ``p_ext`` (the traction condition ``T_R = p_ext`` at ``R = 1`` is
natural). This is a conservative, second-order discretisation of
``d(r^2 T_R)/dr = 2 r T_theta``. Because ``dW/d|A| = T_R`` and ``dW/d alpha_theta = 0`` at an
isotropic state, a uniform isotropic growth field has the exact discrete solution
``r_j = lambda R_j``: the uniform state is preserved to round-off for every ``N``
(docs/design.md, point 7), including in the first cell, whose hoop stretch is ``r_1/(R_1 gamma_theta)``.
The equilibrium Jacobian is banded (2 sub-, 3 super-diagonals in the interleaved ordering
``q_1, rho_1, q_2, rho_2, ...``).

Growth
------
Per cell, ``d lR/dt = m_R(q, b) + chi h(|G|)``, ``d lT/dt = m_theta(q, b) + chi h(|G|)`` with the
mechanical rates ``m`` of :mod:`symbolic.spheroid_kernels` (generated code). The deviatoric
homeostatic stress can be switched off smoothly inside a core radius ``R_c`` (an optional
regularisation of the singular centre, docs/design.md point 5): ``sigma(R) = sigma S(R/R_c)`` with the
smoothstep ``S(x) = 3x^2 - 2x^3`` for ``x < 1``, evaluated at cell centroids.

Anisotropy in the current configuration
---------------------------------------
With ``anisotropy = "current"`` the deviatoric homeostatic stress vanishes smoothly at the centre
over a length ``ell`` of the *current* configuration (docs/numerics.md, "A well-posed anisotropy"):

.. math:: \\sigma_k = \\sigma\\, S(r_{c,k}/\\ell), \\qquad S(x) = 1 - e^{-x^2}, \\qquad
          r_{c,k} = \\Big(\\frac{r_{k-1}^3 + r_k^3}{2}\\Big)^{1/3},

``r_{c,k}`` the current radius of the cell's volume centroid. ``S`` is even and analytic, so the
homeostatic stress ``sigma S (e_r e_r - I/3)`` is a smooth tensor field at ``r = 0``, isotropic
there as symmetry requires; it differs from ``sigma`` by less than ``e^{-9}`` beyond ``3 ell``.
Since ``r`` is an elastic unknown (``rho = log r``), the growth rates now depend on ``rho``: with
``m_R = sigma_k + ...`` and ``m_theta = -sigma_k/2 + ...`` (``eq:full-sphere-gamma-R``,
``-Theta``), ``d sigma_k / d rho_j = sigma x S'(x) w_j``, ``w_k = r_k^3/(r_{k-1}^3 + r_k^3)``,
``w_{k-1} = 1 - w_k``, enters ``dF/dz`` (:meth:`Discretization.rate_jacobians`,
:meth:`Discretization.dae_jacobian_banded`). The equilibrium equations do not contain ``sigma``.

Resorbed cells
--------------
A cell crushed at the centre of a spheroid with ``sigma* != 0`` is resorbed faster and faster:
its mechanical rate contains ``+log|A|`` and ``|A|`` falls like ``|G|^2``, so
``d log|G|/dt ~ 6 log|G|`` reaches ``-inf`` in finite time. Such a cell has lost its material;
numerically it must stop. While a cell *shrinks* below ``|G| = 100 g_floor`` (default
``g_floor = 1e-9``) its rates are damped by a smooth factor ``f`` that falls from 1 to 0 at
``|G| = g_floor``. Dead tissue is inert: the damping acts on the volumetric and the deviatoric
parts of the rates separately,

.. math:: \\dot l_i = f\\, \\bar F + f_d (F_i - \\bar F), \\qquad
          \\bar F = \\tfrac13 (F_R + 2 F_\\theta),

so ``d log|G|/dt = 3 f bar F`` as before, while the anisotropy ``lR - lT`` moves at
``f_d (F_R - F_theta)``, with ``f_d`` the smoothstep of ``2x - 1``
(``x = (log|G| - log g_floor)/log 100``): it falls from 1 to 0 in the upper half of the band, and
in the lower half a dead cell shrinks isotropically with its growth tensor's shape frozen (no
drift of ``log gamma_R`` down and ``log gamma_theta`` up at the floor; both rates have the sign
of the volumetric one there). ``f_d`` depends on ``|G|`` alone, not on whether the cell
shrinks: ``f`` switches on with the sign of the volumetric rate, which is continuous across
the switch (``f bar F`` and ``bar F`` both vanish there), but a deviatoric damping switched with
it was not, and a dead cell whose volumetric rate hovered at 0 made the state slide along the
switch with steps of ``1e-10`` (measured: ``sigma* = -0.4``, ``chi = 9``, ``mu* = -0.344``,
``N = 50``, stuck at ``t = 4.0886`` until the step limit). The cell keeps at most ``1e-7``
of its initial mass, it transmits the force of its neighbours as before, and it regrows if its
volumetric rate turns positive (isotropically in the lower half of the band). :mod:`spheroid.integrate.outcome` counts cells below ``1e-6`` as
resorbed, before this damping acts.

The floor is ``params.necrotic_floor``: a high floor (``1e-3 ... 1e-1``) models necrotic tissue
that keeps a finite volume; the band is then ``[g_floor, sqrt(g_floor)]`` (:attr:`floor_width`)
and cells below its top count as resorbed (:attr:`Discretization.resorbed_size`).

Gradient regularisation of the growth law
-----------------------------------------
With ``params.growth_gradient = ell_g > 0`` the free energy whose Eshelby stress drives growth
(``eq:full-sphere-gamma-R``, ``-Theta``) gains a gradient energy of the growth tensor,
``(ell_g^2/2) |Grad log G|^2`` per initial volume (shear modulus 1; the unit of time is that of
the growth law). For ``log G = lR e_R e_R + lT (I - e_R e_R)`` in the initial configuration,
``|Grad log G|^2 = lR'^2 + 2 lT'^2 + 4 (lR - lT)^2 / R^2`` (``Grad e_R = (I - e_R e_R)/R``),
and the growth law, the gradient flow of that energy in the metric ``dlR^2 + 2 dlT^2`` of the
three principal directions, gains the tensor Laplacian

.. math:: \\dot l_R \\mathrel{+}= \\ell_g^2 \\Big(\\Delta l_R - \\frac{4 (l_R - l_T)}{R^2}\\Big),
          \\qquad
          \\dot l_T \\mathrel{+}= \\ell_g^2 \\Big(\\Delta l_T + \\frac{2 (l_R - l_T)}{R^2}\\Big),

so ``log|G|`` diffuses (``Delta log|G|``) and the anisotropy ``d = lR - lT`` obeys
``Delta d - 6 d / R^2``, which makes it vanish at the centre like ``R^2``: the centre of a
smooth growth tensor field is isotropic. Discretely this is the exact gradient of the discrete
energy ``sum_faces R_j^2 (Delta_j lR^2 + 2 Delta_j lT^2)/(2h) + sum_k 2 h d_k^2`` (``h = 1/N``;
``h`` is the cell integral of ``R^2 / R^2``), divided by ``V0_k`` (and by 2 for ``lT``): a
symmetric, dissipative, second-order finite-volume operator with no flux through ``R = 0`` and
``R = 1`` (the natural boundary condition of the gradient energy). It is added to the damped
rates of "Resorbed cells" times a fade factor of the cell's place in the floor's band alone
(:meth:`Discretization.gradient_fade`: the smoothstep of ``x``, 0 at the floor, 1 at the band's
top), whether the cell shrinks or grows, and each face conducts the fade of the cell on its
other side too: the energy lives on the living tissue, with no flux through the boundary of the
dead tissue (a living cell does not read a dead neighbour's ``log G``; the weights are taken at
the current state). A cell at the floor is inert, and the rates stay continuous where the
damping switches with the sign of a cell's volumetric rate. (A regularisation damped by that
switching factor jumped there by ``(1 - f)`` times its deviatoric share; a crushed body whose
dead cells sat at the switch took steps of 1e-8 until the step limit: sigma* = -0.4, chi = 6,
N = 200.) It couples each cell's ``lR`` (``lT``) to its neighbours' ``lR`` (``lT``), and through
the neighbours' fades to their ``log|G|``: offsets ``-5 ... 5`` in the per-cell ordering, the
DAE band ``(5, 5)``. The compiled kernels (:mod:`spheroid.kernels.compiled`)
evaluate the same terms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from symbolic import _generated as gen
from symbolic.errors import N_MAX, check_int, check_real

from .parameters import SpheroidParameters

__all__ = ["Grid", "Discretization", "Linearization", "LOG3", "anisotropy_ramp"]

LOG3 = math.log(3.0)
_LOG2 = math.log(2.0)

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


def smoothstep(x):
    """``3x^2 - 2x^3`` on ``[0, 1]``, 1 beyond: a C1 switch from 0 to 1."""
    x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def anisotropy_ramp(log_r, ell):
    """``S(r/ell) = 1 - exp(-(r/ell)^2)`` and ``d S / d log r = 2 x^2 exp(-x^2)``, ``x = r/ell``.

    Parameters
    ----------
    log_r : ``log r`` (``-inf`` allowed: ``S = 0``).
    ell : the length, ``> 0``.
    """
    x_sq = np.exp(2.0 * (np.asarray(log_r, dtype=float) - math.log(ell)))
    e = np.exp(-x_sq)
    return -np.expm1(-x_sq), 2.0 * x_sq * e


class Linearization:
    """Everything the residuals, rates and Jacobians need at one state ``(y, z)``.

    Arrays are per cell (length ``n``); names follow the module docstring. The values the
    residual needs are computed at construction; the partial derivatives (and ``theta``, ``phi``)
    only when a Jacobian asks for them, once.
    """

    def __init__(self, y: np.ndarray, z: np.ndarray, disc: "Discretization"):
        n = disc.n
        l_r, l_t = y[:n], y[n:]
        self.l_r, self.l_t = l_r, l_t
        self.q, self.rho = z[0::2], z[1::2]
        self.log_g = l_r + 2.0 * l_t
        self.rho_in = np.concatenate(([-np.inf], self.rho[:-1]))  # rho_{k-1}; r_0 = 0
        self.pair = np.logaddexp(self.rho_in, self.rho)  # log(r_{k-1} + r_k)
        self.b = self.pair - (_LOG2 + disc.log_mean_nodes) - l_t
        self.log_v = self.q + self.log_g + disc.log_volumes
        self.outer = np.logaddexp(3.0 * self.rho_in, LOG3 + self.log_v)  # log r_k^3 from v_k
        self.kinematic = self.rho - self.outer / 3.0
        self.u = np.exp(self.log_v - self.pair)  # v_k / (r_{k-1} + r_k)
        self.r_sq = np.exp(2.0 * self.rho)
        self.sigma = disc.sigma
        if disc.params.anisotropy == "current":
            # r_c^3 = (r_{k-1}^3 + r_k^3)/2; w_out = r_k^3 / (r_{k-1}^3 + r_k^3)
            cubes = np.logaddexp(3.0 * self.rho_in, 3.0 * self.rho)
            ramp, slope = anisotropy_ramp((cubes - _LOG2) / 3.0, disc.params.ell)
            self.sigma = disc.sigma * ramp
            self.dsigma_out = disc.sigma * slope * np.exp(3.0 * self.rho - cubes)
            self.dsigma_in = disc.sigma * slope * np.exp(3.0 * self.rho_in - cubes)
        else:
            self.dsigma_out = self.dsigma_in = None
        self.t_r, self.t_theta, self.m_r, self.m_theta = gen.cell_values(
            self.q, self.b, disc.params.kappa, disc.params.mu, self.sigma)
        self._kappa = disc.params.kappa

    @property
    def hoop_minus_radial(self) -> np.ndarray:
        return self.t_theta - self.t_r

    @cached_property
    def theta(self) -> np.ndarray:
        """``r_{k-1} / (r_{k-1} + r_k)``: d b_k / d rho_{k-1}."""
        return np.exp(self.rho_in - self.pair)

    @cached_property
    def phi(self) -> np.ndarray:
        """``r_{k-1}^3 / r_k^3`` as it follows from ``rho_{k-1}`` and ``v_k``."""
        return np.exp(3.0 * self.rho_in - self.outer)

    @cached_property
    def _partials(self):
        return gen.cell_partials(self.q, self.b, self._kappa)

    dtr_dq = property(lambda self: self._partials[0])
    dtr_db = property(lambda self: self._partials[1])
    dmr_dq = property(lambda self: self._partials[4])
    dmr_db = property(lambda self: self._partials[5])
    dmt_dq = property(lambda self: self._partials[6])
    dmt_db = property(lambda self: self._partials[7])

    @property
    def dd_dq(self) -> np.ndarray:
        return self._partials[2] - self._partials[0]

    @property
    def dd_db(self) -> np.ndarray:
        return self._partials[3] - self._partials[1]


def resorbed_size_for(necrotic_floor: float) -> float:
    """``|G|`` below which a cell counts as resorbed with the resorption floor
    ``necrotic_floor``: ``1e-6`` (the default of :class:`~spheroid.integrate.outcome.OutcomeOptions`) or
    the top of the floor's damping band (:attr:`Discretization.floor_width`), if higher."""
    log_floor = math.log(check_real("necrotic_floor", necrotic_floor, lower=0.0,
                                    lower_open=True, upper=0.5))
    return max(1e-6, math.exp(log_floor + min(Discretization.FLOOR_WIDTH, -0.5 * log_floor)))


class Discretization:
    """The discrete spheroid on a grid for given parameters: residuals, rates and Jacobians.

    Parameters
    ----------
    grid : the cells.
    params : the physical parameters.
    load : override of ``params.load`` (used to compute the unloaded state).
    """

    LOWER, UPPER = 2, 3  # bandwidths of the equilibrium Jacobian

    #: largest width, in log|G|, of the band above the resorption floor in which shrinking is
    #: damped (the width itself is :attr:`floor_width`)
    FLOOR_WIDTH = math.log(100.0)

    def __init__(self, grid: Grid, params: SpheroidParameters, *, load: float | None = None,
                 resorption_floor: float | None = None):
        self.grid = grid
        floor = params.necrotic_floor if resorption_floor is None else resorption_floor
        self.floor = check_real("resorption_floor", floor, lower=0.0, lower_open=True,
                                upper=0.5)
        self.log_floor = math.log(self.floor)
        #: width of the damping band: ``log 100``, or half the way to ``|G| = 1`` for a high
        #: floor, so that a cell with ``|G| >= sqrt(g_floor)`` is never damped
        self.floor_width = min(self.FLOOR_WIDTH, -0.5 * self.log_floor)
        self.params = params
        self.load = params.load if load is None else check_real("load", load)
        self.n = grid.n
        self.log_volumes = np.log(grid.volumes)
        self.log_mean_nodes = grid.log_mean_nodes
        if params.core_radius > 0:
            self.sigma = params.sigma * smoothstep(grid.centroids / params.core_radius)
        else:
            self.sigma = np.full(grid.n, params.sigma)
        self._gradient = self._gradient_operator() if params.growth_gradient > 0 else None

    @property
    def resorbed_size(self) -> float:
        """``|G|`` below which a cell counts as resorbed for this floor
        (:func:`resorbed_size_for`)."""
        return resorbed_size_for(self.floor)

    # ------------------------------------------------------------------ state
    def linearize(self, y: np.ndarray, z: np.ndarray) -> Linearization:
        """Evaluate all cell quantities at growth ``y`` and elastic state ``z`` (partial
        derivatives on demand)."""
        return Linearization(y, z, self)

    # ------------------------------------------------------------------ equilibrium
    def residual(self, lin: Linearization) -> np.ndarray:
        """Equilibrium residual in the interleaved ordering ``(E_1, K_1, E_2, K_2, ...)``."""
        return self.residual_and_scale(lin)[0]

    def residual_and_scale(self, lin: Linearization) -> tuple[np.ndarray, np.ndarray]:
        """The residual and, per equation, the size of the terms it balances.

        A force balance is a small difference of terms that can be very large near a crushed or
        stretched cell (the centre of a spheroid with ``sigma* != 0``), so its round-off is
        relative to those terms; Newton's convergence test divides by this scale.
        """
        hoop = 2.0 * lin.hoop_minus_radial * lin.u  # each cell's term, shared by its two nodes
        outer_stress = np.append(lin.t_r[1:], self.load)  # T_R of the next cell, p_ext at the edge
        force = lin.r_sq * (lin.t_r - outer_stress) + hoop
        force[:-1] += hoop[1:]
        size = lin.r_sq * (np.abs(lin.t_r) + np.abs(outer_stress)
                           + 1.0 + self.params.kappa + abs(self.load)) + np.abs(hoop)
        size[:-1] += np.abs(hoop[1:])
        out = np.empty(2 * self.n)
        out[0::2] = force
        out[1::2] = lin.kinematic
        scale = np.ones(2 * self.n)
        scale[0::2] = size
        return out, scale

    def jacobian_banded(self, lin: Linearization) -> np.ndarray:
        """d residual / d z in ``scipy.linalg.solve_banded`` storage, ``(l, u) = (2, 3)``."""
        n, u = self.n, self.UPPER
        ab = np.zeros((self.LOWER + u + 1, 2 * n))
        d, th, r_sq = lin.hoop_minus_radial, lin.theta, lin.r_sq
        cols_q = 2 * np.arange(n)
        cols_rho = cols_q + 1
        two_u = 2.0 * lin.u
        # each cell's hoop term 2 D_k u_k enters the balances of both of its nodes
        hoop_dq = two_u * (lin.dd_dq + d)
        hoop_drho_in = two_u * (lin.dd_db - d) * th
        hoop_drho_out = two_u * (lin.dd_db - d) * (1.0 - th)
        # row 2k (node k): its own cell k (radial stress with sign +) and cell k+1 (sign -)
        outer_stress = np.append(lin.t_r[1:], self.load)
        ab[u, cols_q] += r_sq * lin.dtr_dq + hoop_dq
        ab[u - 1, cols_rho] += (2.0 * r_sq * (lin.t_r - outer_stress)
                                + r_sq * lin.dtr_db * (1.0 - th) + hoop_drho_out)
        ab[u + 1, cols_rho[:-1]] += (r_sq * lin.dtr_db * th + hoop_drho_in)[1:]
        r_in = r_sq[:-1]  # node k-1 for cells k = 2..n
        ab[u - 2, cols_q[1:]] += -r_in * lin.dtr_dq[1:] + hoop_dq[1:]
        ab[u - 1, cols_rho[:-1]] += -r_in * lin.dtr_db[1:] * th[1:] + hoop_drho_in[1:]
        ab[u - 3, cols_rho[1:]] += -r_in * lin.dtr_db[1:] * (1.0 - th[1:]) + hoop_drho_out[1:]
        # kinematic recurrence (row 2k+1)
        ab[u, cols_rho] = 1.0
        ab[u + 1, cols_q] = -(1.0 - lin.phi) / 3.0
        ab[u + 2, cols_rho[:-1]] = -lin.phi[1:]
        return ab

    def jacobian_dense(self, lin: Linearization) -> np.ndarray:
        """The equilibrium Jacobian as a dense matrix (for tests and small problems)."""
        ab = self.jacobian_banded(lin)
        size, u = ab.shape[1], self.UPPER
        dense = np.zeros((size, size))
        for row_in_ab in range(ab.shape[0]):
            offset = u - row_in_ab  # column - row
            for col in range(max(0, offset), min(size, size + offset)):
                dense[col - offset, col] = ab[row_in_ab, col]
        return dense

    def residual_growth_jacobian(self, lin: Linearization) -> np.ndarray:
        """d residual / d y (dense, ``2n x 2n``): how growth moves the equilibrium equations."""
        out = np.zeros((2 * self.n, 2 * self.n))
        rows, cols, values = self.residual_growth_entries(lin)
        out[rows, cols] = values  # one term per entry
        return out

    def residual_growth_entries(self, lin: Linearization):
        """``(rows, cols, values)`` of the nonzero entries of d residual / d y (six per cell, each
        entry once): its products cost ``O(n)`` where the dense matrix costs ``O(n^2)``."""
        n = self.n
        d, r_sq = lin.hoop_minus_radial, lin.r_sq
        k = np.arange(n)
        rows_force, rows_kin = 2 * k, 2 * k + 1
        # d/d b_k and d/d log v_k of cell k's terms; b_k = ... - lT_k, log v_k = ... + lR_k + 2 lT_k
        hoop_db = 2.0 * lin.u * lin.dd_db
        hoop_dv = 2.0 * lin.u * d
        own_db = r_sq * lin.dtr_db + hoop_db  # in the balance of node k
        inner_db = -r_sq[:-1] * lin.dtr_db[1:] + hoop_db[1:]  # cell k in node k-1's balance
        dkin = -(1.0 - lin.phi) / 3.0
        rows = np.concatenate((rows_force, rows_force, rows_force[:-1], rows_force[:-1],
                               rows_kin, rows_kin))
        cols = np.concatenate((k, n + k, k[1:], n + k[1:], k, n + k))
        values = np.concatenate((hoop_dv, -own_db + 2.0 * hoop_dv, hoop_dv[1:],
                                 -inner_db + 2.0 * hoop_dv[1:], dkin, 2.0 * dkin))
        return rows, cols, values

    # ------------------------------------------------------------------ gradient regularisation
    def _gradient_operator(self):
        """Coefficients of the tensor Laplacian (module docstring, "Gradient regularisation of
        the growth law"), times ``ell_g^2``: ``(face, centre)`` with ``face[j] = ell_g^2
        R_j^2 / (h V0_k)`` of the face between cells ``k = j-1`` and ``j`` (0-based; per cell
        ``(inner, outer)``, shape ``(2, n)``, 0 at ``R = 0`` and ``R = 1``) and ``centre =
        ell_g^2 h / V0_k``."""
        n, h = self.n, 1.0 / self.n
        d_coef = self.params.growth_gradient ** 2
        nodes, volumes = self.grid.nodes, self.grid.volumes
        area = nodes[1:-1] ** 2 / h  # interior faces j = 1..n-1
        face = np.zeros((2, n))
        face[0, 1:] = area  # inner face of cells 1..n-1
        face[1, :-1] = area  # outer face of cells 0..n-2
        face *= d_coef / volumes
        return face, d_coef * h / volumes

    def gradient_rates(self, lin: Linearization, live: np.ndarray | None = None) -> np.ndarray:
        """The regularisation's share of ``dy/dt`` before the cell's own fade (``(d lR/dt,
        d lT/dt)`` per cell, length ``2n``; zeros without it). ``live`` is the fade of every
        cell (:meth:`gradient_fade`; all ones if ``None``): a face between cells ``j`` and ``k``
        conducts ``live_j live_k`` of its coefficient, so a living cell does not read a dead
        neighbour's ``log G`` (no flux into dead tissue, "Gradient regularisation" above)."""
        if self._gradient is None:
            return np.zeros(2 * self.n)
        inner, outer, centre = self._live_faces(live)

        def lap(f):
            out = np.zeros_like(f)
            out[1:] += inner[1:] * (f[:-1] - f[1:])
            out[:-1] += outer[:-1] * (f[1:] - f[:-1])
            return out

        d = lin.l_r - lin.l_t
        return np.concatenate((lap(lin.l_r) - 4.0 * centre * d, lap(lin.l_t) + 2.0 * centre * d))

    def _live_faces(self, live: np.ndarray | None):
        """The face coefficients ``(inner, outer)`` of every cell times the fade of the cell on
        the other side of the face, and ``centre``."""
        (inner, outer), centre = self._gradient
        if live is None:
            return inner, outer, centre
        inner, outer = inner.copy(), outer.copy()
        inner[1:] *= live[:-1]
        outer[:-1] *= live[1:]
        return inner, outer, centre

    def _gradient_entries(self):
        """``(row, col, value)`` of ``d gradient_rates / d y`` in the ``y`` ordering
        ``(lR_1..lR_n, lT_1..lT_n)`` (constant: the operator is linear)."""
        (inner, outer), centre = self._gradient
        n = self.n
        k = np.arange(n)
        rows, cols, vals = [], [], []
        for block, own in ((0, -4.0), (1, -2.0)):  # lR: -4 d, lT: +2 d = -2 (lT - lR)
            base = block * n
            rows += [base + k, base + k[1:], base + k[:-1], base + k]
            cols += [base + k, base + k[:-1], base + k[1:], (1 - block) * n + k]
            vals += [-(inner + outer) + own * centre, inner[1:], outer[:-1], -own * centre]
        return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)

    def _damped_gradient_entries(self, lin: Linearization):
        """``(row, col, value)`` of ``d (f_k g_k)/d y``, ``g`` the regularisation's rates with
        the living faces (:meth:`gradient_rates`) and ``f_k`` the fade of the row's cell
        (:meth:`gradient_fade`): the linear operator with its faces weighted, the derivative of
        the row's own fade, and that of the neighbour's fade on the face between them."""
        fade, dfade = self.gradient_fade(lin.log_g)
        inner, outer, centre = self._live_faces(fade)
        n = self.n
        k = np.arange(n)
        grad = self.gradient_rates(lin, fade)
        rows, cols, vals = [], [], []
        for block, own in ((0, -4.0), (1, -2.0)):  # lR: -4 d, lT: +2 d = -2 (lT - lR)
            base = block * n
            field = lin.l_r if block == 0 else lin.l_t
            rows += [base + k, base + k[1:], base + k[:-1], base + k]
            cols += [base + k, base + k[:-1], base + k[1:], (1 - block) * n + k]
            vals += [fade * (-(inner + outer) + own * centre), (fade * inner)[1:],
                     (fade * outer)[:-1], -own * centre * fade]
            # the fades: the row's own cell, then the inner and the outer neighbour
            own_slope = dfade * grad[base + k]
            in_slope = (fade[1:] * self._gradient[0][0, 1:] * dfade[:-1]
                        * (field[:-1] - field[1:]))
            out_slope = (fade[:-1] * self._gradient[0][1, :-1] * dfade[1:]
                         * (field[1:] - field[:-1]))
            for weight in (1.0, 2.0):  # log|G| = lR + 2 lT
                shift = 0 if weight == 1.0 else n
                rows += [base + k, base + k[1:], base + k[:-1]]
                cols += [shift + k, shift + k[:-1], shift + k[1:]]
                vals += [weight * own_slope, weight * in_slope, weight * out_slope]
        return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)

    def gradient_fade(self, log_g: np.ndarray):
        """The factor on the regularisation's rates of a cell and its derivative with respect to
        ``log|G|``: the smoothstep of the cell's place in the floor's band (0 at the floor, 1 at
        the band's top and above), whether the cell shrinks or grows."""
        x = np.clip((log_g - self.log_floor) / self.floor_width, 0.0, 1.0)
        fade = x * x * (3.0 - 2.0 * x)
        dfade = np.where((x > 0.0) & (x < 1.0), 6.0 * x * (1.0 - x), 0.0) / self.floor_width
        return fade, dfade

    def gradient_jacobian(self) -> np.ndarray:
        """``d gradient_rates / d y``, dense ``2n x 2n`` (zeros without the regularisation)."""
        out = np.zeros((2 * self.n, 2 * self.n))
        if self._gradient is not None:
            r, c, v = self._gradient_entries()
            np.add.at(out, (r, c), v)
        return out

    # ------------------------------------------------------------------ growth
    def growth_penalty(self, log_g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``chi h(|G|)`` and its derivative with respect to ``log|G|``."""
        s, sc = self._logistic(log_g)
        chi = self.params.chi
        return chi * gen.h_logistic(s, sc), chi * gen.log_slope_logistic(s, sc)

    @staticmethod
    def _logistic(log_g):
        return np.exp(-np.logaddexp(0.0, -log_g)), np.exp(-np.logaddexp(0.0, log_g))

    def penalty(self, log_g: np.ndarray) -> np.ndarray:
        """``chi h(|G|)`` alone (the residual does not need its derivative)."""
        return self.params.chi * gen.h_logistic(*self._logistic(log_g))

    def _floor(self, log_g: np.ndarray, raw_r: np.ndarray, raw_t: np.ndarray):
        """Cells whose shrinking is damped (shrinking within ``FLOOR_WIDTH`` of the resorption
        floor), their damping factor and its derivative with respect to ``log|G|``."""
        x = (log_g - self.log_floor) / self.floor_width
        active = np.flatnonzero((x < 1.0) & (raw_r + 2.0 * raw_t < 0))
        xa = np.clip(x[active], 0.0, 1.0)
        factor = xa * xa * (3.0 - 2.0 * xa)
        dfactor = np.where((xa > 0.0) & (xa < 1.0), 6.0 * xa * (1.0 - xa), 0.0) / self.floor_width
        return active, factor, dfactor

    def damping(self, lin: Linearization) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Raw rates ``(F_R, F_theta)`` (shape ``(2, n)``), the resorption damping factor per
        cell and its derivative with respect to ``log|G|`` (see "Resorbed cells" above)."""
        penalty = self.penalty(lin.log_g)
        raw = np.stack((lin.m_r + penalty, lin.m_theta + penalty))
        factor, dfactor = np.ones(self.n), np.zeros(self.n)
        active, f, df = self._floor(lin.log_g, raw[0], raw[1])
        factor[active], dfactor[active] = f, df
        return raw, factor, dfactor

    def deviatoric_factor(self, log_g: np.ndarray, factor: np.ndarray):
        """The damping ``f_d`` of the deviatoric rate and its derivative with respect to
        ``log|G|``: the smoothstep of ``2x - 1``, 0 in the lower half of the band, 1 above it,
        whether the cell shrinks or not (``factor`` is not used: a switch with the sign of the
        volumetric rate made the rates discontinuous, see "Resorbed cells" above)."""
        x = 2.0 * (log_g - self.log_floor) / self.floor_width - 1.0
        xa = np.clip(x, 0.0, 1.0)
        dev = xa * xa * (3.0 - 2.0 * xa)
        ddev = np.where((xa > 0.0) & (xa < 1.0), 12.0 * xa * (1.0 - xa), 0.0)
        return dev, ddev / self.floor_width

    def mixing(self, lin: Linearization, raw: np.ndarray, factor: np.ndarray,
               dfactor: np.ndarray):
        """The damped rates as ``P raw`` per cell (see "Resorbed cells" above): ``P`` (shape
        ``(2, 2, n)``, the identity for an undamped cell) and ``G_i = sum_j dP_ij/dlog|G| raw_j``
        (shape ``(2, n)``)."""
        dev, ddev = self.deviatoric_factor(lin.log_g, factor)
        a, c = dev, (factor - dev) / 3.0
        da, dc = ddev, (dfactor - ddev) / 3.0
        mix = np.array([[a + c, 2.0 * c], [c, a + 2.0 * c]])
        dmix = np.array([[da + dc, 2.0 * dc], [dc, da + 2.0 * dc]])
        return mix, np.einsum("ijn,jn->in", dmix, raw)

    def rates(self, lin: Linearization) -> np.ndarray:
        """``dy/dt``: ``(d lR/dt, d lT/dt)`` per cell (``eq:full-sphere-gamma-R``, ``-Theta``),
        with the resorption damping of resorbed, shrinking cells."""
        penalty = self.penalty(lin.log_g)
        out = np.concatenate((lin.m_r + penalty, lin.m_theta + penalty))
        in_band = np.min(lin.log_g) < self.log_floor + self.floor_width
        grad = None
        if self._gradient is not None:
            fade = self.gradient_fade(lin.log_g)[0] if in_band else None
            grad = self.gradient_rates(lin, fade)
        if in_band:  # damping may act
            n = self.n
            active, f, _ = self._floor(lin.log_g, out[:n], out[n:])
            band = np.flatnonzero(lin.log_g < self.log_floor + self.floor_width)
            factor = np.ones(n)
            factor[active] = f
            raw_r, raw_t = out[band], out[n + band]
            mean = (raw_r + 2.0 * raw_t) / 3.0
            dev, _ = self.deviatoric_factor(lin.log_g[band], factor[band])
            out[band] = factor[band] * mean + dev * (raw_r - mean)
            out[n + band] = factor[band] * mean + dev * (raw_t - mean)
            if grad is not None:  # faded out across the band, whatever the sign
                grad[:n] *= fade
                grad[n:] *= fade
        if grad is not None:
            out += grad
        return out

    def rate_jacobians(self, lin: Linearization) -> tuple[np.ndarray, np.ndarray]:
        """``(dF/dy at fixed z, dF/dz)``, both dense ``2n x 2n`` (damping included; its switch
        at ``d log|G|/dt = 0`` is a kink, not differentiated)."""
        n = self.n
        _, dpen = self.growth_penalty(lin.log_g)
        mix, slope, dq, db = self._damped_partials(lin)
        k = np.arange(n)
        th = lin.theta
        f_y = np.zeros((2 * n, 2 * n))
        f_z = np.zeros((2 * n, 2 * n))
        for block in range(2):
            rows = block * n + k
            weight = mix[block, 0] + mix[block, 1]
            f_y[rows, k] = weight * dpen + slope[block]
            f_y[rows, n + k] = weight * 2.0 * dpen - db[block] + 2.0 * slope[block]
            f_z[rows, 2 * k] = dq[block]
            f_z[rows, 2 * k + 1] = db[block] * (1.0 - th)
            f_z[rows[1:], 2 * k[1:] - 1] = (db[block] * th)[1:]
            if lin.dsigma_out is not None:  # sigma_k(rho_{k-1}, rho_k): d rate / d sigma
                dm_ds = mix[block, 0] - 0.5 * mix[block, 1]
                f_z[rows, 2 * k + 1] += dm_ds * lin.dsigma_out
                f_z[rows[1:], 2 * k[1:] - 1] += (dm_ds * lin.dsigma_in)[1:]
        if self._gradient is not None:
            r, c, v = self._damped_gradient_entries(lin)
            np.add.at(f_y, (r, c), v)
        return f_y, f_z

    def _damped_partials(self, lin: Linearization):
        """``P``, ``G`` of :meth:`mixing` and the damped partials ``sum_j P_ij dm_j/dq``,
        ``sum_j P_ij dm_j/db`` (each shape ``(2, n)``)."""
        raw, factor, dfactor = self.damping(lin)
        mix, slope = self.mixing(lin, raw, factor, dfactor)
        dm_dq = np.stack((lin.dmr_dq, lin.dmt_dq))
        dm_db = np.stack((lin.dmr_db, lin.dmt_db))
        return (mix, slope, np.einsum("ijn,jn->in", mix, dm_dq),
                np.einsum("ijn,jn->in", mix, dm_db))

    # ------------------------------------------------------------------ combined system
    #: bandwidths of the combined Jacobian in the per-cell ordering (lR, lT, q, rho)
    DAE_LOWER, DAE_UPPER = 5, 5

    def combine(self, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Interleave growth ``y`` and elastic ``z`` per cell: ``(lR_k, lT_k, q_k, rho_k)``."""
        n = self.n
        x = np.empty(4 * n)
        x[0::4], x[1::4] = y[:n], y[n:]
        x[2::4], x[3::4] = z[0::2], z[1::2]
        return x

    def split(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of :meth:`combine`: ``(y, z)``."""
        y = np.concatenate((x[0::4], x[1::4]))
        z = np.empty(2 * self.n)
        z[0::2], z[1::2] = x[2::4], x[3::4]
        return y, z

    def dae_residual(self, lin: Linearization) -> tuple[np.ndarray, np.ndarray]:
        """The semi-explicit system ``M x' = Phi(x)`` in the per-cell ordering: rows
        ``(F_R, F_theta)`` are the growth rates, rows ``(E, K)`` the equilibrium equations
        (``= 0``). Returns ``Phi`` and the scale of each row (1 for the rates)."""
        n = self.n
        res, scale = self.residual_and_scale(lin)
        rates = self.rates(lin)
        phi = np.empty(4 * n)
        phi[0::4], phi[1::4] = rates[:n], rates[n:]
        phi[2::4], phi[3::4] = res[0::2], res[1::2]
        sc = np.ones(4 * n)
        sc[2::4] = scale[0::2]
        return phi, sc

    def dae_jacobian_banded(self, lin: Linearization) -> np.ndarray:
        """``d Phi / d x`` in band storage ``(l, u) = (5, 5)``, from the cell partials."""
        n = self.n
        k = np.arange(n)
        d, th, r_sq = lin.hoop_minus_radial, lin.theta, lin.r_sq
        mix, slope, damped_dq, damped_db = self._damped_partials(lin)
        _, dpen = self.growth_penalty(lin.log_g)
        rows, cols, vals = [], [], []

        def add(r, c, v):
            rows.append(r)
            cols.append(c)
            vals.append(v)

        lr, lt, q, rho = 4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 3
        # growth rates of cell k
        for block in range(2):
            row = 4 * k + block
            weight = mix[block, 0] + mix[block, 1]
            dm_dq, dm_db = damped_dq[block], damped_db[block]
            add(row, lr, weight * dpen + slope[block])
            add(row, lt, weight * 2.0 * dpen - dm_db + 2.0 * slope[block])
            add(row, q, dm_dq)
            add(row, rho, dm_db * (1.0 - th))
            add(row[1:], rho[:-1], (dm_db * th)[1:])
            if lin.dsigma_out is not None:  # sigma_k(rho_{k-1}, rho_k): d rate / d sigma
                dm_ds = mix[block, 0] - 0.5 * mix[block, 1]
                add(row, rho, dm_ds * lin.dsigma_out)
                add(row[1:], rho[:-1], (dm_ds * lin.dsigma_in)[1:])
        # force balance of node k (row 4k+2): own cell k and outer cell k+1
        two_u = 2.0 * lin.u
        hoop_dq = two_u * (lin.dd_dq + d)
        hoop_in = two_u * (lin.dd_db - d) * th
        hoop_out = two_u * (lin.dd_db - d) * (1.0 - th)
        hoop_db = two_u * lin.dd_db
        hoop_dv = two_u * d
        outer_stress = np.append(lin.t_r[1:], self.load)
        row = 4 * k + 2
        add(row, q, r_sq * lin.dtr_dq + hoop_dq)
        add(row, rho, 2.0 * r_sq * (lin.t_r - outer_stress)
            + r_sq * lin.dtr_db * (1.0 - th) + hoop_out)
        add(row[1:], rho[:-1], (r_sq * lin.dtr_db * th + hoop_in)[1:])
        own_db = r_sq * lin.dtr_db + hoop_db
        add(row, lr, hoop_dv)
        add(row, lt, -own_db + 2.0 * hoop_dv)
        r_in = r_sq[:-1]
        inner_row = row[:-1]  # node k-1 = cell k's inner node, for cells k = 1..n-1
        add(inner_row, rho[:-1], -r_in * lin.dtr_db[1:] * th[1:] + hoop_in[1:])
        add(inner_row, q[1:], -r_in * lin.dtr_dq[1:] + hoop_dq[1:])
        add(inner_row, rho[1:], -r_in * lin.dtr_db[1:] * (1.0 - th[1:]) + hoop_out[1:])
        inner_db = -r_in * lin.dtr_db[1:] + hoop_db[1:]
        add(inner_row, lr[1:], hoop_dv[1:])
        add(inner_row, lt[1:], -inner_db + 2.0 * hoop_dv[1:])
        # kinematic recurrence of cell k (row 4k+3)
        row = 4 * k + 3
        dkin = -(1.0 - lin.phi) / 3.0
        add(row, rho, np.ones(n))
        add(row, q, dkin)
        add(row[1:], rho[:-1], -lin.phi[1:])
        add(row, lr, dkin)
        add(row, lt, 2.0 * dkin)
        if self._gradient is not None:  # y index block*n + k -> per-cell index 4k + block
            gr, gc, gv = self._damped_gradient_entries(lin)
            add(4 * (gr % n) + gr // n, 4 * (gc % n) + gc // n, gv)
        r = np.concatenate(rows)
        c = np.concatenate(cols)
        v = np.concatenate(vals)
        ab = np.zeros((self.DAE_LOWER + self.DAE_UPPER + 1, 4 * n))
        np.add.at(ab, (self.DAE_UPPER + r - c, c), v)
        return ab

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
