"""Steady states of the spheroid and their continuation in mu* (spheroid.steady).

sigma* = 0: the branch of steady states is the homogeneous sphere's g_plus(mu), stable, ending at
the fold mu_collapse = -5 chi/54 - c_hat where it meets the unstable g_minus(mu). sigma* = 0.15
(the paper's Fig. 6 parameters): the centre is resorbed and the steady-state system singular there;
with the resorbed cells frozen the branch ends at a *local* fold (the innermost living cell
collapses), which the tests document as measured.
"""

import math

import numpy as np
import pytest

from analysis.phase.fold import collapse_fold
from analysis.reduced.fixed_points import fixed_points
from analysis.reduced.model import ReducedModel, log_slope
from analysis.reduced.regions import regions
from spheroid.model.discretization import Discretization, Grid
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from spheroid.steady.continuation import _Continuation, continue_branch
from spheroid.steady.newton import solve_steady
from spheroid.steady.system import SteadySystem, linear_stability
from symbolic.errors import ParameterError

MODEL = ReducedModel("sphere", kappa=1.0, load=-1.0)


def _boundaries(chi):
    d = regions(MODEL, [chi])
    return float(d.mu_collapse[0]), float(d.mu_unbounded[0])


def _sigma0(chi, mu):
    return SpheroidParameters(mu=mu, chi=chi, sigma=0.0, kappa=1.0, load=-1.0)


def _end_state(params, n):
    run = simulate(params, n=n, t_end=500.0)
    assert run.outcome == "size_control"
    disc = Discretization(Grid(n), params)
    return run, disc, disc.combine(run.y[-1], run.z[-1])


@pytest.fixture(scope="module")
def fig6_n25():
    """The paper's Fig. 6 parameters (sigma* = 0.15, mu* = 2, chi = 6.5, kappa = 1,
    p_ext = -1), unregularised, N = 25: one resorbed cell at the centre."""
    return _end_state(SpheroidParameters(), 25)


# ---------------------------------------------------------------------- building blocks
def test_dphi_dmu_is_the_mu_derivative_of_the_residual():
    params = SpheroidParameters(mu=1.3, chi=6.5, sigma=0.15, core_radius=0.1)
    disc = Discretization(Grid(8), params)
    y = np.concatenate((np.linspace(0.1, 0.3, 8), np.linspace(0.2, -0.1, 8)))
    x = disc.combine(y, disc.uniform_guess(y, 0.8))
    system = SteadySystem(disc)
    h = 1e-6
    numeric = (system.evaluate(x, 1.3 + h).phi - system.evaluate(x, 1.3 - h).phi) / (2 * h)
    np.testing.assert_allclose(system.dphi_dmu(system.evaluate(x, 1.3)), numeric, atol=1e-8)


def test_bordered_block_elimination_solves_the_augmented_system(rng):
    params = _sigma0(6.5, 1.0)
    disc = Discretization(Grid(8), params)
    y = np.full(16, 0.1)
    x = disc.combine(y, disc.uniform_guess(y, 0.9))
    system = SteadySystem(disc)
    cont = _Continuation(system, 1e-10, 8, 0.5, False)
    ev = system.evaluate(x, 1.0)
    ab, lu, p = cont.linear_parts(ev)
    size = system.size
    full = np.zeros((size, size))
    for row in range(ab.shape[0]):
        offset = 5 - row
        for col in range(max(0, offset), min(size, size + offset)):
            full[col - offset, col] = ab[row, col]
    v = rng.standard_normal(size)
    np.testing.assert_allclose(system.matvec(ab, v), full @ v, atol=1e-12)
    c, d = rng.standard_normal(size), 0.3
    f, g = rng.standard_normal(size), 0.7
    u, w = cont.bordered(lu, ab, p, c, d, f, g)
    augmented = np.block([[full, p[:, None]], [c[None, :], np.array([[d]])]])
    expected = np.linalg.solve(augmented, np.append(f, g))
    np.testing.assert_allclose(np.append(u, w), expected, rtol=1e-9, atol=1e-10)


def test_bad_input_is_rejected():
    disc = Discretization(Grid(8), _sigma0(6.5, 1.0))
    with pytest.raises(ParameterError, match="`x0`"):
        solve_steady(disc, np.zeros(5))
    with pytest.raises(ParameterError, match="`mu_stop`"):
        continue_branch(disc, np.zeros(32), 1.0, 1.0)


