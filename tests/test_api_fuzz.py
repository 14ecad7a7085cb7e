"""Property: whatever values the public Python API gets, it returns a valid result (finite numbers
where numbers are promised, never NaN) or raises :class:`~symbolic.errors.ParameterError` whose
message names one of the call's arguments in backticks: never another exception type, never a
warning, within seconds.

Every argument is drawn either from its valid range or from a pool of wild values of every type:
floats with NaN, infinities, huge and negative magnitudes, integers far beyond the float range,
strings, None, booleans, lists, arrays of the wrong shape, complex numbers and foreign objects.
Runs that would start legitimately long work are bounded: :func:`simulate` gets at most
``N = 16`` cells and ``t_end <= 0.05``; :func:`boundary_sweep` runs on a stand-in for
:func:`~analysis.runtime.parallel.parallel_map` (its validation is what is tested, not its
bisection). The default run is a few seconds; ``pytest -m slow`` tries many more examples.
"""

import math
import time
import warnings
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.phase import stability_map as smap
from analysis.phase import sweep as sweep_module
from analysis.phase.boundary import BoundaryProblem
from analysis.phase.sweep import boundary_sweep
from analysis.reduced.fixed_points import fixed_points
from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import REGIMES, regions
from analysis.reduced.trajectories import trajectories
from analysis.runtime.cache import ResultCache
from spheroid.model.discretization import Grid
from spheroid.integrate.outcome import OUTCOMES, OutcomeOptions
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic.errors import ParameterError

#: every timed call runs on compiled kernels, not on their first compilation
pytestmark = pytest.mark.usefixtures("compiled_kernels")

#: wall-clock bound of one call (seconds); the calls are small, this catches a hang
CALL_SECONDS = 10.0
#: examples of the default run, per target, and of the slow run
FAST = 25
SLOW = 1000


class _Foreign:
    """An object of no numeric kind (its repr is short and stable)."""

    def __repr__(self):
        return "<foreign>"


def _wild():
    """Values of every type, most of them wrong for any argument."""
    return st.one_of(
        st.floats(),  # NaN, +-inf, huge, tiny, negative
        st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, -0.0, 0.0, -1.0,
                         0.5, 1.0, 2.0, 1e6, 1e7]),
        st.integers(-10**30, 10**30),
        st.sampled_from([10**400, -10**400, 2**63, -1, 0, 1, 7, 8, 3]),
        st.text(max_size=4),
        st.sampled_from(["", "a", "nan", "1", "sphere", "BDF-DAE", "default"]),
        st.none(),
        st.booleans(),
        st.lists(st.floats(), max_size=3),
        st.sampled_from([np.zeros(0), np.zeros((2, 2)), np.full(3, np.nan), np.ones((1, 1, 1)),
                         np.array(["a"]), np.float64(1.5), np.int64(9), np.float32(np.inf)]),
        st.sampled_from([1 + 1j, b"x", {}, (), _Foreign(), object]),
    )


def _or_wild(valid):
    """Mostly valid values (so that the later arguments are reached), sometimes wild ones."""
    return st.one_of(valid, valid, _wild())


def _finite_float(lo, hi):
    return st.floats(min_value=lo, max_value=hi, allow_nan=False, allow_infinity=False)


def _call(fn, kwargs, names=()):
    """``fn(**kwargs)`` under the property: returns the result, or None after a refusal."""
    names = set(kwargs) | set(names)
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            result = fn(**kwargs)
        except ParameterError as exc:
            message = str(exc)
            assert any(f"`{name}`" in message for name in names), (
                f"the message names none of {sorted(names)}: {message}")
            assert "\n" not in message, message
            result = None
    seconds = time.perf_counter() - start
    assert seconds < CALL_SECONDS, f"{fn.__name__} took {seconds:.1f} s"
    return result


def _assert_finite(*values):
    for value in values:
        array = np.asarray(value, dtype=float)
        assert np.all(np.isfinite(array)), value


def _assert_no_nan(*values):
    for value in values:
        assert not np.any(np.isnan(np.asarray(value, dtype=float))), value


