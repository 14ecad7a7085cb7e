"""Finite-horizon runs (spheroid.results.horizon, simulate(observe_at=T)) and the finite-horizon boundary
(analysis.phase.horizon)."""

import json
import math

import numpy as np
import pytest

from analysis.phase.boundary import BoundaryProblem
from analysis.phase.horizon import find_horizon_boundary
from analysis.studies.convergence import HORIZON_QUANTITIES, convergence
from spheroid.results.horizon import HORIZON_STATUSES, ResorptionClock, front_distance
from spheroid.model.parameters import SpheroidParameters
from spheroid.results.run import SpheroidRun
from spheroid.solver import simulate
from symbolic.errors import ParameterError


def _params(mu=1.0, sigma=-0.4, chi=4.0):
    return SpheroidParameters(mu=mu, sigma=sigma, chi=chi)


@pytest.fixture(scope="module")
def shell_run():
    """sigma* = -0.4: a front runs inwards from the edge."""
    return simulate(_params(), n=32, observe_at=60.0)


# ---------------------------------------------------------------- input validation
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "soon"])
def test_observe_at_must_be_a_positive_time(bad):
    with pytest.raises(ParameterError, match="`observe_at`"):
        simulate(_params(), n=16, observe_at=bad)


def test_observe_at_and_a_different_t_end_are_refused():
    with pytest.raises(ParameterError, match="`observe_at`.*`t_end`"):
        simulate(_params(), n=16, observe_at=5.0, t_end=6.0)
    run = simulate(_params(), n=16, observe_at=5.0, t_end=5.0)  # the same time is fine
    assert run.t_final == 5.0


def test_t_eval_must_end_at_observe_at():
    with pytest.raises(ParameterError, match="`t_eval`.*`observe_at`"):
        simulate(_params(), n=16, observe_at=5.0, t_eval=[1.0, 2.0])
    run = simulate(_params(), n=16, observe_at=5.0, t_eval=[1.0, 5.0])
    assert list(run.t) == [1.0, 5.0] and run.horizon().t == 5.0


def test_horizon_refuses_a_time_the_run_does_not_know():
    run = simulate(_params(), n=16, observe_at=5.0)
    with pytest.raises(ParameterError, match="`observe_at`"):
        run.horizon(observe_at=6.0)  # after the end of an undecided run
    with pytest.raises(ParameterError, match="`observe_at`"):
        run.horizon(observe_at=4.0)  # before the last state
    with pytest.raises(ParameterError, match="`observe_at`"):
        run.horizon(observe_at=-1.0)


# ---------------------------------------------------------------- the state at T
def test_a_run_observed_at_T_ends_there_undecided():
    run = simulate(_params(), n=16, observe_at=7.5)
    state = run.horizon()
    assert run.t_final == 7.5 and run.outcome == "undecided"
    assert "observation time" in run.reason
    assert state.status == "observed" and state.t == 7.5 and state.observe_at == 7.5
    assert state.at_observation_time
    assert state.volume_ratio == pytest.approx(float(run.volume_ratio[-1]), rel=0, abs=0)


@pytest.mark.parametrize("sigma, front", [(-0.4, 1.0), (0.15, 0.0)])
def test_nothing_resorbed_front_at_its_start_fraction_zero(sigma, front):
    run = simulate(_params(mu=2.0, sigma=sigma, chi=6.5), n=16, observe_at=3.0)
    state = run.horizon()
    assert run.profiles().resorbed_fraction == 0.0  # really nothing resorbed
    assert np.all(np.isinf(run.resorbed_at))
    assert state.resorbed_fraction == 0.0 and state.resorbed_fraction_cells == 0.0
    assert state.core_radius == 0.0 and state.shell_radius == 1.0
    assert state.front_radius == front


def test_complete_collapse_before_T_is_decided():
    run = simulate(_params(mu=-1.0, sigma=0.15, chi=6.5), n=16, observe_at=50.0)
    state = run.horizon()
    assert run.outcome == "collapse" and run.t_final < 50.0
    assert state.status == "collapse" and state.at_observation_time
    assert state.resorbed_fraction == 1.0 and state.front_radius == 1.0


def test_shell_front_between_the_cell_counts(shell_run):
    state = shell_run.horizon()
    n = shell_run.n
    dead = ~shell_run.profiles().living
    m = int(np.argmin(dead[::-1]))  # resorbed cells at the edge
    assert shell_run.profiles().resorbed_region == "shell" and m >= 2
    assert state.status in HORIZON_STATUSES and state.interpolated
    # the midpoint of the last resorbed cell at most, the midpoint of the next at least
    assert 1 - (m + 0.5) / n <= state.shell_radius <= 1 - (m - 0.5) / n
    assert state.front_radius == state.shell_radius and state.core_radius == 0.0
    assert state.resorbed_fraction == pytest.approx(1 - state.shell_radius ** 3, abs=1e-15)


