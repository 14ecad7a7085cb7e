"""Dead tissue takes no part in the gradient energy of the well-posed model
(``growth_gradient > 0``): a living cell does not read a dead neighbour's ``log G``, so the
collapse line and the outcome below it do not depend on the resorption floor."""

import numpy as np
import pytest

from analysis.phase.boundary import BoundaryProblem, find_boundary
from spheroid.model.discretization import Discretization, Grid
from spheroid.model.parameters import SpheroidParameters


@pytest.mark.parametrize("kernels", ["numpy", "compiled"])
def test_a_living_cell_does_not_read_a_dead_neighbour(rng, kernels):
    """Cell 3 below the floor (fade 0): moving its ``log G`` leaves every other cell's rate
    unchanged, while a living cell 3 moves its neighbours' rates."""
    n, dead = 10, 3
    disc = Discretization(Grid(n), SpheroidParameters(sigma=0.3, growth_gradient=0.2,
                                                      necrotic_floor=1e-6))
    y = 0.2 * rng.standard_normal(2 * n)
    z = disc.uniform_guess(y, 0.9)

    def rates(y_dead_r, y_dead_t):
        yy = y.copy()
        yy[dead], yy[n + dead] = y_dead_r, y_dead_t
        if kernels == "numpy":
            return disc.rates(disc.linearize(yy, z))
        compiled = pytest.importorskip("spheroid.kernels.compiled")
        per_cell, par = compiled.model_arrays(disc)
        phi, scale = np.empty(4 * n), np.empty(4 * n)
        assert compiled.dae_residual(disc.combine(yy, z), per_cell, par, np.empty((n, 12)), phi,
                                     scale)
        return np.concatenate((phi[0::4], phi[1::4]))

    others = np.setdiff1d(np.arange(2 * n), [dead, n + dead])
    low = disc.log_floor / 3.0
    below = [rates(low - 1.0, low - 1.0), rates(low - 4.0, low - 2.0)]
    np.testing.assert_array_equal(below[0][others], below[1][others])
    alive = [rates(0.1, 0.1), rates(0.3, 0.2)]
    assert np.max(np.abs(alive[0][others] - alive[1][others])) > 1e-3


@pytest.mark.parametrize("sigma, chi", [(0.15, 6.5), (-0.4, 6.0)])
def test_collapse_line_and_the_outcome_below_do_not_depend_on_the_floor(sigma, chi):
    """The collapse line of the well-posed model at resorption floors 1e-12, 1e-9 and 1e-6
    (N = 25): the brackets agree within ``tol``, and at every floor the body collapses
    completely just below the lowest bracket and 0.1 below it, and keeps living tissue just
    above the highest."""
    tol = 2e-3
    problems = {floor: BoundaryProblem.of(chi=chi, sigma=sigma, n=25, growth_gradient=0.1,
                                       necrotic_floor=floor) for floor in (1e-12, 1e-9, 1e-6)}
    points = {floor: find_boundary(p, "collapse", tol=tol) for floor, p in problems.items()}
    assert all(p.status == "converged" for p in points.values()), points
    mids = [p.mu for p in points.values()]
    assert max(mids) - min(mids) <= tol, mids
    lowest = min(p.bracket[0] for p in points.values())
    highest = max(p.bracket[1] for p in points.values())
    for problem in problems.values():
        for mu in (lowest, lowest - 0.1):
            assert problem.simulate(mu, t_end=2000.0).outcome == "collapse"
        assert problem.simulate(highest, t_end=2000.0).outcome != "collapse"