# ----------------------------------------------------------------------------- spheroid
PHYSICAL = {"mu": _finite_float(-3.0, 3.0), "chi": _finite_float(0.0, 10.0),
            "sigma": _finite_float(-0.5, 0.6), "kappa": _finite_float(0.1, 10.0),
            "load": _finite_float(-2.0, 0.2), "core_radius": _finite_float(0.0, 0.5),
            "necrotic_floor": _finite_float(1e-9, 0.1),
            "anisotropy": st.sampled_from(["paper", "current"]),
            "ell": st.one_of(st.none(), _finite_float(0.05, 2.0))}


def _physical(draw):
    return {name: draw(_or_wild(strategy)) for name, strategy in PHYSICAL.items()
            if draw(st.booleans())}


@st.composite
def parameter_kwargs(draw):
    return _physical(draw)


def _fuzz(examples):
    return settings(max_examples=examples, deadline=None)


def _spheroid_parameters(kwargs):
    params = _call(SpheroidParameters, kwargs)
    if params is not None:
        for name in set(PHYSICAL) - {"anisotropy", "ell"}:
            value = getattr(params, name)
            assert type(value) is float and math.isfinite(value), (name, value)
    return params


@pytest.mark.parametrize("examples", [pytest.param(FAST, id="fast"),
                                      pytest.param(SLOW, id="slow", marks=pytest.mark.slow)])
def test_spheroid_parameters_and_grid(examples):
    @_fuzz(examples * 4)
    @given(parameter_kwargs(), _or_wild(st.integers(8, 64)))
    def prop(kwargs, n):
        _spheroid_parameters(kwargs)
        grid = _call(Grid, {"n": n})
        if grid is not None:
            assert type(grid.n) is int and grid.nodes.shape == (grid.n + 1,)
            _assert_finite(grid.nodes, grid.centroids, grid.volumes)

    prop()


OUTCOME_FIELDS = {"collapse_volume": _finite_float(0.0, 1.0),
                  "unbounded_volume": _finite_float(1.5, 1e6),
                  "certain_growth_size": _finite_float(1e-3, 1e3),
                  "steady_rate": _finite_float(1e-12, 1e-2),
                  "resorbed_size": _finite_float(1e-9, 1.0)}


@st.composite
def outcome_kwargs(draw):
    return {name: draw(_or_wild(strategy)) for name, strategy in OUTCOME_FIELDS.items()
            if draw(st.booleans())}


def _outcome_options(kwargs):
    options = _call(OutcomeOptions, kwargs)
    if options is not None:
        for name in OUTCOME_FIELDS:
            value = getattr(options, name)
            assert type(value) is float and math.isfinite(value), (name, value)
    return options


@pytest.mark.parametrize("examples", [pytest.param(FAST, id="fast"),
                                      pytest.param(SLOW, id="slow", marks=pytest.mark.slow)])
def test_outcome_options(examples):
    @_fuzz(examples * 4)
    @given(outcome_kwargs())
    def prop(kwargs):
        _outcome_options(kwargs)

    prop()


def _capped(valid, slow):
    """``valid`` or a wild value that is not a legitimately slow one."""
    return st.one_of(valid, valid, _wild().filter(lambda v: not slow(v)))


def _is_real(value):
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


SIMULATE = {
    "n": _capped(st.integers(8, 16), lambda v: _is_real(v) and 16 < v <= 20_000),
    "t_end": _capped(_finite_float(1e-4, 0.05), lambda v: _is_real(v) and v > 0.05),
    "g0": _or_wild(_finite_float(0.05, 5.0)),
    "noise": _or_wild(_finite_float(0.0, 0.1)),
    "seed": _or_wild(st.integers(0, 2**32)),
    "y0": st.sampled_from([None, None, "abc", [1.0, 2.0], np.zeros((2, 16)), np.full(32, np.nan),
                           np.zeros(16)]),
    "z0": st.sampled_from([None, None, "abc", np.zeros(3), np.full(32, np.inf)]),
    "method": _or_wild(st.sampled_from(["BDF-DAE", "BDF", "Radau"])),
    "kernels": _or_wild(st.sampled_from(["auto", "numpy"])),
    "rtol": _or_wild(_finite_float(1e-8, 1e-3)),
    "atol": _or_wild(_finite_float(1e-12, 1e-6)),
    "accuracy": _or_wild(st.sampled_from([None, "fast", "default"])),
    "max_steps": _capped(st.integers(1, 5000), lambda v: False),
    "max_records": _or_wild(st.integers(2, 100)),
    "t_eval": st.sampled_from([None, None, [0.0, 0.01], [0.01, 0.0], "x", [[0.0]], [math.nan],
                               [0.0, 1e300]]),
    "progress": st.sampled_from([False, True, "yes", None]),
    "raise_on_failure": st.sampled_from([False, True, 1, None]),
}


