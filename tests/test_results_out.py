"""Results out: output at requested times (``t_eval``), the run's ``status``, the run as an
xarray Dataset, and boundary sweeps as a flat table."""

import json
import subprocess
import sys

import numpy as np
import pytest

from spheroid.results.run import RunStatus, SpheroidRun
from spheroid.model.scenarios import FIG6
from spheroid.solver import simulate
from symbolic.errors import ParameterError


@pytest.fixture(scope="module")
def fig6_run():
    return simulate(FIG6.params, n=12, t_end=4.0)


def test_t_eval_records_exactly_the_requested_times_and_matches_stepping_there(fig6_run):
    times = [0.0, 0.37, 1.0, 2.5, 4.0]
    run = simulate(FIG6.params, n=12, t_end=4.0, t_eval=times)
    assert run.t.tolist() == times  # exactly, not the nearest steps
    assert run.y.shape == run.z.shape == (len(times), 24)
    np.testing.assert_array_equal(run.y[0], fig6_run.y[0])
    np.testing.assert_array_equal(run.y[-1], fig6_run.y[-1])  # t_end is an accepted step
    assert run.stats.steps == fig6_run.stats.steps  # the integration itself is unchanged
    stepped = simulate(FIG6.params, n=12, t_end=2.5)  # the integrator stopping at 2.5 itself
    np.testing.assert_allclose(run.y[3], stepped.y[-1], atol=2e-6)
    np.testing.assert_allclose(run.z[3], stepped.z[-1], atol=2e-6)


def test_t_eval_stops_short_when_the_run_ends_early():
    """A collapse (mu* far below the boundary) ends before the last requested times."""
    from dataclasses import replace

    params = replace(FIG6.params, mu=-3.0)
    full = simulate(params, n=8, t_end=50.0)
    assert full.status == RunStatus.TERMINAL and full.t_final < 50.0
    run = simulate(params, n=8, t_end=50.0, t_eval=np.linspace(0.0, 50.0, 11))
    assert run.t_final == full.t_final and run.outcome == full.outcome
    assert np.all(run.t <= run.t_final) and len(run.t) < 11


@pytest.mark.parametrize("bad", [[], [1.0, 0.5], [0.0, np.nan], [-1.0], [0.0, 5.0], "abc",
                                 [[0.0, 1.0]]])
def test_t_eval_out_of_range_names_the_argument(bad):
    with pytest.raises(ParameterError, match="`t_eval`"):
        simulate(FIG6.params, n=8, t_end=4.0, t_eval=bad)


def test_status_says_why_the_run_stopped(fig6_run):
    assert fig6_run.status == RunStatus.END_TIME == 0 and not fig6_run.success
    limited = simulate(FIG6.params, n=8, t_end=4.0, max_steps=3)
    assert limited.status == RunStatus.STEP_LIMIT and "max_steps" in limited.message
    from dataclasses import replace

    collapse = simulate(replace(FIG6.params, mu=-3.0), n=8, t_end=50.0)
    assert collapse.status == RunStatus.TERMINAL and collapse.success
    assert RunStatus.of("undecided", "solver failure: x") == RunStatus.SOLVER_FAILURE


def test_to_xarray_has_named_dimensions_coordinates_and_units(fig6_run, tmp_path):
    ds = fig6_run.to_xarray()
    assert dict(ds.sizes) == {"t": len(fig6_run.t), "cell": 12}
    assert ds["t_theta"].dims == ("t", "cell") and ds["volume_ratio"].dims == ("t",)
    np.testing.assert_array_equal(ds["t"].values, fig6_run.t)
    np.testing.assert_array_equal(ds["R"].values, fig6_run.grid.centroids)
    np.testing.assert_array_equal(ds["log_gamma_r"].values, fig6_run.y[:, :12])
    final = fig6_run.profiles()
    np.testing.assert_array_equal(ds["t_theta"].isel(t=-1).values, final.t_theta)
    assert all("units" in ds[name].attrs for name in ds.data_vars)
    assert ds.attrs["param_chi"] == FIG6.params.chi and ds.attrs["status_name"] == "END_TIME"
    path = tmp_path / "run.nc"
    ds.to_netcdf(path)
    # a plain session that knows nothing of sizecontrol opens it with named dimensions
    script = ("import json, sys, xarray as xr\n"
              "ds = xr.open_dataset(sys.argv[1])\n"
              "print(json.dumps({'dims': dict(ds['t_r'].sizes), 'units': ds['r'].attrs['units'],"
              " 'R': ds['R'].dims[0], 'outcome': ds.attrs['outcome']}))\n")
    done = subprocess.run([sys.executable, "-c", script, str(path)], capture_output=True,
                          text=True, timeout=60, check=True)
    seen = json.loads(done.stdout)
    assert seen == {"dims": {"t": len(fig6_run.t), "cell": 12}, "units": "initial radius",
                    "R": "cell", "outcome": fig6_run.outcome}


def test_a_saved_run_keeps_status_and_stop_time(tmp_path):
    run = simulate(FIG6.params, n=8, t_end=4.0, t_eval=[0.0, 1.0, 3.0])
    loaded = SpheroidRun.load(run.save(tmp_path / "run.npz"))
    assert (loaded.status, loaded.t_final) == (run.status, run.t_final)
    np.testing.assert_array_equal(loaded.t, run.t)


def test_boundary_sweep_table_is_flat_and_dataframe_ready():
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.sweep import BoundarySweep, boundary_sweep

    sweep = boundary_sweep(BoundaryProblem.of(chi=0.0, sigma=0.0, n=8), [0.5, 2.0], tol=1e-2)
    records = sweep.to_records()
    assert [(r["chi"], r["side"]) for r in records] == [
        (0.5, "collapse"), (0.5, "unbounded"), (2.0, "collapse"), (2.0, "unbounded")]
    for r in records:
        assert tuple(r) == BoundarySweep.COLUMNS
        assert all(v is None or isinstance(v, (int, float, str)) for v in r.values())
    rows = {row["chi"]: row for row in sweep.rows()}
    assert [r["mu"] for r in records[:2]] == [rows[0.5]["mu_collapse"], rows[0.5]["mu_unbounded"]]
    table = sweep.table()
    assert list(table) == list(BoundarySweep.COLUMNS) and table["side"][1] == "unbounded"
    pandas = pytest.importorskip("pandas")
    assert pandas.DataFrame(records).shape == (4, len(BoundarySweep.COLUMNS))


def test_max_records_with_t_eval_is_refused():
    """``max_records`` thins the accepted steps; with ``t_eval`` it would be silently ignored."""
    for max_records in (5, 2000):
        with pytest.raises(ParameterError, match="`max_records`"):
            simulate(FIG6.params, n=8, t_end=1.0, t_eval=[0.0, 0.5], max_records=max_records)
    run = simulate(FIG6.params, n=8, t_end=1.0, max_records=3)
    assert len(run.t) <= 3
