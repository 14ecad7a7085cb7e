"""The fold of the steady states solved directly (S6), its witness, and fold curves in chi and ell."""

import json
from dataclasses import replace

import numpy as np
import pytest

from analysis.cli import main
from analysis.phase.boundary import BoundaryProblem, find_boundary
from analysis.phase.continuation import continuation_point, continuation_rows
from analysis.phase.fold_curve import (
    WITNESS_APPROACH,
    WITNESS_OFFSET,
    fold_curve,
    steady_fold,
    witness,
    witness_verdict,
)
from spheroid.model.discretization import Discretization, Grid
from spheroid.steady.continuation import continue_branch
from spheroid.steady.fold import solve_fold
from spheroid.steady.system import SteadySystem
from symbolic.errors import ParameterError


def _problem(chi=4.0, n=25, ell=0.1):
    return BoundaryProblem.of(chi=chi, sigma=0.15, n=n, growth_gradient=ell)


@pytest.fixture(scope="module")
def fold25():
    problem = _problem()
    return problem, steady_fold(problem)


def test_direct_fold_is_the_branch_fold_and_singular(fold25):
    """The minimally augmented Newton lands on the fold that the regula falsi of the branch
    locates, J is singular there along the returned null vector, and the branch's tangent has
    no mu component."""
    problem, fold = fold25
    assert fold.converged, fold.message
    lower, upper = problem.analytic()
    mu_start = lower + 0.5 * (upper - lower)
    disc = Discretization(Grid(problem.n), problem.params_at(mu_start))
    start = disc.combine(*disc.split(fold.x))  # any state on the branch: continue from the fold
    branch = continue_branch(disc, start, fold.mu + 0.05, fold.mu - 5.0, stability=False)
    assert branch.fold_found
    assert fold.mu == pytest.approx(branch.mu_fold, abs=1e-8)
    system = SteadySystem(disc)
    ev = system.evaluate(fold.x, fold.mu)
    assert ev.residual < 1e-9
    jv = system.matvec(system.jacobian(ev), fold.null)
    assert np.max(np.abs(jv)) < 1e-6 * np.max(np.abs(system.jacobian(ev)))
    assert abs(fold.test) < 1e-8
    assert 0.0 < fold.participation < 0.5  # local by its mode, as docs/numerics.md says


def test_direct_fold_at_sigma_zero_is_the_analytic_collapse_line():
    """The paper model with sigma* = 0 (a homogeneous body): the fold is the exact
    -5 chi / 54 - c_hat of the homogeneous sphere, independently of the continuation."""
    problem = BoundaryProblem.of(chi=3.0, sigma=0.0, n=16)
    fold = steady_fold(problem)
    assert fold.converged, fold.message
    assert fold.mu == pytest.approx(problem.analytic()[0], abs=1e-8)


def test_witnessed_point_needs_no_start_run_and_matches_the_secant(fold25):
    """The well-posed row: one run only (the witness), which passes the fold's state and
    collapses; the line lies in the secant's verified bracket widened by its tol."""
    problem, fold = fold25
    row = continuation_point(problem)
    assert row["status"] == "fold_collapse" and row["runs"] == 1 and row["start"] == "newton"
    assert row["mu_collapse"] == pytest.approx(fold.mu, abs=1e-9)
    assert row["witness"]["mu"] == pytest.approx(fold.mu - WITNESS_OFFSET)
    assert row["witness"]["approach"] <= WITNESS_APPROACH
    point = find_boundary(problem, "collapse", tol=1e-3)
    lo, hi = point.bracket
    assert lo - 1e-3 <= row["mu_collapse"] <= hi + 1e-3
    assert abs(row["mu_collapse"] - point.mu) <= 1e-3