@st.composite
def simulate_kwargs(draw):
    kwargs = {name: draw(strategy) for name, strategy in SIMULATE.items()
              if draw(st.integers(0, 3)) == 0}
    kwargs.setdefault("n", 8)
    kwargs.setdefault("t_end", 0.02)
    kwargs.setdefault("accuracy", "fast")
    return _physical(draw), kwargs


def _simulate(physical, kwargs):
    def run(**kwargs):
        return simulate(SpheroidParameters(**physical), **kwargs)

    result = _call(run, kwargs, physical)
    if result is not None:
        assert result.outcome in OUTCOMES and result.status is not None
        _assert_finite(result.t, result.y, result.z, result.volume_ratio)


@pytest.mark.parametrize("examples", [pytest.param(FAST, id="fast"),
                                      pytest.param(SLOW, id="slow", marks=pytest.mark.slow)])
def test_simulate(examples):
    @_fuzz(examples)
    @given(simulate_kwargs())
    def prop(drawn):
        _simulate(*drawn)

    prop()


# ----------------------------------------------------------------------------- reduced models
@st.composite
def reduced_kwargs(draw):
    kwargs = {"model": draw(_or_wild(st.sampled_from(["none", "bar", "sphere"])))}
    for name, valid in (("kappa", _finite_float(0.0, 1e3)), ("load", _finite_float(-2.0, 0.3))):
        if not (isinstance(kwargs["model"], str) and kwargs["model"] == "none") and draw(
                st.booleans()):
            kwargs[name] = draw(_or_wild(valid))
    return kwargs


def _reduced_model(kwargs):
    model = _call(ReducedModel, kwargs)
    if model is not None:
        _assert_finite(model.c_hat)
    return model


CHI = _or_wild(st.one_of(_finite_float(0.0, 50.0),
                         st.lists(_finite_float(0.0, 50.0), min_size=1, max_size=4)))
MU = _or_wild(_finite_float(-5.0, 5.0))


@pytest.mark.parametrize("examples", [pytest.param(FAST, id="fast"),
                                      pytest.param(SLOW, id="slow", marks=pytest.mark.slow)])
def test_reduced_model_regions_fixed_points(examples):
    @_fuzz(examples * 4)
    @given(reduced_kwargs(), CHI, MU)
    def prop(model_kwargs, chi, mu):
        model = _reduced_model(model_kwargs)
        if model is None:
            model = ReducedModel("sphere")
        diagram = _call(regions, {"model": model, "chi": chi})
        if diagram is not None:
            assert diagram.mu_collapse.shape == diagram.chi.shape
            _assert_finite(diagram.chi, diagram.mu_collapse, diagram.mu_unbounded)
        points = _call(fixed_points, {"model": model, "chi": chi, "mu": mu})
        if points is not None:
            assert points.regime in REGIMES
            _assert_no_nan(points.final_size, points.collapse_threshold,
                           [p.g for p in points.points])

    prop()


@pytest.mark.parametrize("model_arg", ["bar", None, 3.0])
def test_regions_and_fixed_points_refuse_a_model_that_is_not_one(model_arg):
    for fn, kwargs in ((regions, {"chi": [1.0]}), (fixed_points, {"chi": 1.0, "mu": 0.0})):
        with pytest.raises(ParameterError, match="`model`"):
            fn(model_arg, **kwargs)


