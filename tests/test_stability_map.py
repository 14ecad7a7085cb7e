"""Stability map at the extremes: every cell ends decided, or undecided or a project error only
where it is meant to, never a NaN; far-collapse cells collapse and far-unbounded cells grow
without bound; bad input names the argument. The whole quick map runs behind ``slow``."""

import dataclasses
import json
import math

import numpy as np
import pytest

import analysis.phase.stability_map as sm
from analysis.cli import main
from analysis.phase.stability_map import (
    BASE,
    KAPPA_NO_TENSION_LIMIT,
    STATUSES,
    MapCell,
    make_cell,
    place_mu,
    quick_map,
    run_cell,
    stability_map,
    tension_limit,
    wellposed_n,
)
from analysis.runtime.cache import ResultCache
from spheroid.solver import simulate
from symbolic import errors
from symbolic.errors import NoEquilibriumError, ParameterError, SizeControlError, SolverError

NUMBERS = ("t_final", "seconds", "volume_ratio", "resorbed_fraction", "resorbed_core_radius",
           "hoop_stress_edge", "radial_stress_centre", "min_det_g", "max_det_g")


def _assert_clean(result):
    """A classified outcome with a reason, or a project error with its message; finite numbers."""
    assert result["outcome"] in STATUSES
    assert result["reason"]
    assert result["finite"], result["nonfinite"]
    assert result["decided"] == (result["outcome"] in ("collapse", "size_control", "unbounded"))
    if result["outcome"] == "error":
        assert result["error"]
        assert issubclass(getattr(errors, result["error_type"]), SizeControlError)
        return
    for name in NUMBERS:
        assert isinstance(result[name], float) and math.isfinite(result[name]), name
    assert 0 < result["steps"] <= result["max_steps"]
    assert 0.0 <= result["resorbed_fraction"] <= 1.0
    assert result["resorbed_region"] in ("none", "core", "shell", "all", "mixed")


#: a representative subset: the base point, the far corners, the edges of every axis and of the
#: valid ranges, the tension limit, a coarse grid, an end time too short to decide, the
#: well-posed model, a high resorption floor and a cell that used to end in a solver failure
#: (a fold of the elastic equilibrium)
SUBSET = [
    make_cell("one-at-a-time", "base (Fig. 6)"),
    *[make_cell("corners", f"kappa = {k:g}, sigma = {s:g}", position=p, kappa=k, sigma=s)
      for k in (1e-2, 1e3) for s in (-0.5, 0.6) for p in ("far_below", "far_above")],
    make_cell("one-at-a-time", "chi = 0", chi=0.0),
    make_cell("one-at-a-time", "chi = 100", chi=100.0),
    make_cell("one-at-a-time", "sigma = -0.5", sigma=-0.5),
    make_cell("one-at-a-time", "p_ext = 0.3", load=0.3),
    make_cell("load x chi corners", "chi = 100, p_ext = -10, kappa = 1000, sigma = 0.6",
              position="inside", chi=100.0, load=-10.0, kappa=1e3, sigma=0.6),
    make_cell("tension limit", "below", kappa=1e-3, load=0.9 * tension_limit(1e-3), sigma=0.0),
    make_cell("tension limit", "above", kappa=1e-3, load=1.1 * tension_limit(1e-3),
              expect=("error",)),
    make_cell("load x chi corners", "chi = 0, p_ext = -10, kappa = 1000, sigma = 0.6",
              position="inside", chi=0.0, load=-10.0, kappa=1e3, sigma=0.6),
    make_cell("grid", "N = 8", n=8),
    make_cell("end time", "t_end = 1", t_end=1.0, expect=("undecided",)),
    make_cell("range edges", "kappa = 1e4, sigma = -0.6", kappa=1e4, sigma=-0.6),
    make_cell("range edges", "mu = -1e6", mu=-1e6, expect=("collapse",)),
    make_cell("range edges", "mu = 1e6", mu=1e6, expect=("unbounded",)),
    make_cell("range edges", "t_end = 1e6", t_end=1e6),
    make_cell("tension limit", "0.99 x limit", kappa=1e-3, load=0.99 * tension_limit(1e-3),
              sigma=0.0),
    make_cell("well-posed model", "ell = 0.4", length=0.4, n=wellposed_n(0.4)),
    make_cell("resorption floor", "floor = 0.1, kappa = 1000, sigma = 0.6",
              necrotic_floor=0.1, kappa=1e3, sigma=0.6),
]


@pytest.mark.parametrize("cell", SUBSET, ids=[f"{c.group}: {c.label}" for c in SUBSET])
def test_cell_ends_decided_unless_meant_otherwise(cell):
    result = run_cell(cell)
    _assert_clean(result)
    assert result["expected"] is not False, (result["outcome"], result["reason"])
    if not cell.expect:
        assert result["decided"], result["reason"]
    assert result["cell"] == cell.as_dict()


