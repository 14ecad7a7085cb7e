"""The anisotropy of the current configuration (``anisotropy = "current"``): the ramp, the
parameters, the Jacobian terms it adds (against finite differences), and its limits."""

import numpy as np
import pytest
from jacobian_checks import assert_jacobians_match_central_differences

from spheroid.model.discretization import Discretization, Grid, anisotropy_ramp
from spheroid.model.parameters import ELL_DEFAULT, SpheroidParameters
from symbolic.errors import ParameterError


def _state(disc, rng):
    n = disc.n
    y = 0.2 * rng.standard_normal(2 * n)
    z = disc.uniform_guess(y, 0.8) + 0.05 * rng.standard_normal(2 * n)
    return y, z


def test_ramp_is_even_smooth_and_tends_to_one():
    log_r = np.log(np.array([1e-6, 0.05, 0.1, 0.3, 1.0]))
    s, slope = anisotropy_ramp(log_r, 0.1)
    x = np.exp(log_r) / 0.1
    np.testing.assert_allclose(s, -np.expm1(-x**2), rtol=1e-14)
    assert s[0] == pytest.approx(1e-10, rel=1e-6)  # ~ (r/ell)^2 at the centre
    assert 1 - s[-1] < 1e-40
    h = 1e-6
    numeric = (anisotropy_ramp(log_r + h, 0.1)[0] - anisotropy_ramp(log_r - h, 0.1)[0]) / (2 * h)
    np.testing.assert_allclose(slope, numeric, rtol=1e-6, atol=1e-14)
    assert anisotropy_ramp(-np.inf, 0.1) == (0.0, 0.0)


def test_parameters_are_validated():
    assert SpheroidParameters().anisotropy == "paper" and SpheroidParameters().ell is None
    assert SpheroidParameters(anisotropy="current").ell == ELL_DEFAULT
    assert SpheroidParameters(anisotropy="current", ell=0.05).ell == 0.05
    with pytest.raises(ParameterError, match="`anisotropy`"):
        SpheroidParameters(anisotropy="material")
    with pytest.raises(ParameterError, match="`ell`"):
        SpheroidParameters(ell=0.1)  # the paper's model has no length
    for bad in (0.0, -0.1, float("nan"), "0.1"):
        with pytest.raises(ParameterError, match="`ell`"):
            SpheroidParameters(anisotropy="current", ell=bad)


@pytest.mark.parametrize("core_radius", [0.0, 0.3])
def test_rate_jacobians_match_finite_differences(rng, core_radius):
    """The rates depend on rho through sigma(r_c): dF/dz and the banded d Phi/d x."""
    n = 10
    params = SpheroidParameters(sigma=0.4, load=-0.7, kappa=2.0, anisotropy="current", ell=0.3,
                                core_radius=core_radius)
    disc = Discretization(Grid(n), params)
    y, z = _state(disc, rng)
    lin = disc.linearize(y, z)
    assert np.ptp(lin.sigma) > 0.1  # the ramp acts on this grid
    assert_jacobians_match_central_differences(disc, y, z)


def test_large_ell_is_isotropic_and_small_ell_is_the_paper_model(rng):
    """``ell -> inf``: sigma -> 0 everywhere; ``ell -> 0``: the paper's uniform sigma."""
    n = 12
    grid = Grid(n)
    paper = Discretization(grid, SpheroidParameters(sigma=0.3))
    iso = Discretization(grid, SpheroidParameters(sigma=0.0))
    y, z = _state(paper, rng)
    big = Discretization(grid, SpheroidParameters(sigma=0.3, anisotropy="current", ell=1e6))
    small = Discretization(grid, SpheroidParameters(sigma=0.3, anisotropy="current", ell=1e-6))
    np.testing.assert_allclose(big.rates(big.linearize(y, z)), iso.rates(iso.linearize(y, z)),
                               atol=1e-12)
    np.testing.assert_allclose(small.rates(small.linearize(y, z)),
                               paper.rates(paper.linearize(y, z)), atol=1e-12)