TRAJECTORIES = {
    "g0": _or_wild(st.one_of(_finite_float(0.1, 5.0),
                             st.lists(_finite_float(0.1, 5.0), min_size=1, max_size=3))),
    "t_end": _or_wild(_finite_float(1.0, 100.0)),
    "g_min": _or_wild(_finite_float(1e-9, 1e-3)),
    "g_max": _or_wild(_finite_float(1e3, 1e9)),
    "steady_tol": _or_wild(_finite_float(1e-10, 1e-4)),
    "rtol": _or_wild(_finite_float(1e-10, 1e-4)),
    "atol": _or_wild(_finite_float(1e-12, 1e-6)),
}


@st.composite
def trajectory_kwargs(draw):
    kwargs = {name: draw(strategy) for name, strategy in TRAJECTORIES.items()
              if draw(st.integers(0, 2)) == 0}
    model = draw(st.sampled_from([ReducedModel("none"), ReducedModel("sphere"),
                                  ReducedModel("bar", kappa=2.0, load=-0.5), "sphere", None]))
    return {"model": model, "chi": draw(_or_wild(_finite_float(0.0, 20.0))), "mu": draw(MU),
            **kwargs}


@pytest.mark.parametrize("examples", [pytest.param(FAST, id="fast"),
                                      pytest.param(SLOW, id="slow", marks=pytest.mark.slow)])
def test_trajectories(examples):
    @_fuzz(examples * 2)
    @given(trajectory_kwargs())
    def prop(kwargs):
        result = _call(trajectories, kwargs)
        if result is not None:
            for run in result.runs:
                assert run.outcome in OUTCOMES
                _assert_no_nan(run.t, run.g)

    prop()


# ----------------------------------------------------------------------------- phase diagrams
BOUNDARY = {
    "chi": _or_wild(_finite_float(0.0, 10.0)), "sigma": _or_wild(_finite_float(-0.5, 0.6)),
    "kappa": _or_wild(_finite_float(0.1, 10.0)), "load": _or_wild(_finite_float(-2.0, 0.2)),
    "n": _or_wild(st.integers(8, 100)), "g0": _or_wild(_finite_float(0.1, 5.0)),
    "core_radius": _or_wild(_finite_float(0.0, 0.5)),
    "method": _or_wild(st.sampled_from(["BDF-DAE", "BDF"])),
    "rtol": _or_wild(_finite_float(1e-8, 1e-3)), "atol": _or_wild(_finite_float(1e-12, 1e-6)),
    "t_end": _or_wild(_finite_float(1.0, 1e3)), "max_t_end": _or_wild(_finite_float(1e3, 1e5)),
    "outcome": st.sampled_from([OutcomeOptions(), None, "x", {}]),
}


@st.composite
def boundary_kwargs(draw):
    kwargs = {name: draw(strategy) for name, strategy in BOUNDARY.items()
              if name in ("chi", "sigma") or draw(st.integers(0, 2)) == 0}
    return kwargs


@pytest.mark.parametrize("examples", [pytest.param(FAST, id="fast"),
                                      pytest.param(SLOW, id="slow", marks=pytest.mark.slow)])
def test_boundary_problem(examples):
    @_fuzz(examples * 4)
    @given(boundary_kwargs())
    def prop(kwargs):
        problem = _call(BoundaryProblem.of, kwargs)
        if problem is not None:
            _assert_finite(problem.chi, problem.sigma, problem.kappa, problem.load, problem.n,
                           problem.rtol, problem.atol, problem.t_end, problem.max_t_end)

    prop()


def _stand_in_parallel_map(fn, tasks, **kwargs):
    """What the boundary tasks would return, without running them (a converged point each)."""
    out = []
    for problem, chis, side, tol, *_ in tasks:
        out.append([{"chi": c, "side": side, "mu": 0.0, "bracket": [-tol, tol],
                     "status": "converged", "reason": "", "runs": 2, "cached_runs": 0,
                     "seconds": 0.0, "tol": tol, "history": [[-tol, "collapse"]]}
                    for c in chis])
    return out


SWEEP = {
    "chi": CHI, "tol": _or_wild(_finite_float(1e-6, 1e-1)),
    "cache": st.sampled_from([None, ResultCache(enabled=False), "/tmp/x", 3]),
    "jobs": _or_wild(st.integers(1, 4)),
    "executor": st.sampled_from([None, None, "x", 2, object()]),
    "progress": st.sampled_from([False, True]),
    "survival": st.sampled_from([False, True]),
    "strategy": _or_wild(st.sampled_from(["secant", "bisection"])),
    "chain": _or_wild(st.integers(1, 8)),
}