def test_the_witness_tolerances_decide_the_outcome_the_problem_tolerances_decide(fold25):
    """The witness runs at the looser :data:`WITNESS_RTOL` / :data:`WITNESS_ATOL`: on both sides
    of the fold, at a quarter of the witness offset, its runs end as the problem's do."""
    from analysis.phase.fold_curve import WITNESS_ATOL, WITNESS_RTOL
    from spheroid.solver import simulate

    problem, fold = fold25
    assert problem.options.resolved().rtol < WITNESS_RTOL
    for offset, expected in ((WITNESS_OFFSET / 4, "collapse"), (-WITNESS_OFFSET / 4,
                                                                "size_control")):
        params = problem.params_at(fold.mu - offset)
        outcomes = {simulate(params, problem.options, t_end=problem.max_t_end, **tols).outcome
                    for tols in ({}, {"rtol": WITNESS_RTOL, "atol": WITNESS_ATOL})}
        assert outcomes == {expected}, (offset, outcomes)


def test_a_witness_that_never_meets_the_fold_is_not_a_collapse_line(fold25):
    """A run that collapses without passing near the fold's state does not make the fold the
    line: a fold state moved far off (every log-growth variable by 1) gives
    ``fold_unwitnessed``, with the reason."""
    problem, fold = fold25
    moved = fold.x.copy()
    moved[0::4] += 1.0
    moved[1::4] += 1.0
    far = replace(fold, x=moved)
    seen = witness(problem, far, WITNESS_OFFSET)
    assert seen["outcome"] == "collapse" and not seen["passes_fold"] and not seen["collapses"]
    status, message = witness_verdict(problem, far, seen)
    assert status == "fold_unwitnessed" and "never comes near" in message


def test_fold_curve_in_chi_follows_the_independent_folds():
    """Along chi the corrector starts from the secant predictor and lands on the fold each
    point has on its own (from a Newton start), to 1e-8."""
    problem = _problem(chi=2.0)
    chis = [2.0, 2.5, 3.0, 3.5]
    curve = fold_curve(problem, "chi", chis, witnessed=False)
    assert [r["start"] for r in curve] == ["scratch", "curve", "curve", "curve"]
    assert [r["status"] for r in curve] == ["fold"] * 4
    for chi, row in zip(chis, curve):
        alone = steady_fold(problem.varied(chi=chi))
        assert row["mu_fold"] == pytest.approx(alone.mu, abs=1e-8)
        assert row["mu_collapse"] is None  # not witnessed: not a line
    mu = [r["mu_fold"] for r in curve]
    assert np.all(np.diff(mu) < 0)  # the collapse line falls with chi (docs/boundary_search.md)
    records = curve.to_records()
    assert [r["value"] for r in records] == chis and records[0]["parameter"] == "chi"
    json.dumps(records, allow_nan=False)
    assert repr(curve).startswith("FoldCurve(chi")


def test_fold_curve_in_ell_is_witnessed_at_every_point():
    problem = _problem(chi=6.5, n=40, ell=0.4)
    curve = fold_curve(problem, "growth_gradient", [0.4, 0.3, 0.25])
    assert [r["status"] for r in curve] == ["fold_collapse"] * 3, [r["message"] for r in curve]
    assert all(r["mu_collapse"] == r["mu_fold"] for r in curve)
    assert all(r["witness_approach"] <= WITNESS_APPROACH for r in curve)
    for value, row in zip((0.4, 0.3, 0.25), curve):
        alone = steady_fold(problem.varied(growth_gradient=value))
        assert row["mu_fold"] == pytest.approx(alone.mu, abs=1e-8)
    records = curve.to_records()
    assert [r["growth_gradient"] for r in records] == [0.4, 0.3, 0.25]
    assert all(r["chi"] == 6.5 and r["parameter"] == "growth_gradient" for r in records)


def test_continuation_rows_over_monotone_chi_use_the_curve():
    problem = _problem(chi=2.0)
    rows = continuation_rows(problem, [2.0, 3.0, 4.0])
    assert [r["status"] for r in rows] == ["fold_collapse"] * 3
    assert [r["start"] for r in rows] == ["curve"] * 3
    alone = continuation_point(problem.varied(chi=3.0))
    assert rows[1]["mu_collapse"] == pytest.approx(alone["mu_collapse"], abs=1e-8)
    json.dumps(rows, allow_nan=False)


