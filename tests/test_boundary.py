"""Phase boundaries of the spheroid from verified brackets of long-time outcomes."""

import json
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import analysis.phase.boundary as boundary
from analysis.phase.boundary import SIDES, STRATEGIES, BoundaryProblem, classify, find_boundary
from analysis.phase.sweep import boundary_sweep
from analysis.runtime.cache import ResultCache


@pytest.mark.parametrize("load", [-1.0, 0.0])
@pytest.mark.parametrize("chi", [2.0, 6.5])
def test_sigma_zero_boundaries_equal_the_analytic_lines(load, chi):
    """sigma* = 0, uniform start: the spheroid stays homogeneous, so its boundaries are the
    reduced sphere's; the final bracket (width <= tol) contains the analytic value."""
    problem = BoundaryProblem.of(chi=chi, sigma=0.0, load=load, n=8)
    analytic = problem.analytic()
    for side, exact in zip(SIDES, analytic):
        point = find_boundary(problem, side, tol=1e-3)
        assert point.status == "converged", point.reason
        lo, hi = point.bracket
        assert hi - lo <= 1e-3
        assert lo <= exact <= hi
        assert abs(point.mu - exact) <= 1e-3


def _check_invariant(side):
    def check(lo, hi):
        assert lo.mu < hi.mu
        if side == "collapse":
            assert lo.outcome == "collapse" and hi.outcome in {"size_control", "unbounded"}
        else:
            assert lo.outcome in {"size_control", "collapse"} and hi.outcome == "unbounded"
    return check


@settings(max_examples=5)
@given(chi=st.floats(0.5, 10.0), load=st.floats(-2.0, 0.0), sigma=st.floats(-0.05, 0.05),
       side=st.sampled_from(SIDES), strategy=st.sampled_from(STRATEGIES),
       start=st.one_of(st.none(), st.floats(-0.05, 0.05)))
def test_bracket_invariant(chi, load, sigma, side, strategy, start):
    """At every step the lower end has the lower outcome and the upper end the upper one, for
    both strategies, cold or warm-started (``start`` is an offset from the analytic line)."""
    problem = BoundaryProblem.of(chi=chi, sigma=sigma, load=load, n=8)
    if start is not None:
        start += problem.analytic()[side == "unbounded"]
    point = find_boundary(problem, side, tol=2e-2, check=_check_invariant(side),
                          strategy=strategy, start=start)
    assert point.status == "converged", point.reason
    lo, hi = point.bracket
    assert 0 < hi - lo <= 2e-2


@pytest.mark.parametrize("side", SIDES)
def test_secant_matches_bisection_in_fewer_runs(side):
    """The secant strategy brackets the same boundary as bisection (the two brackets overlap,
    both of width <= tol) and, at sigma* = 0 where the indicators follow their laws, in fewer
    runs."""
    problem = BoundaryProblem.of(chi=2.0, sigma=0.0, n=8)
    points = {s: find_boundary(problem, side, tol=1e-3, strategy=s) for s in STRATEGIES}
    (a, b), (c, d) = points["secant"].bracket, points["bisection"].bracket
    assert max(a, c) <= min(b, d)
    assert points["secant"].runs <= points["bisection"].runs


def test_warm_started_sweep_agrees_with_cold_starts():
    """Chains of warm starts give the same boundaries within tol as independent cold starts,
    in fewer runs, and the analytic sigma* = 0 values lie in every bracket."""
    problem = BoundaryProblem.of(chi=0.0, sigma=0.0, n=8)
    chi = [1.0, 2.0, 3.0, 4.0]
    warm = boundary_sweep(problem, chi, tol=1e-3, chain=4, strategy="secant")
    cold = boundary_sweep(problem, chi, tol=1e-3, chain=1, strategy="bisection")
    for key, point in warm.points.items():
        assert point.status == "converged", point.reason
        assert abs(point.mu - cold.points[key].mu) <= 1e-3
        exact = BoundaryProblem.of(chi=key[0], sigma=0.0, n=8).analytic()[key[1] == "unbounded"]
        assert point.bracket[0] <= exact <= point.bracket[1]
    runs = lambda sweep: sum(p.runs for p in sweep.points.values())  # noqa: E731
    assert runs(warm) < runs(cold)


