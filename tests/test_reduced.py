"""Region diagrams, fixed points and trajectories of the reduced scalar models."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from analysis.reduced.fixed_points import fixed_points, size_curve
from analysis.reduced.model import ReducedModel, h, log_slope, rate
from analysis.reduced.regions import REGIMES, regions
from analysis.reduced.trajectories import trajectories
from symbolic.errors import ParameterError

NONE = ReducedModel("none")
BAR = ReducedModel("bar", kappa=1.0, load=-1.0)
SPHERE = ReducedModel("sphere", kappa=1.0, load=-1.0)

models = st.sampled_from([
    NONE, BAR, SPHERE,
    ReducedModel("sphere", kappa=0.01, load=-5.0),
    ReducedModel("bar", kappa=50.0, load=2.0),
])


def test_spot_values_no_mechanics():
    d = regions(NONE, [1.0])
    assert d.mu_collapse[0] == pytest.approx(-5 / 54, rel=1e-15)
    assert d.mu_unbounded[0] == pytest.approx(0.5, rel=1e-15)
    assert h(0.0) == -0.5 and h(np.inf) == -0.5
    assert h(0.5) == pytest.approx(5 / 54, rel=1e-15)
    g = np.geomspace(1e-6, 1e6, 100001)
    assert np.max(h(g)) <= 5 / 54 + 1e-16


def test_size_control_is_empty_at_chi_zero():
    for model in (NONE, BAR, SPHERE):
        d = regions(model, [0.0])
        assert d.mu_collapse[0] == d.mu_unbounded[0] == -model.c_hat + 0.0
        for mu in np.linspace(-3, 3, 61):
            if mu + model.c_hat != 0:
                assert fixed_points(model, 0.0, mu).regime != "size_control"


@given(model=models, chi=st.lists(st.floats(0, 1e4), min_size=1, max_size=20))
def test_boundaries_are_linear_in_chi(model, chi):
    d = regions(model, chi)
    c = np.asarray(chi)
    np.testing.assert_allclose(d.mu_collapse, -5 * c / 54 - model.c_hat, rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(d.mu_unbounded, c / 2 - model.c_hat, rtol=1e-14, atol=1e-12)


def _residual_scale(model, chi, mu):
    return abs(mu + model.c_hat) + chi / 2


@given(model=models, chi=st.floats(1e-6, 1e4), mu=st.floats(-1e4, 1e4))
def test_fixed_points_solve_the_rhs(model, chi, mu):
    """Every reported fixed point solves f = 0 to 1e-10 relative; exactly one stable positive
    fixed point in size control, and it is > 1/2."""
    assume(mu + model.c_hat != 0 or chi > 0)
    result = fixed_points(model, chi, mu)
    scale = _residual_scale(model, chi, mu)
    positive = [p for p in result.points if p.g > 0]
    for point in positive:
        assert abs(rate(math.log(point.g), chi, mu + model.c_hat)) <= 1e-10 * scale
    stable = [p for p in positive if p.stable]
    if result.regime == "size_control":
        on_fold = len(positive) == 1  # exactly on the collapse line
        assert on_fold or (len(stable) == 1 and stable[0].g > 0.5)
        assert result.final_size > 0.5 - 1e-6
        assert result.collapse_threshold < 0.5 + 1e-6
        assert result.points[0].g == 0 and result.points[0].stable
    else:
        assert positive == []
        assert result.final_size == (0.0 if result.regime == "collapse" else math.inf)


@given(model=models, chi=st.floats(0.05, 50), position=st.floats(0.02, 0.98),
       start=st.floats(-6, 6))
def test_regime_agrees_with_long_integration(model, chi, position, start):
    """Inside size control, from any start above g_minus the trajectory ends at g_plus; from
    below it collapses. (position: where mu lies between the two boundaries.)"""
    d = regions(model, [chi])
    mu = float(d.mu_collapse[0] + position * (d.mu_unbounded[0] - d.mu_collapse[0]))
    fp = fixed_points(model, chi, mu)
    assert fp.regime == "size_control"
    g0 = math.exp(start)
    assume(abs(math.log(g0 / fp.collapse_threshold)) > 1e-3)
    run = trajectories(model, chi, mu, [g0], t_end=1e5).runs[0]
    if g0 > fp.collapse_threshold:
        assert run.outcome == "size_control"
        assert run.g_final == pytest.approx(fp.final_size, rel=1e-6)
    else:
        assert run.outcome == "collapse"


@given(model=models, chi=st.floats(0, 50), distance=st.floats(0.05, 20), side=st.booleans(),
       start=st.floats(-6, 6))
def test_outside_size_control_trajectories_collapse_or_grow(model, chi, distance, side, start):
    d = regions(model, [chi])
    mu = float(d.mu_unbounded[0] + distance) if side else float(d.mu_collapse[0] - distance)
    expected = "unbounded" if side else "collapse"
    assert fixed_points(model, chi, mu).regime == expected
    run = trajectories(model, chi, mu, [math.exp(start)], t_end=1e5).runs[0]
    assert run.outcome == expected


def test_independence_from_initial_conditions():
    """Fig. 4A inset: the bar at chi = 5, mu = 1.5 reaches one size from every start above g_minus."""
    fp = fixed_points(BAR, 5.0, 1.5)
    starts = np.geomspace(fp.collapse_threshold * 1.01, 1e4, 12)
    finals = [run.g_final for run in trajectories(BAR, 5.0, 1.5, starts).runs]
    np.testing.assert_allclose(finals, fp.final_size, rtol=1e-8)


def test_size_curve_matches_scalar_fixed_points():
    mu = np.linspace(-1, 1, 41)
    curve = size_curve(NONE, 1.0, mu)
    for m, regime, final in zip(mu, curve.regime, curve.final_size):
        fp = fixed_points(NONE, 1.0, float(m))
        assert REGIMES[regime] == fp.regime
        assert final == pytest.approx(fp.final_size, rel=1e-14) or final == fp.final_size


def test_extremes_are_finite_and_warning_free():
    """g from 1e-12 to 1e12, chi up to 1e4, kappa from 1e-3 to 1e4: no overflow warnings."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        g = np.geomspace(1e-300, 1e300, 2001)
        u = np.log(g)
        for chi in (0.0, 1.0, 1e4):
            assert np.all(np.isfinite(rate(u, chi, 0.3))) and np.all(np.isfinite(log_slope(u, chi)))
        assert np.all(np.isfinite(h(np.array([0.0, 1e-12, 1e12, np.inf]))))
        for kappa in (1e-3, 1.0, 1e4):
            for load in (-10.0, -1.0, 0.0, 0.3):
                model = ReducedModel("sphere", kappa=kappa, load=load)
                fp = fixed_points(model, 1e4, -model.c_hat + 1000.0)
                assert fp.regime == "size_control" and math.isfinite(fp.final_size)
        # size control very close to the unbounded line: a huge but finite final size
        fp = fixed_points(NONE, 1e4, 0.5e4 * (1 - 1e-12))
        assert fp.final_size > 1e5 and math.isfinite(fp.final_size)


def test_bad_input():
    with pytest.raises(ParameterError, match="`chi`"):
        regions(NONE, [-1.0])
    with pytest.raises(ParameterError, match="`chi`"):
        regions(NONE, [float("nan")])
    with pytest.raises(ParameterError, match="`mu`"):
        fixed_points(NONE, 1.0, float("nan"))
    with pytest.raises(ParameterError, match="`model`"):
        ReducedModel("cube")
    with pytest.raises(ParameterError, match="`g0`"):
        trajectories(NONE, 1.0, 0.0, [0.0])
    with pytest.raises(ParameterError, match="degenerate"):
        fixed_points(NONE, 0.0, 0.0)
