"""The collapse boundary by steady-state continuation, through the analysis layer and the CLI."""

import json

import pytest

from analysis.cli import main
from analysis.phase.boundary import BoundaryProblem, find_boundary
from analysis.phase.continuation import continuation_rows


@pytest.mark.parametrize("chi", [2.0, 6.5])
def test_sigma_zero_fold_is_the_analytic_collapse_line(chi):
    problem = BoundaryProblem.of(chi=chi, sigma=0.0, n=16)
    (row,) = continuation_rows(problem, [chi])
    assert row["status"] == "fold" and row["kind"] == "global"
    assert row["mu_collapse"] == pytest.approx(problem.analytic()[0], abs=1e-8)
    assert row["mu_unbounded"] is None  # no fold on the unbounded side
    # and it lies in the bisection's bracket
    point = find_boundary(problem, "collapse", tol=1e-2)
    assert point.bracket[0] <= row["mu_collapse"] <= point.bracket[1]


def test_sigma_zero_fold_is_global_over_the_fig7_chi_range():
    """Regression: at N = 50, chi = 9 the tangent at the located fold pointed in a round-off
    direction (several modes are singular to 1e-10 there) and the fold was called local
    (participation 0.04). The mode now comes from the secant across the fold."""
    chis = [0.5 * k for k in range(1, 21)]
    rows = continuation_rows(BoundaryProblem.of(chi=0.0, sigma=0.0, n=50), chis)
    for chi, row in zip(chis, rows):
        analytic = BoundaryProblem.of(chi=chi, sigma=0.0, n=50).analytic()[0]
        assert row["status"] == "fold" and row["kind"] == "global", (chi, row["message"])
        assert row["mu_collapse"] == pytest.approx(analytic, abs=1e-8)


def test_sigma_nonzero_reports_the_singular_centre_instead_of_forcing(capsys):
    status = main(["boundary", "--sigma", "0.15", "--chi", "6.5", "--n", "16", "--method",
                   "continuation", "--no-cache", "--json"])
    payload = json.loads(capsys.readouterr().out)
    (row,) = payload["rows"]
    assert status == 0 and row["mu_collapse"] is None
    assert row["status"] in {"singular", "local_fold"} and row["message"]


def test_a_start_with_resorbed_cells_is_reported_singular_not_unstable():
    """Regression: a start whose largest real part was round-off (7e-16, from the resorbed
    central cells) was reported ``start_unstable``. With inert dead tissue the rate rows of a
    resorbed cell vanish exactly, so the steady-state system is singular outright; either way the
    row says ``singular`` and names the resorbed cells."""
    (row,) = continuation_rows(BoundaryProblem.of(chi=4.0, sigma=0.15, n=50), [4.0])
    assert row["status"] == "singular" and row["mu_collapse"] is None
    assert "singular" in row["message"] and "resorbed" in row["message"]


def test_bench_continuation_compares_at_equal_tolerance():
    """The benchmark's rows (a tiny instance): both methods within tol of the analytic fold, and
    the bisection's resolution warning recorded when tol < 2 steady_rate."""
    from analysis.studies.bench import bench_continuation

    payload = bench_continuation(chi=(2.0,), n=8, tols=(1e-2, 1e-6))
    coarse, fine = payload["rows"]
    assert coarse["continuation_status"] == fine["continuation_status"] == "fold"
    assert coarse["continuation_error"] < 1e-2 and coarse["bisection_error"] < 1e-2
    assert fine["continuation_error"] < 1e-8
    assert not coarse["bisection_resolution_warning"] and fine["bisection_resolution_warning"]
    assert fine["bisection_runs"] > coarse["bisection_runs"]


def test_continuation_rows_as_a_flat_table():
    problem = BoundaryProblem.of(chi=0.0, sigma=0.0, n=16)
    rows = continuation_rows(problem, [2.0, 6.5])
    records = rows.to_records()
    assert [r["chi"] for r in records] == [2.0, 6.5]
    assert all(list(r) == list(rows.COLUMNS) for r in records)
    scalar = (str, int, float, bool, type(None))
    assert all(isinstance(v, scalar) for r in records for v in r.values())
    assert records[0]["mu_collapse"] == rows[0]["mu_collapse"] and records[0]["n"] == 16
    assert records[0]["mu_unbounded"] is None and records[1]["status"] == "fold"
    table = rows.table()
    assert list(table) == list(rows.COLUMNS) and table["sigma"] == [0.0, 0.0]
    json.dumps(rows, allow_nan=False)  # still the plain rows the command line prints


@pytest.mark.parametrize("kwargs, name", [({"chi": "abc"}, "chi"), ({"chi": [[1.0]]}, "chi"),
                                          ({"chi": []}, "chi"), ({"cache": "/tmp"}, "cache")])
def test_continuation_rows_refuse_bad_input(kwargs, name):
    from symbolic.errors import ParameterError

    problem = BoundaryProblem.of(chi=0.0, sigma=0.0, n=16)
    with pytest.raises(ParameterError, match=f"`{name}`"):
        continuation_rows(problem, **{"chi": [1.0], **kwargs})
    with pytest.raises(ParameterError, match="`problem`"):
        continuation_rows(None, [1.0])


def test_well_posed_fold_with_its_witness_is_the_collapse_line():
    """growth_gradient = 0.1: the first fold is local by its mode, but the run from g0 just
    below it collapses completely (the witness), so the row reports it as the collapse line; it
    agrees with the secant search's verified bracket within that bracket's width."""
    from analysis.phase.boundary import find_boundary
    from analysis.phase.continuation import WITNESS_OFFSET, continuation_point

    problem = BoundaryProblem.of(chi=6.5, sigma=0.15, n=50, growth_gradient=0.1)
    row = continuation_point(problem)
    assert row["status"] == "fold_collapse", row["message"]
    assert row["witness"]["outcome"] == "collapse"
    assert row["witness"]["mu"] == row["mu_collapse"] - WITNESS_OFFSET
    point = find_boundary(problem, "collapse", tol=1e-3)
    lo, hi = point.bracket
    assert lo - 1e-3 <= row["mu_collapse"] <= hi + 1e-3
    assert problem.simulate(row["mu_collapse"] + 2e-3, t_end=2000.0).outcome == "size_control"