@pytest.mark.parametrize("kwargs, name", [
    ({"parameter": "sigma"}, "parameter"), ({"values": [2.0, 3.0, 2.5]}, "values"),
    ({"values": []}, "values"), ({"values": "abc"}, "values"), ({"values": None}, "values"),
    ({"parameter": "growth_gradient", "values": [0.1, 0.0]}, "values"),
    ({"witness_offset": -1.0}, "witness_offset")])
def test_fold_curve_refuses_bad_input(kwargs, name):
    with pytest.raises(ParameterError, match=f"`{name}`"):
        fold_curve(_problem(), **{"values": [2.0, 3.0], **kwargs})


def test_fold_curve_refuses_the_paper_model():
    with pytest.raises(ParameterError, match="`problem`"):
        fold_curve(BoundaryProblem.of(chi=2.0, sigma=0.15, n=16), "chi", [2.0, 3.0])


def test_solve_fold_refuses_bad_input():
    disc = Discretization(Grid(16), _problem(n=16).params_at(1.0))
    with pytest.raises(ParameterError, match="`x0`"):
        solve_fold(disc, np.zeros(3), 1.0)
    with pytest.raises(ParameterError, match="`tol`"):
        solve_fold(disc, np.zeros(64), 1.0, tol=0.0)


def test_fold_curve_command(capsys, tmp_path):
    csv = tmp_path / "curve.csv"
    status = main(["fold-curve", "--sigma", "0.15", "--growth-gradient", "0.1", "--chi",
                   "2:3:0.5", "--n", "25", "--csv", str(csv), "--json"])
    payload = json.loads(capsys.readouterr().out)
    assert status == 0 and payload["parameter"] == "chi"
    assert [p["value"] for p in payload["points"]] == [2.0, 2.5, 3.0]
    assert all(p["status"] == "fold_collapse" for p in payload["points"])
    assert csv.read_text().count("\n") == 4


def test_fold_curve_command_takes_one_varied_parameter(capsys):
    status = main(["fold-curve", "--sigma", "0.15", "--growth-gradient", "0.1", "0.2",
                   "--chi", "2", "3", "--n", "25"])
    assert status == 2 and "--growth-gradient" in capsys.readouterr().err
    status = main(["fold-curve", "--sigma", "0.15", "--growth-gradient", "0", "--chi", "2",
                   "--n", "25"])
    assert status == 2 and "--growth-gradient" in capsys.readouterr().err


def test_bench_fold_rows():
    """The benchmark on a tiny instance: every way finds the line within the secant's tol."""
    from analysis.studies.bench import bench_fold

    payload = bench_fold(chi=(2.0, 3.0), n=25)
    assert payload["benchmark"] == "fold" and len(payload["rows"]) == 2
    for row in payload["rows"]:
        assert row["point_status"] == row["curve_status"] == "fold_collapse"
        assert abs(row["point_difference"]) <= payload["tol"]
        assert abs(row["curve_difference"]) <= payload["tol"]
        assert row["point_cpu_seconds"] > 0 and row["secant_runs"] >= 2
        assert abs(row["point_fine_difference"]) <= payload["tol"]
        assert row["secant_fine_runs"] >= row["secant_runs"]
    assert payload["markdown"].count("\n| ") == 6  # two tables: a header and two rows each


@pytest.mark.slow
@pytest.mark.parametrize("parameter, base, values, checked", [
    ("chi", 2.0, np.arange(2.0, 8.01, 0.5), (2.5, 5.0, 7.5)),
    ("growth_gradient", 0.4, [0.4, 0.3, 0.2, 0.15, 0.1], (0.3, 0.15))])
def test_fold_curves_at_n100_agree_with_independent_secant_lines(parameter, base, values,
                                                                 checked):
    """N = 100, sigma* = 0.15 (chi = 6.5 on the ell curve): every point witnessed, and the
    curve within the secant's tol of independent secant searches at a few points."""
    fixed = {"chi": 6.5, "growth_gradient": 0.1}
    fixed[parameter] = base
    problem = BoundaryProblem.of(sigma=0.15, n=100, **fixed)
    curve = fold_curve(problem, parameter, values)
    assert all(r["status"] == "fold_collapse" for r in curve), [r["message"] for r in curve]
    by_value = {round(r["value"], 10): r for r in curve}
    for value in checked:
        point = find_boundary(problem.varied(**{parameter: value}), "collapse", tol=1e-3)
        line = by_value[round(value, 10)]["mu_collapse"]
        assert abs(line - point.mu) <= 1e-3, (value, line, point.bracket)


