"""Long-time outcomes of the spheroid: independence from the initial condition, the Fig. 6
claims, classified outcomes at the extremes of the parameters, and clear errors for bad input."""

import functools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic.errors import ParameterError

FIG6 = SpheroidParameters(mu=2.0, chi=6.5, sigma=0.15, kappa=1.0, load=-1.0)


def _final_state(run):
    p = run.profiles()
    return p.radius, p


def _assert_no_nan(run):
    for array in (run.t, run.y, run.z, run.volume_ratio):
        assert np.all(np.isfinite(array))
    payload = run.as_dict()
    for value in (payload["volume_ratio"], payload["hoop_stress_edge"],
                  payload["radial_stress_centre"], payload["necrotic_core_max_radius"],
                  *payload["unloaded"].values()):
        assert math.isfinite(value)


starts = st.one_of(
    st.builds(lambda g0: {"g0": g0}, st.floats(0.5, 2.5)),
    st.builds(lambda a, s: {"noise": a, "seed": s}, st.floats(0.01, 0.1), st.integers(0, 10**6)),
)


@functools.lru_cache(maxsize=None)
def _reference(params):
    """The steady body reached from the uniform start g0 = 1 (computed once per parameters)."""
    return simulate(params, n=16)


def _assert_same_final_body(run, reference):
    assert run.outcome == reference.outcome == "size_control"
    radius, p = _final_state(run)
    ref_radius, ref_p = _final_state(reference)
    assert radius == pytest.approx(ref_radius, rel=1e-5)
    assert p.resorbed_cells == ref_p.resorbed_cells
    living = ref_p.living
    np.testing.assert_allclose(p.det_g[living], ref_p.det_g[living], rtol=1e-4)


@settings(max_examples=6)
@given(start=starts)
def test_final_size_is_independent_of_the_initial_condition_sigma_zero(start):
    """sigma* = 0: from uniform or noisy starts in the basin, one final state. (V/V0 differs
    with V0; the final body does not.)"""
    params = SpheroidParameters(mu=2.0, chi=6.5, sigma=0.0, kappa=1.0, load=-1.0)
    _assert_same_final_body(simulate(params, n=16, **start), _reference(params))


@settings(max_examples=4)
@given(start=starts)
def test_final_size_is_independent_of_the_initial_condition_sigma_015(start):
    """sigma* = 0.15 (Fig. 6 parameters): the same steady body, resorbed core included."""
    _assert_same_final_body(simulate(FIG6, n=16, **start), _reference(FIG6))


def test_fig6_claims_at_n50():
    """Issue acceptance: size control; compressive loaded edge hoop stress; after unloading the
    hoop stress is tensile at the edge and compressive at the centre (Fig. 6D)."""
    run = simulate(FIG6, n=50, noise=0.05, seed=1)
    _assert_no_nan(run)
    assert run.outcome == "size_control"
    payload = run.as_dict()
    assert payload["hoop_stress_edge"] < 0
    assert payload["unloaded"]["hoop_stress_edge"] > 0
    assert payload["unloaded"]["hoop_stress_centre"] < 0
    # the profiles start noisy and end smooth (Fig. 6B): the noise is gone, the run ends on the
    # steady profile of the uniform start
    smooth = simulate(FIG6, n=50).profiles()
    end = run.profiles()
    assert np.max(np.abs(np.log(run.profiles(0).det_g) - np.log(1.0))) > 0.05  # noisy start
    np.testing.assert_allclose(end.det_g[end.living], smooth.det_g[end.living], rtol=1e-4)


EXTREMES = [
    ("far into collapse", dict(mu=-5.0), {"collapse"}),
    ("far into unbounded growth", dict(mu=12.0), {"unbounded"}),
    ("chi = 0", dict(chi=0.0), {"unbounded"}),
    ("kappa = 0.01", dict(kappa=0.01), {"size_control"}),
    ("kappa = 1000", dict(kappa=1000.0), {"size_control"}),
    ("small tension", dict(load=0.1), {"size_control"}),
    ("sigma = -0.5", dict(sigma=-0.5), {"size_control"}),
    ("sigma = -0.4", dict(sigma=-0.4), {"size_control"}),
]


@pytest.mark.parametrize("name, change, expected", EXTREMES, ids=[e[0] for e in EXTREMES])
def test_extremes_are_classified_without_nan(name, change, expected):
    params = SpheroidParameters(**{**FIG6.__dict__, **change})
    run = simulate(params, n=16, t_end=1e4)
    _assert_no_nan(run)
    assert run.outcome in expected, run.reason


SLOW_EXTREMES = [
    ("p_ext = -10", dict(load=-10.0)),
    ("sigma = 0.6", dict(sigma=0.6)),
    ("collapse front, mu = 0.5", dict(mu=0.5)),
]


@pytest.mark.slow
@pytest.mark.parametrize("name, change", SLOW_EXTREMES, ids=[e[0] for e in SLOW_EXTREMES])
def test_collapse_fronts_end_classified(name, change):
    """A collapse front runs from the centre; the run follows it to its end."""
    params = SpheroidParameters(**{**FIG6.__dict__, **change})
    run = simulate(params, n=25, t_end=1e4)
    _assert_no_nan(run)
    assert run.outcome in {"collapse", "size_control"}, run.reason
    assert run.profiles().resorbed_cells > 0


@pytest.mark.parametrize("kwargs, name", [
    (dict(n=7), "`n`"),
    (dict(g0=0.0), "`g0`"),
    (dict(g0=-1.0), "`g0`"),
    (dict(noise=0.1), "`seed`"),
    (dict(t_end=float("nan")), "`t_end`"),
    (dict(method="Euler"), "`method`"),
    (dict(rtol=0.0), "`rtol`"),
])
def test_bad_input_names_the_argument(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        simulate(FIG6, **kwargs)


@pytest.mark.parametrize("field, value", [("kappa", -1.0), ("kappa", 1e5), ("mu", float("nan")),
                                          ("chi", -0.1), ("sigma", float("inf"))])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ParameterError, match=f"`{field}`"):
        SpheroidParameters(**{**FIG6.__dict__, field: value})


@pytest.mark.slow
@pytest.mark.parametrize("n", [200, 400])
@pytest.mark.parametrize("mu", [2.0, 0.5], ids=["fig6", "collapse front mu = 0.5"])
def test_fine_grids_end_classified(n, mu):
    """The Fig. 6 scenario and a low-mu* case with a collapse front finish
    classified at N = 200 and 400 (measured in the full stability map: 8-39 s each)."""
    run = simulate(SpheroidParameters(**{**FIG6.__dict__, "mu": mu}), n=n, t_end=1e4)
    _assert_no_nan(run)
    assert run.outcome == "size_control", run.reason
    if mu == 0.5:  # the front from the centre resorbs most of the body and stops
        assert run.profiles().resorbed_fraction > 0.5