def test_interpolated_front_monotone_and_continuous_in_time(shell_run):
    """Along the resorption times of one run the front never moves back, and it jumps only
    where a cell is resorbed sooner than the last interval predicted (at most one cell)."""
    times = shell_run.resorbed_at[::-1]  # from the edge inwards
    h = 1.0 / shell_run.n
    at = np.linspace(0.0, shell_run.t_final, 4001)
    front = np.array([front_distance(times, t) for t in at])
    assert np.all(np.diff(front) >= 0)
    events = np.sort(times[np.isfinite(times)])
    assert events.size >= 3
    for e in events:  # a jump at a resorption is less than a cell
        jump = front_distance(times, e) - front_distance(times, e - 1e-9)
        assert 0.0 <= jump <= h + 1e-12
    # between two resorptions the front moves continuously, at most at the speed h / (the last
    # interval between resorptions)
    gaps = np.diff(events)
    speed = h / np.min(gaps[gaps > 0])
    dt = at[1] - at[0]
    inside = np.array([not np.any((events > a) & (events <= b)) for a, b in zip(at, at[1:])])
    assert np.max(np.diff(front)[inside]) <= speed * dt * (1 + 1e-9)


def test_front_distance_rules():
    inf = math.inf
    times = np.array([1.0, 2.0, 4.0, inf, inf, inf, inf, inf])
    h = 1 / 8
    assert front_distance(times, 0.5) == 0.0
    assert front_distance(times, 1.5) == 0.5 * h  # one cell: its midpoint
    assert front_distance(times, 2.0) == pytest.approx(1.5 * h)
    # after the third, the elapsed share of the last interval (2 time units)
    assert front_distance(times, 5.0) == pytest.approx((2.5 + 0.5) * h)
    assert front_distance(times, 100.0) == pytest.approx(3.5 * h)  # never past the next midpoint
    assert front_distance(np.full(8, 1.0), 1.0) == 1.0


def test_resorption_clock_interpolates_the_crossing():
    clock = ResorptionClock(0.0, np.array([0.0, -20.0]), math.log(1e-6))
    assert clock.times[1] == 0.0 and math.isinf(clock.times[0])
    threshold = math.log(1e-6)
    clock.update(1.0, np.array([threshold / 2, -20.0]))
    clock.update(2.0, np.array([1.5 * threshold, -20.0]))
    assert clock.times[0] == pytest.approx(1.5)


def test_save_and_load_keep_the_finite_horizon(tmp_path, shell_run):
    path = shell_run.save(tmp_path / "run.npz")
    back = SpheroidRun.load(path)
    assert back.observe_at == shell_run.observe_at
    np.testing.assert_array_equal(back.resorbed_at, shell_run.resorbed_at)
    assert back.horizon() == shell_run.horizon()


# ---------------------------------------------------------------- the boundary
def _bracket_check(share):
    def check(lo, hi):
        assert lo.mu < hi.mu
        assert lo.resorbed_fraction > share >= hi.resorbed_fraction
    return check


def test_boundary_at_two_grids_agrees_within_its_tolerance():
    share, tol = 0.5, 1e-3
    points = [find_horizon_boundary(BoundaryProblem.of(chi=4.0, sigma=-0.4, n=n), 50.0,
                                    share=share, tol=tol, check=_bracket_check(share))
              for n in (32, 64)]
    for p in points:
        assert p.status == "converged"
        lo, hi = p.bracket
        assert hi - lo <= tol and lo < p.mu_interpolated < hi
        assert p.fractions[0] > share >= p.fractions[1]
    # each midpoint is within tol/2 of its grid's line: the grids agree within tol
    assert abs(points[0].mu - points[1].mu) <= tol
    json.dumps(points[0].as_dict())


def test_boundary_input_is_checked():
    problem = BoundaryProblem.of(chi=4.0, sigma=-0.4, n=16)
    with pytest.raises(ParameterError, match="`observe_at`"):
        find_horizon_boundary(problem, 0.0)
    with pytest.raises(ParameterError, match="`share`"):
        find_horizon_boundary(problem, 10.0, share=1.0)