def test_bad_strategy_and_chain_are_refused():
    problem = BoundaryProblem.of(chi=2.0, sigma=0.0, n=8)
    with pytest.raises(ValueError, match="`strategy`"):
        find_boundary(problem, "collapse", strategy="newton")
    with pytest.raises(ValueError, match="`chain`"):
        boundary_sweep(problem, [2.0], chain=0)


def test_cache_hits_misses_and_rejects(tmp_path, monkeypatch):
    calls = []
    real = boundary._run_once
    monkeypatch.setattr(boundary, "_run_once", lambda *a: calls.append(a) or real(*a))
    problem = BoundaryProblem.of(chi=2.0, sigma=0.0, n=8)
    cache = ResultCache(tmp_path)
    first = find_boundary(problem, "collapse", tol=1e-2, cache=cache)
    ran = len(calls)
    again = find_boundary(problem, "collapse", tol=1e-2, cache=cache)
    assert len(calls) == ran, "a second identical call must run no simulation"
    assert again.mu == first.mu and again.cached_runs == again.runs
    # a changed parameter misses
    classify(BoundaryProblem.of(chi=2.0, sigma=0.0, n=8, kappa=1.5), first.mu, cache)
    assert len(calls) == ran + 1
    # a hand-edited entry is detected and recomputed, never returned
    mu = first.history[-1][0]
    stored = classify(problem, mu, cache)
    path = cache.path("outcome", {"problem": problem.key(), "mu": float(mu),
                                  "t_end": stored.t_end})
    entry = json.loads(path.read_text())
    entry["value"]["outcome"] = "unbounded" if stored.outcome != "unbounded" else "collapse"
    path.write_text(json.dumps(entry))
    record = classify(problem, mu, cache)
    assert record.outcome == stored.outcome and not record.cached
    assert cache.rejected == 1


def test_executors_give_identical_results(tmp_path):
    problem = BoundaryProblem.of(chi=3.0, sigma=0.0, n=8)
    serial = boundary_sweep(problem, [3.0], tol=2e-2, strategy="secant").rows()
    with ThreadPoolExecutor(2) as pool:
        threads = boundary_sweep(problem, [3.0], tol=2e-2, executor=pool,
                                 strategy="secant").rows()
    with ProcessPoolExecutor(2) as pool:
        processes = boundary_sweep(problem, [3.0], tol=2e-2, executor=pool,
                                   strategy="secant").rows()
    strip = lambda rows: [{k: v for k, v in r.items() if k != "seconds"} for r in rows]  # noqa
    assert strip(serial) == strip(threads) == strip(processes)


def test_empty_interval_at_chi_zero():
    """chi = 0: no size control. The spheroid's two searches close on the same transition
    (within tol), and the row says the band is closed from the runs at the brackets' ends; the
    exact reduced model (the default at sigma* = 0) says it too."""
    problem = BoundaryProblem.of(chi=0.0, sigma=0.0, n=8)
    sweep = boundary_sweep(problem, [0.0], tol=1e-2, strategy="secant")
    row = sweep.rows()[0]
    assert abs(row["mu_unbounded"] - row["mu_collapse"]) <= 2e-2
    assert row["band"] == "closed" and row["note"].startswith("no size-control band")
    assert all(r["band"] == "closed" for r in sweep.to_records())
    exact = boundary_sweep(problem, [0.0]).rows()[0]
    assert exact["band"] == "closed" and exact["runs"] == 0
    assert exact["mu_collapse"] == exact["mu_unbounded"] == problem.analytic()[0]


def test_an_open_band_is_not_called_closed():
    problem = BoundaryProblem.of(chi=2.0, sigma=0.0, n=8)
    row = boundary_sweep(problem, [2.0], tol=1e-2, strategy="secant").rows()[0]
    assert row["band"] == "open" and "note" not in row


