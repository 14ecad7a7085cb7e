"""The centre asymptotics of :mod:`symbolic.centre`: identities, then the solver's steady state."""

import numpy as np
import sympy as sp

from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic import centre
from symbolic.model import kappa, mu, sigma


def test_steady_condition_is_the_deviatoric_rate():
    # J (T_theta - T_R) - 3 sigma/2 = -(d log gamma_R/dt - d log gamma_theta/dt): the factor 3/2
    assert sp.simplify(centre.steady_condition() + centre.deviatoric_rate()) == 0


def test_centre_exponent_is_three_sigma():
    assert sp.simplify(centre.centre_exponent() - 3 * sigma) == 0
    assert kappa not in centre.centre_exponent().free_symbols


def test_local_exponent_below_the_limit_and_kappa_only_at_second_order():
    p = centre.local_exponent()
    branch = sp.Rational(3, 2) * sigma + centre.J**2 * sp.Symbol("c")
    series = sp.series(p.subs(centre.w, branch), centre.J, 0, 2).removeO()
    assert sp.simplify(series - 3 * sigma) == 0  # no O(J) term, kappa included
    spot = {sigma: sp.Rational(3, 20), kappa: 1}
    for j in (sp.Rational(1, 20), sp.Rational(1, 10), sp.Rational(1, 5)):
        w_root = [r for r in sp.Poly(centre.steady_hoop_relation().subs(spot).subs(centre.J, j),
                                     centre.w).nroots() if abs(sp.im(r)) < 1e-14 and sp.re(r) > 0]
        value = p.subs(spot).subs({centre.J: j, centre.w: sp.re(w_root[0])})
        assert 0 < value < sp.Rational(9, 20)


def test_radial_rate_tends_to_log_j_plus_constant():
    expected = mu - sigma / 2 + (1 - kappa) / 2
    assert sp.simplify(centre.radial_rate_limit() - expected) == 0


def test_growth_penalty_is_bounded():
    low, high = centre.penalty_bounds()
    assert low == sp.Rational(-1, 2)
    assert high == sp.Rational(5, 54)


def test_exponent_against_the_solver_centre():
    """The innermost living cells of a steady Fig. 6 run (N = 100) follow p(J, w) of the steady
    branch (the first two cells next to the resorbed core excepted), below 3 sigma."""
    params = SpheroidParameters()
    run = simulate(params, n=100, t_end=2000.0)
    assert run.outcome == "size_control"
    prof = run.profiles()
    first = int(np.argmax(prof.living))
    assert first > 0  # a resorbed core: no living centre
    det_a, radius, w = prof.det_a, prof.r, prof.alpha_theta**2
    np.testing.assert_allclose(det_a[first:] * (prof.t_theta - prof.t_r)[first:],
                               1.5 * params.sigma, atol=1e-5)
    cells = slice(first + 4, first + 13)
    measured = np.diff(np.log(det_a[cells])) / np.diff(np.log(radius[cells]))
    exponent = sp.lambdify((centre.J, centre.w, sigma, kappa), centre.local_exponent())
    predicted = exponent(det_a[cells], w[cells], params.sigma, params.kappa)
    predicted = 0.5 * (predicted[1:] + predicted[:-1])
    np.testing.assert_allclose(measured, predicted, atol=5e-3)
    assert np.all(measured < 3 * params.sigma) and np.all(measured > 0.4)
    # J T_R -> -1 towards the centre
    assert -1.0 < det_a[first + 1] * prof.t_r[first + 1] < -0.97
