"""A fold of the elastic equilibrium and the state the body snaps to.

At ``kappa = 1000, sigma* = 0.6`` (Fig. 6 otherwise, N = 25) the branch of equilibria that the
run follows ends at ``t* = 6.1012``: a resorbed core (13 cells at the resorption floor,
``|A| = 0.27``) is pressed by the living shell, the Jacobian of the force balances becomes
singular, and past ``t*`` Newton's method from the branch fails. The equilibrium exists (the
discrete energy is coercive); it is the core crushed to ``|A| ~ 1e-6`` with the shell unchanged.
These tests check that the solver finds it, and check it independently: plain Newton from a
start with a crushed core (no relaxation) converges to the same state, which is a strict local
minimum of the discrete energy (positive definite Hessian).
"""

import math

import numpy as np
import pytest

from analysis.studies.elastic_folds import energy_gradient, first_fold, former_failures
from spheroid.model.discretization import LOG3, Discretization, Grid
from spheroid.model.elastic import EquilibriumSolver
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic import _generated as gen
from symbolic.errors import SolverError

PARAMS = SpheroidParameters(sigma=0.6, kappa=1000.0)
N = 25
#: just before the fold (the run of the stability map detours at t = 6.10122)
T_BRANCH_END = 6.1012


@pytest.fixture(scope="module")
def fold():
    """``(disc, y, z, y_past)``: the last state on the branch and a growth state past the fold."""
    run = simulate(PARAMS, n=N, t_end=T_BRANCH_END)
    assert run.stats.fallback_at is None and run.t_final == pytest.approx(T_BRANCH_END)
    disc = Discretization(Grid(N), PARAMS)
    y, z = run.y[-1], run.z[-1]
    rates = disc.rates(disc.linearize(y, z))
    return disc, y, z, y + 1e-4 * rates


def _smallest_singular_value(disc, y, z):
    lin = disc.linearize(y, z)
    _, scale = disc.residual_and_scale(lin)
    return np.linalg.svd(disc.jacobian_dense(lin) / scale[:, None], compute_uv=False)[-1]


def _z_from_q(disc, y, q):
    """The elastic state with ``log|A| = q``: node radii from the kinematic recurrence."""
    log_v = q + y[: disc.n] + 2.0 * y[disc.n:] + disc.log_volumes
    z = np.empty(2 * disc.n)
    z[0::2], z[1::2] = q, np.logaddexp.accumulate(LOG3 + log_v) / 3.0
    return z


def _energy(disc, y, q):
    """The discrete energy ``Pi`` of :mod:`spheroid.model.discretization` from the generated ``W_el``."""
    lin = disc.linearize(y, _z_from_q(disc, y, q))
    w = gen.cell_elastic_energy(lin.q, lin.b, disc.params.kappa)
    return float(np.sum(w * np.exp(lin.log_g + disc.log_volumes))
                 - disc.load * math.exp(3.0 * lin.rho[-1]) / 3.0)


def test_the_branch_ends_at_a_fold(fold):
    """The smallest singular value of the scaled Jacobian falls by more than 100 (measured: 600)
    between t = 6.0 and t*, and Newton from the branch fails just past it."""
    disc, y, z, y_past = fold
    earlier = simulate(PARAMS, n=N, t_end=6.0)
    assert _smallest_singular_value(disc, y, z) < 1e-2 * _smallest_singular_value(
        disc, earlier.y[-1], earlier.z[-1])
    with pytest.raises(SolverError):
        EquilibriumSolver(disc)._newton(y_past, z)


def test_force_balances_are_theenergy_gradient(fold, rng):
    """The relaxation descends the energy only if ``E_j = dPi/dr_j``: check the chain rule
    against central differences of ``Pi`` at a perturbed shell state."""
    disc, y, z, _ = fold
    q = z[0::2] + 0.01 * rng.standard_normal(N)
    shell = np.arange(13, N)  # the living cells: the core's energy is below round-off of Pi
    step = 1e-6
    numeric = [(_energy(disc, y, q + step * e) - _energy(disc, y, q - step * e)) / (2 * step)
               for e in np.eye(N)[shell]]
    np.testing.assert_allclose(energy_gradient(disc, y, q)[shell], numeric, rtol=1e-6)


