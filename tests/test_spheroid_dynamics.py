"""Growth dynamics of the full spheroid: the homogeneous special case against the reduced model,
and the observables of a run."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from analysis.reduced.fixed_points import fixed_points
from analysis.reduced.model import ReducedModel, rate
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate


@pytest.mark.parametrize("n", [8, 50, 200])
def test_uniform_growth_stays_uniform_and_follows_the_homogeneous_sphere(n):
    """sigma* = 0, uniform start: profiles uniform to 1e-10, and |G|(t) equals the solution of
    d log|G|/dt = 3 (mu + chi h + c_hat) (time of the tensor law, docs/design.md point 3)."""
    params = SpheroidParameters(mu=2.0, chi=6.5, sigma=0.0, kappa=1.0, load=-1.0)
    run = simulate(params, n=n, t_end=3.0, g0=0.4, rtol=1e-10, atol=1e-12)
    log_g = run.y[:, :n] + 2 * run.y[:, n:]
    assert np.max(np.ptp(log_g, axis=1)) < 1e-10
    assert np.max(np.ptp(run.y[:, :n] - run.y[:, n:], axis=1)) < 1e-10  # isotropic
    model = ReducedModel("sphere", kappa=1.0, load=-1.0)
    shifted = params.mu + model.c_hat
    reduced = solve_ivp(lambda t, u: 3 * rate(u, params.chi, shifted), (0, run.t_final),
                        [math.log(0.4)], t_eval=run.t, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(log_g[:, 0], reduced.y[0], atol=2e-8)
    final = fixed_points(model, params.chi, params.mu).final_size
    assert run.profiles().det_g[0] == pytest.approx(final, rel=1e-3)
