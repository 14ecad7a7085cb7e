"""The spheroid's elastic equilibrium: exact uniform states, Jacobians, and convergence to an
independently integrated solution."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from analysis.reduced.equilibria import sphere_equilibrium
from spheroid.model.discretization import Discretization, Grid
from spheroid.model.elastic import EquilibriumSolver
from spheroid.model.parameters import SpheroidParameters
from symbolic.errors import ParameterError


def _solve(n, params, y):
    disc = Discretization(Grid(n), params)
    return disc, EquilibriumSolver(disc).solve(y)


@pytest.mark.parametrize("n", [8, 50, 200])
@pytest.mark.parametrize("pressure, g0", [(-1.0, 1.3), (0.0, 0.4), (0.3, 2.0), (-10.0, 1.0)])
def test_uniform_growth_has_the_exact_homogeneous_solution(n, pressure, g0):
    """Uniform isotropic growth: r = a g^(1/3) R with a from eq:detA-positive-root, to round-off,
    in every cell including the first (docs/design.md, point 7)."""
    params = SpheroidParameters(sigma=0.0, load=pressure)
    y = np.full(2 * n, math.log(g0) / 3)
    disc, eq = _solve(n, params, y)
    a = sphere_equilibrium(1.0, pressure).a
    stretch = np.exp(eq.z[1::2]) / disc.grid.nodes[1:]
    np.testing.assert_allclose(stretch, a * g0 ** (1 / 3), rtol=1e-13)
    np.testing.assert_allclose(np.exp(eq.lin.q), a**3, rtol=1e-12)
    np.testing.assert_allclose(eq.lin.t_r, pressure, atol=1e-12 * (1 + abs(pressure)))
    np.testing.assert_allclose(eq.lin.t_theta, pressure, atol=1e-12 * (1 + abs(pressure)))


def test_analytic_jacobians_match_finite_differences(rng):
    n = 10
    disc = Discretization(Grid(n), SpheroidParameters(sigma=0.3, load=-0.7, kappa=2.0))
    y = 0.2 * rng.standard_normal(2 * n)
    z = disc.uniform_guess(y, 0.8) + 0.05 * rng.standard_normal(2 * n)
    lin = disc.linearize(y, z)

    def central(fun, x, j, h=1e-6):
        up, down = x.copy(), x.copy()
        up[j] += h
        down[j] -= h
        return (fun(up) - fun(down)) / (2 * h)

    checks = [
        (disc.jacobian_dense(lin), lambda zz: disc.residual(disc.linearize(y, zz)), z),
        (disc.residual_growth_jacobian(lin), lambda yy: disc.residual(disc.linearize(yy, z)), y),
        (disc.rate_jacobians(lin)[0], lambda yy: disc.rates(disc.linearize(yy, z)), y),
        (disc.rate_jacobians(lin)[1], lambda zz: disc.rates(disc.linearize(y, zz)), z),
    ]
    for analytic, fun, x in checks:
        numeric = np.column_stack([central(fun, x, j) for j in range(x.size)])
        scale = np.max(np.abs(analytic))
        np.testing.assert_allclose(analytic, numeric, atol=1e-7 * scale)


# --------------------------------------------------------------------- independent reference
def _growth_fields(R):
    """A smooth non-uniform growth field, even in R."""
    return 1.0 + 0.4 * R**2, 1.0 - 0.15 * R**2 + 0.1 * R**4


def _shooting_reference(kappa, pressure):
    """Integrate eq:full-sphere-kinematic/-stress-balance outward from the centre with the central
    stretch as shooting parameter (scipy solve_ivp + brentq, tight tolerances)."""

    def radial_stretch(t_r, a_t):
        # T_R = (a_r^2 - 1)/(a_r a_t^2) + kappa (a_r a_t^2 - 1) is increasing in a_r
        f = lambda a_r: (a_r**2 - 1) / (a_r * a_t**2) + kappa * (a_r * a_t**2 - 1) - t_r  # noqa: E731
        lo, hi = 1e-8, 1.0
        while f(hi) < 0:
            hi *= 2.0
        return brentq(f, lo, hi, xtol=1e-15, rtol=1e-15)

    def rhs(R, state):
        r, t_r = state
        g_r, g_t = _growth_fields(R)
        a_t = r / (R * g_t)
        a_r = radial_stretch(t_r, a_t)
        det = a_r * a_t**2
        dr = g_r * a_r
        return [dr, 2 * dr / r * (a_t**2 - a_r**2) / det]

    def shoot(centre_stretch):
        # near R = 0 the state is isotropic: r = c R, T_R = T(c / gamma(0))
        r0 = 1e-6
        a = centre_stretch / _growth_fields(0.0)[1]
        t0 = (a**2 - 1) / a**3 + kappa * (a**3 - 1)
        sol = solve_ivp(rhs, (r0, 1.0), [centre_stretch * r0, t0], rtol=1e-12, atol=1e-14)
        return sol.y[1, -1] - pressure, sol

    c = brentq(lambda c: shoot(c)[0], 0.3, 2.0, xtol=1e-14)
    return shoot(c)[1].y[0, -1]


def test_elastic_solve_converges_to_independent_solution_at_second_order():
    """Non-uniform growth: the boundary radius converges to the shooting solution; fitted order."""
    kappa, pressure = 1.0, -0.5
    reference = _shooting_reference(kappa, pressure)
    sizes = np.array([16, 32, 64, 128])
    errors = []
    for n in sizes:
        grid = Grid(n)
        g_r, g_t = _growth_fields(grid.centroids)
        y = np.concatenate((np.log(g_r), np.log(g_t)))
        _, eq = _solve(n, SpheroidParameters(sigma=0.0, kappa=kappa, load=pressure), y)
        errors.append(abs(math.exp(eq.z[-1]) - reference))
    order = -np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert 1.8 < order < 2.3, (errors, order)
    assert errors[-1] < 1e-4


def test_grid_rejects_too_few_cells():
    with pytest.raises(ParameterError, match="`n`"):
        Grid(7)
    with pytest.raises(ParameterError, match="`kappa`"):
        SpheroidParameters(kappa=-1.0)
    with pytest.raises(ParameterError, match="`mu`"):
        SpheroidParameters(mu=float("nan"))