# ---------------------------------------------------------------------- sigma* = 0
@pytest.mark.parametrize("chi", [2.0, 6.5])
def test_fold_is_the_analytic_collapse_boundary(chi):
    """(a) The continuation's fold equals mu_collapse = -5 chi/54 - c_hat (measured ~1e-11)."""
    mu_collapse, mu_unbounded = _boundaries(chi)
    result = collapse_fold(_sigma0(chi, 0.5 * (mu_collapse + mu_unbounded)), 16)
    assert result.found and result.status == "fold" and result.kind == "global"
    assert result.mu_collapse == pytest.approx(mu_collapse, abs=1e-8)
    assert result.fold_participation > 0.99  # the uniform mode
    assert result.after_fold_max_real > 0  # past the fold: unstable
    assert result.start.stable


@pytest.mark.parametrize("chi", [2.0, 6.5])
def test_branch_is_g_plus_stable_then_g_minus_unstable(chi):
    """(a, b) Every branch point is uniform and isotropic, with |G| = g_plus(mu) (stable, the
    largest eigenvalue negative) before the fold and g_minus(mu) (unstable) after it; the
    spectrum of (S2) contains the uniform mode 3 chi g h'(g) of the reduced model."""
    mu_collapse, mu_unbounded = _boundaries(chi)
    mu0 = 0.5 * (mu_collapse + mu_unbounded)
    n = 16
    _, disc, x_run = _end_state(_sigma0(chi, mu0), n)
    # the branch starts from the uniform steady state: the run's end state made uniform (it is
    # uniform only to the integrator's round-off, about 1e-10) and refined by Newton, so that
    # the test measures what the continuation does to uniformity, not what the run left
    y, z = disc.split(x_run)
    y = np.concatenate((np.full(n, y[:n].mean()), np.full(n, y[n:].mean())))
    start = solve_steady(disc, disc.combine(y, disc.uniform_guess(y, math.exp(z[0::2].mean()))),
                         mu0, raise_on_failure=True)
    x0 = start.x
    branch = continue_branch(disc, x0, mu0, mu_collapse - 5.0, steps_after_fold=3)
    assert branch.status == "fold" and branch.fold_found
    assert branch.mu_fold == pytest.approx(mu_collapse, abs=1e-8)
    before = branch.points[: branch.fold_index]
    after = branch.points[branch.fold_index + 1:]
    assert len(before) >= 4 and len(after) == 4
    system = SteadySystem(disc)
    for point in branch.points:
        log_g = point.x[0::4] + 2 * point.x[1::4]
        assert np.ptp(log_g) < 1e-9 and np.max(np.abs(point.x[0::4] - point.x[1::4])) < 1e-9
        assert point.residual < 1e-10
    for point in before:
        fp = fixed_points(MODEL, chi, point.mu)
        assert math.exp(point.mean_log_g) == pytest.approx(fp.final_size, rel=1e-8)
        assert point.stable and point.max_real < 0 and point.t_mu < 0
        ev = system.evaluate(point.x, point.mu)
        eig = linear_stability(system.at(point.mu), ev.lin, system.living)[0]
        uniform = 3 * log_slope(point.mean_log_g, chi)
        assert np.min(np.abs(eig - uniform)) < 1e-7
    for point in after:
        fp = fixed_points(MODEL, chi, point.mu)
        assert math.exp(point.mean_log_g) == pytest.approx(fp.collapse_threshold, rel=1e-8)
        assert not point.stable and point.max_real > 0 and point.t_mu > 0
    assert branch.solves <= 2 * branch.newton_iterations + 2 * branch.factorizations + 10


def test_steady_state_from_a_run_reproduces_it():
    """(c) Newton from the end state of a run: residual at round-off, the state and volume of the
    run, stable."""
    run, disc, x0 = _end_state(_sigma0(6.5, 2.0), 16)
    steady = solve_steady(disc, x0)
    assert steady.converged and steady.status == "converged" and steady.iterations <= 3
    assert steady.residual < 1e-10
    assert np.max(np.abs(steady.x - x0)) < 1e-5  # run declared steady at rates < 1e-6
    assert steady.volume == pytest.approx(float(np.exp(3 * run.z[-1, -1])), rel=1e-5)
    assert steady.stable and steady.max_real < 0
    fp = fixed_points(MODEL, 6.5, 2.0)
    np.testing.assert_allclose(steady.det_g, fp.final_size, rtol=1e-10)


def test_regularised_centre_needs_no_freezing():
    """core_radius = 0.1, N = 50: no resorbed cell, Newton converges from the run's end state."""
    params = SpheroidParameters(core_radius=0.1)
    _, disc, x0 = _end_state(params, 50)
    steady = solve_steady(disc, x0)
    assert steady.converged and not np.any(steady.resorbed)
    assert steady.residual < 1e-10 and np.max(np.abs(steady.x - x0)) < 1e-4
    assert steady.stable