@pytest.mark.parametrize("kappa, sigma", [(1e-2, -0.5), (1.0, 0.0), (1e3, 0.6)])
def test_far_below_collapses_and_far_above_grows_without_bound(kappa, sigma):
    below = run_cell(make_cell("corners", "", position="far_below", kappa=kappa, sigma=sigma))
    above = run_cell(make_cell("corners", "", position="far_above", kappa=kappa, sigma=sigma))
    assert below["outcome"] == "collapse" and below["reason"] == "every cell is resorbed"
    assert below["resorbed_fraction"] == 1.0 and below["resorbed_region"] == "all"
    assert above["outcome"] == "unbounded"
    assert above["volume_ratio"] > 1.0 and above["resorbed_fraction"] == 0.0


def test_collapse_front_is_followed_to_its_end():
    """docs/design.md point 6 (mu* = 0.5, Fig. 6 otherwise): the front from the centre is followed to
    its end; at N = 25 it stops and leaves a living shell around a resorbed core. (It runs
    further on finer grids: resorbed fraction 0.59, 0.89, 0.96 at N = 25, 100, 400; see
    docs/stability_map.md.)"""
    result = run_cell(make_cell("one-at-a-time", "collapse front", mu=0.5))
    _assert_clean(result)
    assert result["outcome"] == "size_control"
    assert result["resorbed_region"] == "core" and 0.3 < result["resorbed_fraction"] < 0.9


def test_tension_beyond_the_limit_is_one_clear_project_error():
    kappa = 1e-3
    limit = tension_limit(kappa)
    assert 0.38 < limit < 0.4 and tension_limit(1.0) == math.inf
    assert tension_limit(0.999 * KAPPA_NO_TENSION_LIMIT) < math.inf
    assert tension_limit(1.001 * KAPPA_NO_TENSION_LIMIT) == math.inf
    with pytest.raises(NoEquilibriumError, match="`load`"):  # the analytic layer says why
        place_mu("inside", 6.5, kappa, 1.1 * limit)
    result = run_cell(make_cell("tension limit", "above", kappa=kappa, load=1.1 * limit))
    assert result["outcome"] == "error" and not result["decided"]
    assert result["error_type"] in ("SolverError", "NoEquilibriumError")
    assert "equilibrium" in result["error"]
    assert result["seconds"] < 10  # fails fast, no hang


def test_a_body_that_passes_the_tension_limit_as_it_grows_says_so():
    """kappa = 1e-3, 0.99 x the limit, sigma* = 0.15: the edge cell is carried past the fold of
    the homogeneous sphere's load curve (|A| = 5.43) and the body snaps to an inflated state
    (the far root of the load curve, |A| = 227 for the homogeneous sphere): the run ends
    undecided with that reason, not a solver failure."""
    limit = tension_limit(1e-3)
    result = run_cell(make_cell("tension limit", "", kappa=1e-3, load=0.99 * limit))
    assert result["outcome"] == "undecided"
    assert sm.reason_kind(result["reason"]) == "tension limit passed", result["reason"]
    assert "beyond the fold |A| = 5.427" in result["reason"]


def test_simulate_names_the_tension_limit():
    """A tension beyond the homogeneous sphere's limit: one clear error naming `load`, with the
    limit the analytic layer reports."""
    limit = tension_limit(1e-3)
    params = make_cell("", "", kappa=1e-3, load=1.1 * limit).params
    with pytest.raises(NoEquilibriumError, match=f"`load`.*limit load is {limit:.6g}"):
        simulate(params, n=25, t_end=10.0)


def test_step_budget_guards_the_wall_clock():
    result = run_cell(make_cell("", "", max_steps=5))
    assert result["outcome"] == "undecided" and not result["decided"]
    assert result["reason"] == "step limit max_steps = 5 reached"
    assert result["steps"] == 5 and result["max_steps"] == 5