def test_sigma_zero_sweeps_answer_from_the_reduced_model():
    """sigma* = 0 and a uniform start: the exact lines, no run, the model named; the spheroid
    only on request, and it agrees within its bracket."""
    from analysis.phase.sweep import PDE_MODEL, REDUCED_MODEL

    problem = BoundaryProblem.of(chi=3.3, sigma=0.0, n=16)
    exact = boundary_sweep(problem, [3.3], survival=True)
    assert exact.model == REDUCED_MODEL
    collapse, unbounded = problem.analytic()
    row = exact.rows()[0]
    assert (row["mu_collapse"], row["mu_survival"], row["mu_unbounded"], row["runs"]) == (
        collapse, collapse, unbounded, 0)
    pde = boundary_sweep(problem, [3.3], tol=1e-3, strategy="secant")
    assert pde.model == PDE_MODEL
    for side, mu in (("collapse", collapse), ("unbounded", unbounded)):
        lo, hi = pde.points[(3.3, side)].bracket
        assert lo - 1e-6 <= mu <= hi + 1e-6
    assert boundary_sweep(BoundaryProblem.of(chi=3.3, sigma=0.1, n=8), [3.3], tol=0.5,
                          strategy="auto").model == PDE_MODEL
    with pytest.raises(ValueError, match="`strategy`"):
        boundary_sweep(BoundaryProblem.of(chi=3.3, sigma=0.1, n=8), [3.3], strategy="reduced")


def _interval(problem, tol, lower_side):
    lower = find_boundary(problem, lower_side, tol=tol)
    upper = find_boundary(problem, "unbounded", tol=tol)
    assert lower.status == upper.status == "converged", (lower.reason, upper.reason)
    return lower.mu, upper.mu


@pytest.mark.parametrize("n", [12, 16])
@pytest.mark.parametrize("sigma", [0.15, -0.4])
def test_anisotropy_narrows_the_surviving_size_control_interval(sigma, n):
    """Paper, Fig. 7B/C: with sigma* = 0.15 or -0.4 (chi = 6.5, p_ext = -1, kappa = 1) the
    size-control interval is narrower than the analytic sigma* = 0 one, when size control means
    that at least half of the body survives (see analysis.phase.boundary). Two grid sizes."""
    problem = BoundaryProblem.of(chi=6.5, sigma=sigma, n=n)
    analytic = problem.analytic()
    tol = 0.05
    lower, upper = _interval(problem, tol, "survival")
    assert upper - lower < analytic[1] - analytic[0] - 2 * tol
    assert lower > analytic[0] + tol  # the collapse side moves inwards


@pytest.mark.slow
@pytest.mark.parametrize("n", [25, 50])
@pytest.mark.parametrize("sigma", [0.15, -0.4])
def test_anisotropy_narrows_the_interval_fine_grids(sigma, n):
    problem = BoundaryProblem.of(chi=6.5, sigma=sigma, n=n)
    analytic = problem.analytic()
    lower, upper = _interval(problem, 1e-2, "survival")
    assert upper - lower < analytic[1] - analytic[0] - 2e-2


def test_a_collapse_tolerance_finer_than_the_steady_threshold_warns():
    """Within ``steady_rate`` below a fold a run passing its ghost looks steady (measured at
    chi = 2, N = 50: mu_collapse - 5e-7 ends size_control), so asking for a finer ``tol`` draws a warning."""

    class Stop(Exception):
        pass

    def stop(lo, hi):
        raise Stop

    problem = BoundaryProblem.of(chi=2.0, sigma=0.0, n=8)
    with pytest.warns(RuntimeWarning, match="steady_rate"), pytest.raises(Stop):
        find_boundary(problem, "collapse", tol=1e-7, check=stop)


def test_a_run_just_below_the_fold_is_taken_for_a_steady_state():
    """The resolution limit itself (module docstring, Resolution): the ghost of the fold."""
    problem = BoundaryProblem.of(chi=2.0, sigma=0.0, n=8)
    exact = problem.analytic()[0]
    assert classify(problem, exact - 5e-7).outcome == "size_control"
    assert classify(problem, exact - 2e-6).outcome == "collapse"
