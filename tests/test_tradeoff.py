"""The trade-off measurements: Pareto front, Richardson extrapolation, the JSON form of the typed
results, and a tiny run end to end."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from analysis.cli import main
from analysis.studies.tradeoff import (
    Measurement,
    Payload,
    Quantity,
    Setting,
    analyse,
    from_rows,
    measure,
    pareto_front,
    plot,
    richardson,
    settings_of,
    to_markdown,
)


def dominates(q, p):
    return q[0] <= p[0] and q[1] <= p[1] and (q[0] < p[0] or q[1] < p[1])


# small integer coordinates make ties (equal cost or equal error) common
coordinate = st.one_of(st.integers(0, 6).map(float),
                       st.floats(0.0, 1e3, allow_nan=False, allow_infinity=False))


@given(st.lists(st.tuples(coordinate, coordinate), max_size=40))
def test_pareto_front_is_exactly_the_non_dominated_points(points):
    front = set(pareto_front(points))
    for i, p in enumerate(points):
        dominated = any(dominates(q, p) for q in points)
        assert (i in front) == (not dominated)


def test_pareto_front_sorted_by_cost_and_ignores_non_finite():
    points = [(3.0, 1.0), (1.0, 5.0), (2.0, 2.0), (2.5, 3.0), (math.nan, 0.0), (0.5, math.inf)]
    assert pareto_front(points) == [1, 2, 0]
    assert pareto_front([]) == []


@pytest.mark.parametrize("order", [1.0, 2.0, 3.0])
def test_richardson_recovers_limit_and_order_of_a_synthetic_sequence(order):
    n = [25, 50, 100, 200]
    limit, c = 1.8687, -0.37
    values = [limit + c * k ** -order for k in n]
    observed = richardson(n, values)  # order from the data
    assert observed.order_observed == pytest.approx(order, rel=1e-6)
    assert observed.value == pytest.approx(limit, abs=1e-12)
    assert observed.monotone and observed.trusted
    assumed = richardson(n, values, order=order)
    assert assumed.value == pytest.approx(limit, abs=1e-12)
    assert assumed.error_estimate == pytest.approx(abs(values[-1] - limit), rel=1e-6)


def test_richardson_with_a_higher_order_term_estimates_its_own_error():
    n = np.array([50, 100, 200])
    values = 2.0 + n ** -2.0 + 30.0 * n ** -3.0
    result = richardson(n, values, order=2.0)
    true_error = abs(result.value - 2.0)
    # the difference of two extrapolations bounds the error of the last one here
    assert true_error <= result.difference_of_extrapolations
    assert true_error < abs(values[-1] - 2.0)
    assert 2.0 < result.order_observed < 3.0


def test_richardson_with_an_observed_order_needs_a_fourth_grid_to_trust_it():
    n = [25, 50, 100, 200]
    values = [0.2 - 0.3 * k ** -1.3 for k in n]
    three = richardson(n[1:], values[1:])
    # the order comes from the same three grids: their two extrapolations agree by construction
    assert three.difference_of_extrapolations is None and not three.trusted
    four = richardson(n, values)
    assert four.order_observed_before == pytest.approx(1.3, rel=1e-6)
    assert four.trusted and four.difference_of_extrapolations < 1e-12
    growing = richardson(n, [0.44, 0.57, 0.68, 0.79])  # steps that do not shrink
    assert growing.order_observed is None and not growing.trusted


def test_richardson_flags_a_non_monotone_sequence():
    result = richardson([100, 200, 400], [1.8685639, 1.8687, 1.8681108], order=2.0)
    assert result.monotone is False and result.order_observed is None
    assert not result.trusted
    with pytest.raises(ValueError, match="two distinct"):
        richardson([50], [1.0])


TINY = {"repeat": 1, "workloads": {
    "fig6-core": {"blocks": [{"n": (12, 16), "rtol": (1e-3, 1e-5), "methods": ("BDF-DAE",)}],
                  "ref_rtol": 1e-5, "ref_n": (12, 16), "timeout": 60},
    "continuation": {"blocks": [{"n": (12,), "rtol": (1e-3, 1e-8),
                                 "methods": ("continuation",)}],
                     "ref_rtol": 1e-8, "ref_n": (12,), "timeout": 60},
}}


def test_settings_include_the_reference_runs():
    keys = {(s.workload, s.n, s.method, s.rtol, s.role) for s in settings_of("quick")}
    assert ("fig6", 100, "BDF-DAE", 1e-8, "reference") in keys  # the extrapolation ladder
    assert ("fig6", 12, "BDF-DAE", 1e-8, "reference") in keys  # integration reference at N=12
    assert ("fig6", 25, "RK45", 1e-6, "grid") in keys
    assert ("fig6-core", 400, "BDF-DAE", 1e-10, "reference") in keys
    full = settings_of("full")
    assert {s.method for s in full if s.workload == "fig6"} >= {"BDF-DAE", "Radau", "RK23"}
    assert min(s.n for s in full) == 12 and max(s.n for s in full) == 400


def test_tiny_grid_end_to_end_gives_finite_numbers(tmp_path):
    rows = [measure(s, repeat=1) for s in settings_of(TINY)]
    payload = from_rows(rows, TINY)
    text = json.dumps(payload.to_dict(), allow_nan=False)  # no NaN or infinity anywhere
    assert json.loads(text)["rows"]
    assert Payload.from_dict(json.loads(text)) == payload  # the JSON form loses nothing
    for row in payload.rows:
        assert row.status == "ok", row.reason
        assert row.seconds > 0 and row.nfev > 0
        if row.setting.role == "grid":
            assert row.peak_bytes > 0
        for quantity, error in row.errors.items():
            assert math.isfinite(row.values[quantity])
            assert math.isfinite(error.total) and math.isfinite(error.integration)
    fold = Quantity("continuation", "mu_fold")
    # the sigma* = 0 fold is the analytic line: tol_mu = 1e-8 gets it to about 1e-11
    assert payload.reference(fold).kind == "analytic"
    tight = next(r for r in payload.rows if r.setting.workload == "continuation"
                 and r.setting.rtol == 1e-8)
    assert tight.errors["mu_fold"].total < 1e-9
    assert payload.fronts[fold]
    markdown = to_markdown(payload)
    assert "## fig6-core" in markdown and "Pareto" in markdown
    axes = plot(payload)
    axes[0].figure.savefig(tmp_path / "front.png")
    assert (tmp_path / "front.png").stat().st_size > 0
    # the command line re-renders the saved payload
    saved = tmp_path / "payload.json"
    saved.write_text(text)
    assert main(["tradeoff", "--from-json", str(saved), "--out", str(tmp_path / "t.md"),
                 "--save", str(tmp_path / "again.json"), "--json"]) == 0
    assert (tmp_path / "t.md").read_text() == markdown
    # a saved payload says which version made it
    from spheroid.results.provenance import package_version

    again = json.loads((tmp_path / "again.json").read_text())
    assert again["provenance"]["version"] == package_version()


DOCS = Path(__file__).resolve().parent.parent / "docs" / "tradeoff"


@pytest.mark.skipif(not (DOCS / "quick.json").exists(), reason="no stored payload")
def test_a_stored_payload_reads_back_unchanged_and_renders_its_markdown():
    """The JSON written by earlier versions stays readable: the payload in docs/tradeoff/ goes
    through the typed form to the same JSON and to the Markdown stored beside it."""
    data = json.loads((DOCS / "quick.json").read_text())
    payload = Payload.from_dict(data)
    for key in ("out", "plot"):  # what the command line adds: the files it wrote
        data.pop(key, None)
    assert json.dumps(payload.to_dict()) == json.dumps(data)
    assert to_markdown(payload) == (DOCS / "quick.md").read_text()
    assert Quantity("fig6-core", "volume_ratio") in payload.presets
    row = next(r for r in payload.rows if r.on_front)
    assert Measurement.from_dict(row.to_dict()) == row


def row_of(n, rtol, volume, hoop):
    return Measurement(Setting("fig6-core", n, "BDF-DAE", rtol), "ok",
                       seconds=1.0 / rtol ** 0.1 * n,
                       values={"volume_ratio": volume, "hoop_stress_edge": hoop})


def test_errors_separate_grid_and_integration_parts():
    rows = [row_of(n, rtol, 2.0 + n ** -2.0 + rtol, -0.6 + n ** -2.0)
            for n in (50, 100, 200) for rtol in (1e-3, 1e-10)]
    grid = {"workloads": {"fig6-core": {"blocks": [], "ref_rtol": 1e-10,
                                        "ref_n": (50, 100, 200)}}}
    rows = analyse(rows, grid).rows
    loose = next(r for r in rows if r.setting.n == 50 and r.setting.rtol == 1e-3)
    errors = loose.errors["volume_ratio"]
    assert errors.integration == pytest.approx(1e-3 - 1e-10, rel=1e-6)
    assert errors.grid == pytest.approx(50 ** -2.0, rel=1e-6)
    assert errors.total == pytest.approx(50 ** -2.0 + 1e-3, rel=1e-6)


def test_bad_input_is_one_line(capsys):
    assert main(["tradeoff", "--jobs", "0", "--workloads", "continuation"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--jobs" in err
    with pytest.raises(ValueError, match="`grid`"):
        settings_of("enormous")
    assert Setting("fig6", 12, "BDF-DAE", 1e-6).atol == pytest.approx(1e-9)


def test_workers_time_limit_stops_a_slow_setting_and_skips_the_costlier_ones(tmp_path):
    from analysis.studies.tradeoff import run_settings

    fast = Setting("continuation", 12, "continuation", 1e-3)
    slow = Setting("fig6", 50, "RK23", 1e-8)
    costlier = Setting("fig6", 100, "RK23", 1e-10)
    checkpoint = tmp_path / "rows.jsonl"
    lines = []
    rows = run_settings([fast, slow, costlier], repeat=1, jobs=1, checkpoint=checkpoint,
                        timeouts={"continuation": 60, "fig6": {"RK23": 1.0}},
                        progress=lines.append)
    assert [r.status for r in rows] == ["ok", "timeout", "skipped"]
    assert rows[0].peak_bytes > 0 and len(lines) == 3
    assert rows[1].reason == "stopped at the time limit 1 s"
    assert rows[2].reason == f"skipped: {slow.label()} timed out"
    # the checkpoint resumes: nothing is run again
    again = run_settings([fast, slow, costlier], checkpoint=checkpoint, timeouts={})
    assert again == rows