def test_only_project_errors_become_error_cells(monkeypatch):
    def project_error(*args, **kwargs):
        raise SolverError("elastic solve: made up for the test")

    def bug(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    cell = make_cell("", "")
    monkeypatch.setattr(sm, "simulate", project_error)
    result = run_cell(cell)
    assert result["outcome"] == "error" and result["error_type"] == "SolverError"
    assert result["error"] == result["reason"] == "elastic solve: made up for the test"
    assert all(result[name] is None for name in NUMBERS if name != "seconds")
    assert result["finite"]
    monkeypatch.setattr(sm, "simulate", bug)
    with pytest.raises(ZeroDivisionError):
        run_cell(cell)


def test_a_non_finite_number_is_reported_as_a_failure(monkeypatch):
    real = simulate(make_cell("", "").params, n=8, t_end=0.5)
    z = real.z.copy()
    z[0, 0] = np.nan
    broken = dataclasses.replace(real, z=z)
    monkeypatch.setattr(sm, "simulate", lambda *args, **kwargs: broken)
    result = run_cell(make_cell("", "", n=8, t_end=0.5))
    assert not result["finite"] and "z" in result["nonfinite"]
    summary = stability_map([make_cell("", "", n=8, t_end=0.5)]).summary()
    assert len(summary["non_finite"]) == 1
    json.dumps(result, allow_nan=False)  # non-finite values are recorded as null


def test_map_summary_markdown_and_cache(tmp_path):
    cells = [make_cell("a", "base"), make_cell("a", "", position="far_below"),
             make_cell("b", "t_end = 1", t_end=1.0, expect=("undecided",)),
             make_cell("b", "wrong expectation", t_end=1.0, expect=("collapse",))]
    cache = ResultCache(tmp_path)
    first = stability_map(cells, cache=cache)
    s = first.summary()
    assert s["cells"] == 4 and s["decided"] == 2
    assert s["outcomes"]["undecided"] == 2 and s["undecided_by_reason"] == {"end time": 2}
    assert s["errors"] == [] and s["non_finite"] == []
    assert [u["label"] for u in s["unexpected"]] == ["b: wrong expectation (N = 25)"]
    assert not first.ok
    text = first.to_markdown()
    assert "## Summary" in text and "### a" in text and "### b" in text
    assert "**(unexpected)**" in text and "base" in text
    assert "### a" not in first.to_markdown(cells=False)
    json.dumps(first.as_dict(), allow_nan=False)
    # the same cells again come from the cache, expectations re-applied to the current cells
    again = stability_map([dataclasses.replace(c, expect=()) for c in cells], cache=cache)
    assert again.summary()["cached_cells"] == 4 and again.summary()["unexpected"] == []
    strip = ("cached", "expected", "cell")
    for a, b in zip(first.results, again.results):
        assert {k: v for k, v in a.items() if k not in strip} == \
               {k: v for k, v in b.items() if k not in strip}


def test_quick_map_covers_the_edges():
    cells = quick_map()
    assert len(cells) < 130 and len({c.key()["mu"] for c in cells}) > 10
    assert {min(c.kappa for c in cells), max(c.kappa for c in cells)} == {1e-3, 1e4}
    assert {min(c.chi for c in cells), max(c.chi for c in cells)} == {0.0, 100.0}
    assert {min(c.sigma for c in cells), max(c.sigma for c in cells)} == {-0.6, 0.6}
    assert {min(c.mu for c in cells), max(c.mu for c in cells)} == {-1e6, 1e6}
    assert min(c.load for c in cells) == -10.0
    assert max(c.t_end for c in cells) == 1e6 and max(c.n for c in cells) == 1600
    assert any(c.expect == ("error",) and c.load > tension_limit(c.kappa) for c in cells)
    assert any(0.98 * tension_limit(c.kappa) < c.load < tension_limit(c.kappa) for c in cells)
    wellposed = [c for c in cells if c.growth_gradient > 0]
    assert {c.growth_gradient for c in wellposed} == {0.4, 0.1, 0.025}
    assert all(c.n * c.growth_gradient >= 10 for c in wellposed)
    assert {c.necrotic_floor for c in cells} == {1e-9, 1e-6, 1e-3, 1e-1}
    far = [c for c in cells if "far_" in c.label]
    assert far and all(c.expect in (("collapse",), ("unbounded",)) for c in far)
    base = cells[0]
    assert (base.mu, base.chi, base.sigma, base.kappa, base.load, base.n) == (
        BASE["mu"], BASE["chi"], BASE["sigma"], BASE["kappa"], BASE["load"], 25)


@pytest.mark.parametrize("kwargs, name", [
    ({"kappa": -1.0}, "`kappa`"),
    ({"growth_gradient": -0.1}, "`growth_gradient`"),
    ({"necrotic_floor": 0.0}, "`necrotic_floor`"),
    ({"chi": -0.1}, "`chi`"),
    ({"mu": float("nan")}, "`mu`"),
    ({"sigma": float("inf")}, "`sigma`"),
    ({"load": float("nan")}, "`load`"),
    ({"n": 7}, "`n`"),
    ({"t_end": 0.0}, "`t_end`"),
    ({"t_end": float("nan")}, "`t_end`"),
    ({"max_steps": 0}, "`max_steps`"),
    ({"expect": ("maybe",)}, "`expect`"),
    ({"accuracy": "sloppy"}, "`accuracy`"),
])
def test_bad_cell_names_the_argument(kwargs, name):
    values = {**BASE, **kwargs}
    with pytest.raises(ParameterError, match=name):
        MapCell.of(**values)


def test_bad_map_input_names_the_argument():
    with pytest.raises(ParameterError, match="`jobs`"):
        stability_map([make_cell("", "")], jobs=0)
    with pytest.raises(ParameterError, match="`cells`"):
        stability_map([BASE])
    with pytest.raises(ParameterError, match="`cell`"):
        run_cell(BASE)
    with pytest.raises(ParameterError, match="`position`"):
        place_mu("nowhere", 6.5, 1.0, -1.0)
    with pytest.raises(ParameterError, match="`kappa`"):
        tension_limit(-1.0)


def test_cli_bad_jobs_is_one_line(capsys):
    status = main(["stability-map", "--jobs", "0", "--no-cache", "--json"])
    out, err = capsys.readouterr()
    assert status == 2 and json.loads(out)["argument"] == "jobs"  # the one JSON object
    assert err.count("\n") == 1 and "--jobs" in err


@pytest.mark.slow
def test_quick_map_is_clean(tmp_path):
    """The whole default map (under a minute on 2 quiet cores): every cell decided unless it is
    meant to end undecided or in a project error, all finite, every expectation met."""
    result = stability_map(quick_map(), jobs=2)
    for r in result.results:
        _assert_clean(r)
    s = result.summary()
    assert s["non_finite"] == [] and s["unexpected"] == [], s
    assert "solver failure" not in s["undecided_by_reason"], s
    for r in result.results:
        assert r["decided"] or r["cell"]["expect"], (r["cell"], r["reason"])


@pytest.mark.slow
def test_cli_quick_map_json_and_report(tmp_path, capsys):
    report = tmp_path / "report.md"
    status = main(["stability-map", "--jobs", "2", "--cache-dir", str(tmp_path / "cache"),
                   "--json", "--out", str(report)])
    out, _ = capsys.readouterr()
    payload = json.loads(out)
    assert status == 0 and payload["map"] == "quick" and payload["out"] == str(report)
    assert payload["summary"]["cells"] == len(payload["cells"]) == len(quick_map())
    assert report.read_text().startswith("## Summary")


@pytest.mark.slow
@pytest.mark.parametrize("n", [100, 400])
def test_far_corners_on_fine_grids(n):
    cells = [make_cell("corners", "", position=p, kappa=k, sigma=s, n=n)
             for k in (1e-2, 1e3) for s in (-0.5, 0.6) for p in ("far_below", "far_above")]
    for cell in cells:
        result = run_cell(cell)
        _assert_clean(result)
        assert result["expected"], (cell, result["reason"])


def test_a_cell_runs_with_the_accuracy_preset_it_names():
    """``accuracy`` sets the tolerances and the steady-state threshold; the cell keeps its N."""
    fast = run_cell(make_cell("base", "fast", accuracy="fast"))
    default = run_cell(make_cell("base", "default"))
    assert fast["cell"]["accuracy"] == "fast" and fast["cell"]["n"] == default["cell"]["n"]
    assert fast["outcome"] == default["outcome"] == "size_control"
    assert "< 1e-05" in fast["reason"] and "< 1e-06" in default["reason"]
    assert fast["volume_ratio"] == pytest.approx(default["volume_ratio"], rel=1e-4)


def test_map_results_as_a_flat_table():
    kappa = 1e-3
    cells = [make_cell("a", "base", n=8, t_end=0.5, expect=("undecided",)),
             make_cell("b", "above", n=8, kappa=kappa, load=1.1 * tension_limit(kappa))]
    result = stability_map(cells)
    records = result.to_records()
    assert len(records) == 2 and all(list(r) == list(sm.StabilityMap.COLUMNS) for r in records)
    scalar = (str, int, float, bool, type(None))
    assert all(isinstance(v, scalar) for r in records for v in r.values())
    first, error = records
    assert first["group"] == "a" and first["n"] == 8 and first["expect"] == "undecided"
    assert first["outcome"] == "undecided" and first["expected"] is True
    assert first["t_final"] == result.results[0]["t_final"] and first["nonfinite"] == ""
    assert error["outcome"] == "error" and error["t_final"] is None and error["error_type"]
    table = result.table()
    assert list(table) == list(sm.StabilityMap.COLUMNS)
    assert table["outcome"] == ["undecided", "error"] and table["kappa"] == [1.0, kappa]
    assert table["model"] == ["paper model", "paper model"] and table["version"][0]
    json.dumps(records, allow_nan=False)
