"""Output at requested times is interpolation, not a solve per time: the elastic solves of a
run do not grow with the number of requested times, the interpolated states satisfy the
elastic equations to the interpolation error, and a t_eval above the documented cap is refused
before any work.

Before: every requested time cost an elastic Newton solve (0.65 ms at N = 20; 1e5 times: 66 s)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from spheroid import solver
from spheroid.model import elastic
from spheroid.model.discretization import Discretization
from spheroid.model.scenarios import FIG6
from spheroid.solver import STORED_VALUES_MAX, T_EVAL_MAX, simulate
from symbolic.errors import ParameterError


def _solves(monkeypatch, times):
    calls = []
    original = elastic.EquilibriumSolver.solve

    def counting(self, *args, **kwargs):
        calls.append(1)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(elastic.EquilibriumSolver, "solve", counting)
    run = simulate(FIG6.params, n=12, t_end=4.0, t_eval=times)
    monkeypatch.undo()
    return run, len(calls)


def test_the_solves_do_not_grow_with_the_requested_times(monkeypatch):
    few, few_solves = _solves(monkeypatch, np.linspace(0.0, 4.0, 50))
    many, many_solves = _solves(monkeypatch, np.linspace(0.0, 4.0, 20_000))
    assert len(many.t) == 20_000 and many.stats.steps == few.stats.steps
    assert many_solves <= few_solves + 2 * many.stats.steps  # at most the steps', never per time
    assert many_solves < 2_000


def test_interpolated_states_are_near_equilibrium_and_near_the_stepped_run():
    times = np.linspace(0.0, 4.0, 401)
    run = simulate(FIG6.params, n=12, t_end=4.0, t_eval=times)
    disc = Discretization(run.grid, run.params)
    worst = 0.0
    for y, z in zip(run.y, run.z):
        res, scale = disc.residual_and_scale(disc.linearize(y, z))
        worst = max(worst, float(np.max(np.abs(res / scale))))
    assert worst < 1e-5  # the interpolation error, at rtol 1e-6
    stepped = simulate(FIG6.params, n=12, t_end=2.5)  # the integrator stopping at 2.5 itself
    index = int(np.flatnonzero(times == 2.5)[0])
    np.testing.assert_allclose(run.z[index], stepped.z[-1], atol=2e-6)


def test_a_requested_time_costs_microseconds():
    """Measured, with a loose bound (the machine may be loaded): 1e5 requested times add less
    than 0.1 ms each to a run (a Newton solve each took several times that before)."""
    simulate(n=20, t_end=1.0)
    start = time.perf_counter()
    simulate(n=20, t_end=50.0, t_eval=np.linspace(0.0, 50.0, 1_000))
    base = time.perf_counter() - start
    start = time.perf_counter()
    run = simulate(n=20, t_end=50.0, t_eval=np.linspace(0.0, 50.0, 100_000))
    extra = time.perf_counter() - start - base
    assert len(run.t) > 99_000  # every requested time up to the end of the run
    assert extra / 99_000 < 1e-4, f"{extra / 99_000 * 1e6:.1f} us per requested time"


@pytest.mark.parametrize("size, n", [(T_EVAL_MAX + 1, 8), (STORED_VALUES_MAX // (4 * 1000) + 1,
                                                           1000)])
def test_t_eval_above_the_cap_is_refused_before_any_work(monkeypatch, size, n):
    monkeypatch.setattr(solver, "GrowthSystem", lambda *a, **k: pytest.fail("worked"))
    start = time.perf_counter()
    with pytest.raises(ParameterError, match="`t_eval` has .* at most"):
        simulate(n=n, t_end=1.0, t_eval=np.linspace(0.0, 1.0, size))
    assert time.perf_counter() - start < 1.0


def test_the_sparse_growth_jacobian_is_the_dense_one(rng):
    """The interpolation's ``E_y F`` uses the entries of d residual / d y (``O(n)``, where the
    dense matrix would take 13 GB at n = N_MAX): the same matrix."""
    from spheroid.model.discretization import Grid
    from spheroid.model.elastic import EquilibriumSolver
    from spheroid.model.initial import initial_growth

    grid = Grid(16)
    disc = Discretization(grid, FIG6.params)
    lin = EquilibriumSolver(disc).solve(initial_growth(grid, 1.0, 0.3, 2)).lin
    rows, cols, values = disc.residual_growth_entries(lin)
    assert len(set(zip(rows.tolist(), cols.tolist()))) == rows.size  # each entry once
    dense = np.zeros((32, 32))
    dense[rows, cols] = values
    np.testing.assert_array_equal(dense, disc.residual_growth_jacobian(lin))
    v = rng.normal(size=32)
    np.testing.assert_allclose(np.bincount(rows, weights=values * v[cols], minlength=32),
                               disc.residual_growth_jacobian(lin) @ v, rtol=1e-14, atol=1e-14)