@st.composite
def sweep_kwargs(draw):
    kwargs = {name: draw(strategy) for name, strategy in SWEEP.items()
              if name == "chi" or draw(st.integers(0, 2)) == 0}
    kwargs["problem"] = draw(st.sampled_from([BoundaryProblem.of(chi=1.0, sigma=0.0, n=8)] * 3
                                             + [None, "problem"]))
    return kwargs


@pytest.mark.parametrize("examples", [pytest.param(FAST, id="fast"),
                                      pytest.param(SLOW, id="slow", marks=pytest.mark.slow)])
def test_boundary_sweep(examples):
    @_fuzz(examples * 4)
    @given(sweep_kwargs())
    def prop(kwargs):
        with mock.patch.object(sweep_module, "parallel_map", _stand_in_parallel_map):
            result = _call(boundary_sweep, kwargs)
        if result is not None:
            for record in result.to_records():
                _assert_finite(record["chi"], record["mu"])

    prop()


CELL = {
    "mu": _or_wild(_finite_float(-3.0, 3.0)), "chi": _or_wild(_finite_float(0.0, 10.0)),
    "sigma": _or_wild(_finite_float(-0.5, 0.6)), "kappa": _or_wild(_finite_float(0.1, 10.0)),
    "load": _or_wild(_finite_float(-2.0, 0.2)), "n": _or_wild(st.integers(8, 100)),
    "t_end": _or_wild(_finite_float(1.0, 1e4)), "max_steps": _or_wild(st.integers(1, 10**5)),
    "group": _or_wild(st.text(max_size=3)), "label": _or_wild(st.text(max_size=3)),
    "expect": st.sampled_from([(), "collapse", ("unbounded", "error"), ("x",), 3, None]),
    "accuracy": _or_wild(st.sampled_from(["fast", "default", "accurate"])),
}


@st.composite
def cell_calls(draw):
    kwargs = {name: draw(strategy) for name, strategy in CELL.items()
              if name in ("mu", "chi", "sigma", "kappa", "load") or draw(st.integers(0, 2)) == 0}
    which = draw(st.sampled_from(["MapCell", "make_cell", "place_mu", "analytic_boundaries",
                                  "tension_limit", "step_budget"]))
    if which == "MapCell":
        return smap.MapCell.of, kwargs
    if which == "make_cell":
        kwargs.pop("mu")
        kwargs.setdefault("group", "")
        kwargs.setdefault("label", "")
        kwargs["position"] = draw(_or_wild(st.sampled_from(smap.POSITIONS)))
        return smap.make_cell, kwargs
    if which in ("place_mu", "analytic_boundaries"):
        kwargs = {name: kwargs[name] for name in ("chi", "kappa", "load")}
        if which == "place_mu":
            kwargs["position"] = draw(_or_wild(st.sampled_from(smap.POSITIONS)))
        return getattr(smap, which), kwargs
    if which == "tension_limit":
        return smap.tension_limit, {"kappa": kwargs["kappa"]}
    return smap.step_budget, {"n": draw(CELL["n"])}


@pytest.mark.parametrize("examples", [pytest.param(FAST, id="fast"),
                                      pytest.param(SLOW, id="slow", marks=pytest.mark.slow)])
def test_stability_map_cells(examples):
    @_fuzz(examples * 4)
    @given(cell_calls())
    def prop(call):
        fn, kwargs = call
        result = _call(fn, kwargs)
        if isinstance(result, smap.MapCell):
            _assert_finite(*(getattr(result, name) for name in
                             ("mu", "chi", "sigma", "kappa", "load", "n", "t_end", "max_steps")))
        elif isinstance(result, tuple):
            _assert_finite(*result)
        elif result is not None and fn is not smap.tension_limit:
            _assert_finite(result)
        elif result is not None:
            _assert_no_nan(result)

    prop()


# ----------------------------------------------------------------------------- cache
@pytest.mark.parametrize("examples", [pytest.param(FAST, id="fast"),
                                      pytest.param(SLOW, id="slow", marks=pytest.mark.slow)])