def test_solver_finds_the_snapped_state_and_it_is_a_stable_equilibrium(fold):
    disc, y, z, y_past = fold
    solver = EquilibriumSolver(disc)
    snapped = solver.solve(y_past, z, y)
    lin = snapped.lin
    res, scale = disc.residual_and_scale(lin)
    assert np.max(np.abs(res / scale)) <= solver.residual_tol
    core = lin.log_g < math.log(1e-6)
    assert core.sum() == 13 and np.all(lin.q[core] < -10)  # the core is crushed ...
    np.testing.assert_allclose(lin.q[~core], z[0::2][~core], atol=1e-5)  # ... the shell is not
    # independent route: plain Newton from a crushed core converges to the same state
    start = z[0::2].copy()
    start[core] = -20.0
    direct = EquilibriumSolver(disc)._newton(y_past, _z_from_q(disc, y_past, start))
    np.testing.assert_allclose(direct.z, snapped.z, atol=1e-8)
    # a strict local minimum: the energy Hessian (differences of the exact gradient) is
    # positive definite, in the scaling of each cell's mass
    q = snapped.z[0::2]
    step = 1e-6
    hess = np.array([(energy_gradient(disc, y_past, q + step * e)
                      - energy_gradient(disc, y_past, q - step * e)) / (2 * step)
                     for e in np.eye(N)]).T
    mass = np.sqrt(np.exp(lin.log_g + disc.log_volumes))
    scaled = hess / np.outer(mass, mass)
    eigenvalues = np.linalg.eigvalsh(0.5 * (scaled + scaled.T))
    assert eigenvalues.min() > 1e-6 * eigenvalues.max()


@pytest.mark.slow
@pytest.mark.parametrize("name, params", former_failures(), ids=[n for n, _ in former_failures()])
def test_each_former_solver_failure_is_a_fold_past_which_the_body_snaps(name, params):
    """The seven cells of the stability map that ended in a solver failure: each run is decided;
    its first detour is a fold (the singular value falls by more than 5), Newton from the
    branch fails past it, the solver's state past it is reached by plain Newton from an
    independent start and is a strict local minimum of the energy; the living cells barely move
    (docs/stability_map.md, "Folds of the elastic equilibrium")."""
    fold = first_fold(params)
    assert fold["outcome"] in ("collapse", "size_control", "unbounded"), fold["reason"]
    assert fold["fold"] and fold["branch_ends"]
    assert fold["singular_value"] < 0.2 * fold["singular_value_earlier"]
    assert fold["newton_fails_past_it"]
    assert True in fold["independent_starts"] and False not in fold["independent_starts"]
    assert fold["hessian_ratio"] > 0
    assert fold["max_dq_living"] < 1e-3 and abs(fold["volume_jump"]) < 1e-2


@pytest.mark.slow
def test_a_tension_near_its_limit_snaps_to_the_far_branch():
    """kappa = 1e-3, 0.99 x the tension limit, sigma* = 0.15: past the fold the relaxation ends
    on the far branch of the load curve (the edge cell within a factor 2 of the homogeneous
    sphere's far root, far beyond its fold), a local minimum of the energy; the run says
    "tension limit passed"."""
    _, params = former_failures(new_cells=True)[0]
    fold = first_fold(params)
    assert fold["outcome"] == "undecided" and "tension limit passed" in fold["reason"]
    near, far = fold["homogeneous_roots"]
    assert near < 5.427 < 0.5 * far < fold["max_det_a"] < 2.0 * far
    assert fold["hessian_ratio"] > 0 and fold["newton_fails_past_it"]