# ---------------------------------------------------------------------- sigma* = 0.15
def test_resorbed_centre_makes_the_steady_system_singular(fig6_n25):
    """(d) Unregularised sigma* = 0.15, N = 25: cell 0 is parked at the resorption floor; the
    steady-state system is singular there (zero pivot, zero eigenvalue of (S2)) and the solve
    says so instead of forcing a root."""
    _, disc, x0 = fig6_n25
    steady = solve_steady(disc, x0)
    assert not steady.converged and steady.status == "singular"
    assert list(np.flatnonzero(steady.resorbed)) == [0]
    assert "resorbed" in steady.message and "freeze_resorbed" in steady.message
    assert steady.smallest_pivot < 1e-12
    assert abs(steady.max_real) < 1e-10  # measured 2.5e-17: a neutral direction
    assert steady.stable is None
    branch = continue_branch(disc, x0, 2.0, 0.0)
    assert branch.status == "singular" and not branch.points
    fold = collapse_fold(SpheroidParameters(), 25)
    assert not fold.found and fold.status == "singular" and fold.mu_collapse is None


def test_frozen_resorbed_cells_give_a_stable_steady_state(fig6_n25):
    run, disc, x0 = fig6_n25
    steady = solve_steady(disc, x0, freeze_resorbed=True)
    assert steady.converged and steady.residual < 1e-10
    assert list(np.flatnonzero(steady.frozen)) == [0]
    assert steady.log_g[0] == pytest.approx(disc.log_floor, abs=1e-12)
    assert steady.volume == pytest.approx(float(np.exp(3 * run.z[-1, -1])), rel=1e-6)
    assert steady.stable and steady.max_real < -0.1  # measured -0.266


def test_sigma_015_branch_ends_at_a_local_fold(fig6_n25):
    """(d) With the resorbed cell frozen, the branch from mu* = 2 ends at a local fold
    (measured mu = 1.66206 at N = 25, null vector in the central cells), not at the collapse
    boundary; runs on either side confirm that one more cell is resorbed below it."""
    result = collapse_fold(SpheroidParameters(), 25, freeze_resorbed=True)
    assert result.status == "local_fold" and not result.found and result.mu_collapse is None
    assert result.kind == "local" and "not the collapse boundary" in result.message
    assert result.mu_fold == pytest.approx(1.662062503, abs=1e-6)
    assert result.fold_participation < 0.2 and result.fold_mode_radius < 0.2
    assert result.after_fold_max_real > 0
    for offset, cells in ((0.01, 1), (-0.01, 2)):
        run = simulate(SpheroidParameters(mu=result.mu_fold + offset), n=25, t_end=500.0,
                       max_records=4)
        assert run.outcome == "size_control" and run.profiles().resorbed_cells == cells


def test_follow_front_resorbs_one_cell_per_local_fold():
    """follow_front: each local fold hands over to a branch with one more resorbed cell, at a
    lower mu (two stages here; the full cascade is the slow test below). At N = 16 the core
    radius 0.1 lies inside the first cell, which is resorbed at mu* = 2 already."""
    result = collapse_fold(SpheroidParameters(core_radius=0.1), 16, follow_front=True,
                           max_stages=2)
    assert result.status == "front_undecided" and not result.found
    frozen = [stage.frozen_cells for stage in result.stages]
    mus = [stage.mu_fold for stage in result.stages]
    assert frozen == [1, 2, 3] and all(np.diff(mus) < 0)
    assert result.stages[0].mu_fold == pytest.approx(1.429425196, abs=1e-6)


@pytest.mark.slow
def test_follow_front_runs_through_the_body():
    """The quasi-static front (slowly decreasing mu) passes N local folds; the last, the fold of
    the outermost cell alone, is at mu = 0.167217 (measured at N = 16, 25, 50, with and without
    the core), below the bisection's 0.2121 (N = 50; a run from g0 = 1 at fixed mu): between
    the two a one-cell living shell and total collapse are both stable."""
    params = SpheroidParameters(core_radius=0.1)
    result = collapse_fold(params, 16, follow_front=True)
    assert result.found and result.status == "fold"
    assert len(result.stages) == 15 and result.stages[-1].frozen_cells == 15
    assert result.mu_collapse == pytest.approx(0.1672172, abs=1e-6)
    # bistability: on the last branch, above its fold, a one-cell shell is a stable steady
    # state, while the run from g0 = 1 at the same mu collapses
    last = result.branches[-1]
    point = min((p for p in last.points if p.t_mu < 0 and p.mu > 0.18), key=lambda p: p.mu)
    disc = Discretization(Grid(16), params)
    steady = solve_steady(disc, point.x, point.mu, freeze_resorbed=True)
    assert steady.converged and steady.stable and int(np.sum(~steady.frozen)) == 1
    run = simulate(SpheroidParameters(mu=point.mu, core_radius=0.1), n=16, t_end=2000.0,
                   max_records=4)
    assert run.outcome == "collapse"