def test_result_cache(examples, tmp_path_factory):
    root = tmp_path_factory.mktemp("cache")

    @_fuzz(examples * 4)
    @given(st.one_of(st.just(None), st.just(root), st.just(str(root)), _wild()),
           _or_wild(st.booleans()),
           _or_wild(st.sampled_from(["kind", "run"])),
           st.one_of(st.just({"x": 1}), st.just({"x": [1.0, None]}), _wild()))
    def prop(root_arg, enabled, kind, key):
        cache = _call(ResultCache, {"root": root_arg, "enabled": enabled})
        if cache is None:
            cache = ResultCache(root, enabled=False)
        cache.enabled = cache.enabled and cache.root == root  # never write outside tmp_path
        _call(cache.get, {"kind": kind, "key": key})
        _call(cache.put, {"kind": kind, "key": key, "value": {"y": 2}})

    prop()


# ----------------------------------------------------------------------------- found by the property
REFUSALS = [  # (call, the argument its message must name); each raised another type or hung
    (lambda: simulate(n=8, t_end=0.01, method=np.zeros((2, 2))), "method"),
    (lambda: simulate(n=8, t_end=0.01, accuracy=[]), "accuracy"),
    (lambda: ReducedModel(np.zeros(2)), "model"),
    (lambda: SpheroidParameters(anisotropy=np.zeros(2)), "anisotropy"),
    (lambda: smap.MapCell.of(mu=0.0, chi=1.0, sigma=0.0, kappa=1.0, load=-1.0, accuracy={}),
     "accuracy"),
    (lambda: smap.step_budget(10**400), "n"),
    (lambda: smap.tension_limit(1e230), "kappa"),
    (lambda: trajectories("sphere", 1.0, 0.0), "model"),
    (lambda: trajectories(ReducedModel(), 1.0, 0.0, g0="a"), "g0"),
    (lambda: trajectories(ReducedModel(), 1.0, 0.0, g0=[[1.0, 2.0]]), "g0"),
    (lambda: trajectories(ReducedModel(), 1.0, 1e300), "mu"),  # integrated for minutes
    (lambda: trajectories(ReducedModel(), 1e300, 0.0), "chi"),
    (lambda: trajectories(ReducedModel(), 1.0, 0.0, rtol=math.nan), "rtol"),
    (lambda: trajectories(ReducedModel(), 1.0, 0.0, atol=-1.0), "atol"),
    (lambda: trajectories(ReducedModel(), 1.0, 0.0, g_min=1e12), "g_min"),  # named g_max only
    (lambda: ResultCache(1.5), "root"),
    (lambda: ResultCache(b"x"), "root"),
    (lambda: ResultCache("/tmp/x", enabled=np.array([1, 2])), "enabled"),
    (lambda: ResultCache("/tmp/x", enabled="no"), "enabled"),
    # messages that held an array's line breaks
    (lambda: SpheroidParameters(chi=np.zeros((2, 2))), "chi"),
    (lambda: simulate(n=8, t_end=0.01, t_eval=np.zeros((2, 2))), "t_eval"),
    (lambda: regions(ReducedModel(), np.array([["a", "b"], ["c", "d"]])), "chi"),
    (lambda: ResultCache(enabled=False).get(np.zeros((2, 2)), {}), "kind"),
]


@pytest.mark.parametrize("call, name", REFUSALS)
def test_found_refusals_name_the_argument_on_one_line(call, name):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(ParameterError, match=f"`{name}`") as info:
            call()
    assert "\n" not in str(info.value)


def test_a_subnormal_kappa_is_the_limit_kappa_to_zero():
    for model in ("sphere", "bar"):
        assert ReducedModel(model, kappa=5e-324, load=-1.0).c_hat == \
            ReducedModel(model, kappa=0.0, load=-1.0).c_hat
    assert all(map(math.isfinite, smap.analytic_boundaries(0.0, 5e-324, 0.0)))


def test_outcome_options_hold_floats():
    options = OutcomeOptions(steady_rate=1, unbounded_volume=np.float32(100))
    assert type(options.steady_rate) is float and type(options.unbounded_volume) is float