def test_find_fold_reports_a_branch_without_a_fold():
    """Upward in mu* the well-posed branch grows towards unbounded growth and has no fold: the
    search says so instead of returning a number."""
    from spheroid.model.elastic import EquilibriumSolver
    from spheroid.model.initial import initial_growth
    from spheroid.steady.fold import find_fold

    problem = _problem(n=16)
    lower, upper = problem.analytic()
    mu0 = lower + 0.5 * (upper - lower)
    disc = Discretization(Grid(16), problem.params_at(mu0))
    y = initial_growth(disc.grid, 1.0)
    x0 = disc.combine(y, EquilibriumSolver(disc).solve(y).z)
    result = find_fold(disc, x0, mu0, mu0 + 0.5 * (upper - mu0))
    assert not result.converged and result.message.startswith("no fold in")
    assert np.isnan(result.test)


def _transversality(problem, x, mu):
    """|u . dPhi/dmu| / |dPhi/dmu| with u the left singular vector of J's smallest singular
    value, from the dense J (an independent check of FoldPoint.transversality)."""
    disc = Discretization(Grid(problem.n), problem.params_at(mu))
    system = SteadySystem(disc)
    ev = system.evaluate(x, mu)
    ab = system.jacobian(ev)
    dense = np.column_stack([system.matvec(ab, e) for e in np.eye(x.size)])
    u = np.linalg.svd(dense)[0][:, -1]
    p = system.dphi_dmu(ev)
    return abs(u @ p) / np.linalg.norm(p)


def test_a_branch_point_is_not_taken_for_the_fold():
    """Regression: at sigma* = 0, chi = 9 (N = 50) the homogeneous branch of the well-posed
    model meets a branch point (J singular along a non-uniform mode) at mu* = -0.07501, above
    its fold, the analytic -0.07764, and the fold Newton once converged there. There dPhi/dmu
    lies in the range of J (transversality 4e-9 by the dense SVD), at the fold it does not
    (2e-2); steady_fold returns the fold."""
    from spheroid.steady.newton import solve_steady

    problem = BoundaryProblem.of(chi=9.0, sigma=0.0, n=50, growth_gradient=0.1)
    fold = steady_fold(problem)
    assert fold.converged and fold.participation > 0.99
    assert fold.mu == pytest.approx(problem.analytic()[0], abs=1e-8)
    assert fold.transversality == pytest.approx(_transversality(problem, fold.x, fold.mu),
                                                rel=1e-3)
    assert fold.transversality > 1e-3
    # Newton on (S6) started near the branch point goes there, and is not reported as a fold
    disc = Discretization(Grid(50), problem.params_at(-0.075))
    start = solve_steady(disc, fold.x, -0.075, stability=False)
    mode = np.repeat(np.cos(np.pi * disc.grid.centroids), 4) * np.tile([1.0, 1.0, 0.0, 0.0], 50)
    near = solve_fold(disc, start.x, -0.075, null=mode)
    assert near.mu == pytest.approx(-0.07501, abs=1e-4) and near.participation < 0.9
    assert not near.converged
    assert _transversality(problem, near.x, near.mu) < 1e-6


def test_sigma_zero_well_posed_rows_are_the_analytic_line():
    chis = [0.5 * k for k in range(1, 21)]
    rows = continuation_rows(BoundaryProblem.of(chi=0.5, sigma=0.0, n=16, growth_gradient=0.1),
                             chis)
    for chi, row in zip(chis, rows):
        analytic = BoundaryProblem.of(chi=chi, sigma=0.0, n=16).analytic()[0]
        assert row["status"] == "fold_collapse" and row["kind"] == "global", row["message"]
        assert row["mu_collapse"] == pytest.approx(analytic, abs=1e-8)