# ---------------------------------------------------------------- convergence
def test_convergence_at_a_finite_horizon():
    result = convergence(_params(), n=(16, 32), observe_at=20.0)
    assert set(result.quantities) == set(HORIZON_QUANTITIES)
    assert result.observe_at == 20.0 and result.t_end is None
    for q in result.quantities.values():
        assert len(q.values) == 2 and all(math.isfinite(v) for v in q.values)
    with pytest.raises(ParameterError, match="`observe_at` and `t_end`"):
        convergence(_params(), n=(16, 32), observe_at=20.0, t_end=30.0)
    with pytest.raises(ParameterError, match="`boundary`"):
        convergence(_params(), n=(16, 32), boundary={"tol": 1e-2})


# ---------------------------------------------------------------- command line
def _cli(capsys, *argv):
    from analysis.cli import main

    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_cli_boundary_observe_at_json(capsys, tmp_path):
    status, out, err = _cli(capsys, "boundary", "--sigma", "-0.4", "--chi", "4", "--n", "16",
                            "--tol", "0.01", "--observe-at", "20", "--cache-dir",
                            str(tmp_path), "--json")
    assert status == 0, err
    payload = json.loads(out)
    assert payload["observe_at"] == 20.0 and payload["resorbed_share"] == 0.5
    (row,) = payload["rows"]
    assert row["status"] == "converged"
    assert row["bracket"][0] <= row["mu"] <= row["bracket"][1]


def test_cli_convergence_observe_at_table(capsys):
    status, out, err = _cli(capsys, "convergence", "--mu", "1", "--sigma", "-0.4", "--chi", "4",
                            "--n", "16", "32", "--observe-at", "10")
    assert status == 0, err
    assert "observe_at = 10" in out and "front_radius" in out


@pytest.mark.parametrize("argv, name", [
    (["convergence", "--n", "16", "32", "--observe-at", "5", "--t-end", "5"], "--t-end"),
    (["convergence", "--n", "16", "32", "--observe-at", "0"], "--observe-at"),
    (["convergence", "--n", "16", "32", "--boundary"], "--boundary"),
    (["convergence", "--n", "16", "32", "--observe-at", "5", "--boundary",
      "--resorbed-share", "1"], "`resorbed_share`"),
    (["boundary", "--sigma", "0.15", "--chi", "4", "--observe-at", "-1"], "--observe-at"),
    (["boundary", "--sigma", "0.15", "--chi", "4", "--resorbed-share", "0.5"],
     "--resorbed-share"),
    (["boundary", "--sigma", "0.15", "--chi", "4", "--observe-at", "5", "--survival"],
     "--survival"),
    (["boundary", "--sigma", "0.15", "--chi", "4", "--observe-at", "5", "--resorbed-share",
      "0"], "`resorbed_share`"),
])
def test_cli_finite_horizon_bad_input_is_one_line(capsys, argv, name):
    status, out, err = _cli(capsys, *argv)
    assert status == 2 and out == ""
    assert err.count("\n") == 1 and name in err and "Traceback" not in err


def test_as_dict_has_the_horizon_of_a_finite_horizon_run(shell_run):
    data = shell_run.as_dict()
    assert data["horizon"] == shell_run.horizon().as_dict()
    json.dumps(data, allow_nan=False)
    assert "horizon" not in simulate(_params(), n=16, t_end=2.0).as_dict()


def test_interpolated_front_converges_where_the_cell_count_cannot_tell():
    """sigma* = -0.4, T = 50: the cell count puts the shell's inner edge at 0.92 on every grid
    (on a node by chance); the interpolated front converges by the rule of
    analysis.studies.convergence (differences shrinking at least 3x per doubling)."""
    result = convergence(_params(), n=(50, 100, 200), observe_at=50.0,
                         quantities=("front_radius", "resorbed_fraction"))
    front = result.quantities["front_radius"]
    assert front.converged and front.observed_order > 1.0
    assert all(0.91 < v < 0.92 for v in front.values)
    assert result.quantities["resorbed_fraction"].converged


def test_resorbed_core_radii_are_the_profiles_at_every_record():
    """``SpheroidRun.resorbed_core_radii`` (all records at once, used by Fig. 8's long runs)
    equals ``Profiles.resorbed_core_radius`` record by record, on a run whose core is
    resorbed."""
    run = simulate(_params(mu=1.0, sigma=0.15, chi=6.5), n=25, t_end=200.0, max_records=400)
    each = [run.profiles(i).resorbed_core_radius for i in range(len(run.t))]
    assert max(each) > 0
    np.testing.assert_array_equal(run.resorbed_core_radii(), each)
