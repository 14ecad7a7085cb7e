"""Tension loads up to the documented limit start and run: the initial equilibrium is the
homogeneous sphere's under the load (found directly, and by a continuation in the load whose
stages halve on failure), and errors name the argument the user gave.

Before: ``simulate --load 30 --n 20`` failed at t = 0 (the fixed ten-stage continuation lost
Newton's convergence) although the homogeneous equilibrium exists; ``boundary --load 1e6``
complained about `mu`, which the user never gave."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis.cli import main
from analysis.phase.boundary import BoundaryProblem
from spheroid.model.discretization import Discretization, Grid
from spheroid.model.elastic import EquilibriumSolver
from spheroid.model.initial import initial_growth
from spheroid.model.limits import homogeneous_det_a, sphere_tension_limit
from spheroid.model.parameters import SpheroidParameters
from spheroid.results.run import RunStatus
from spheroid.solver import simulate
from symbolic import _generated as gen
from symbolic.errors import MAGNITUDE_MAX, NoEquilibriumError, ParameterError, SolverError


@pytest.mark.parametrize("kappa, load", [(1.0, 30.0), (1.0, 1e6), (1.0, -1.0), (1.0, -1e6),
                                         (0.0, 0.38), (1e-3, 0.389), (1e4, 1e6), (1.0, 1e-12)])
def test_the_homogeneous_stretch_solves_the_load_curve_on_the_physical_branch(kappa, load):
    det_a = homogeneous_det_a(kappa, load)
    a = det_a ** (1.0 / 3.0)
    assert gen.sphere_pressure(a, kappa) == pytest.approx(load, rel=1e-12, abs=1e-12)
    assert (a > 1.0) == (load > 0)
    assert gen.sphere_dpressure(a, kappa) > 0  # below the fold: the physical branch


def test_beyond_the_tension_limit_the_error_names_the_load():
    with pytest.raises(NoEquilibriumError, match="`load`"):
        homogeneous_det_a(0.0, 1.01 * sphere_tension_limit(0.0))


@pytest.mark.parametrize("load", [30.0, 100.0, 1e4, MAGNITUDE_MAX])
def test_a_tension_up_to_the_documented_limit_starts_and_runs(load):
    run = simulate(SpheroidParameters(load=load), n=20)
    assert run.status == RunStatus.TERMINAL and run.outcome == "unbounded", run.reason
    assert run.t_final > 0 and np.all(np.isfinite(run.volume_ratio))
    start = run.profiles(0)
    np.testing.assert_allclose(start.t_r, load, rtol=1e-8)  # the homogeneous state: T = p
    np.testing.assert_allclose(start.det_a, homogeneous_det_a(1.0, load), rtol=1e-8)


@pytest.mark.parametrize("noise", [0.0, 0.5])
def test_the_continuation_in_the_load_reaches_a_tension(noise):
    """The continuation alone (the fallback when the cold start fails), from the unloaded
    state to p_ext = 30: the fixed ten stages of before failed at the first."""
    grid = Grid(20)
    disc = Discretization(grid, SpheroidParameters(load=30.0))
    y = initial_growth(grid, 1.0, noise, 1)
    eq = EquilibriumSolver(disc)._continuation(y, SolverError("cold start failed"))
    res, scale = disc.residual_and_scale(eq.lin)
    assert float(np.max(np.abs(res / scale))) <= 1e-10
    assert disc.load == 30.0  # restored after the stages
    assert EquilibriumSolver(disc).solve(y).z == pytest.approx(eq.z, rel=1e-9, abs=1e-12)


def test_boundary_with_a_load_beyond_the_range_names_the_load(capsys):
    with pytest.raises(ParameterError, match="^`load` = 1e\\+06"):
        BoundaryProblem.of(chi=2.0, sigma=0.0, load=1e6, n=16)
    status = main(["boundary", "--load", "1e6", "--sigma", "0", "--chi", "2", "--n", "16",
                   "--json"])
    assert status == 2
    assert json.loads(capsys.readouterr().out)["argument"] == "load"
