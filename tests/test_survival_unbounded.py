"""The survival line where it meets the unbounded line, and the two mechanisms that left the
runs beside it undecided (a crushed shell counted as living, a discontinuous damping of dead
cells): sigma* = -0.4 (paper, Fig. 7C)."""

import math

import numpy as np
import pytest

import analysis.phase.boundary as boundary
from analysis.phase.boundary import STRATEGIES, BoundaryProblem, RunRecord, find_boundary
from spheroid.model.discretization import Discretization, Grid
from spheroid.integrate.outcome import OutcomeOptions, classify_state
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate


def _survival_check(lo, hi):
    assert lo.mu < hi.mu
    assert not boundary._is_upper("survival", lo) and boundary._is_upper("survival", hi)


def test_survival_line_is_the_unbounded_line_small_grid():
    """sigma* = -0.4, chi = 0.5, N = 8: below the unbounded line every bounded state has all
    but the central cell resorbed, so the survival line is the unbounded line; the search says
    so (converged) and its bracket is a verified survival bracket that meets the unbounded
    line's."""
    problem = BoundaryProblem.of(chi=0.5, sigma=-0.4, n=8)
    tol = 1e-2
    survival = find_boundary(problem, "survival", tol=tol, check=_survival_check)
    unbounded = find_boundary(problem, "unbounded", tol=tol)
    assert survival.status == unbounded.status == "converged", survival.reason
    assert "the survival line is the unbounded line" in survival.reason
    lo, hi = survival.bracket
    assert hi - lo <= tol
    lower = boundary.classify(problem, lo)
    upper = boundary.classify(problem, hi)
    assert lower.outcome == "size_control" and lower.resorbed_fraction > 0.5
    assert upper.outcome == "unbounded"
    u_lo, u_hi = unbounded.bracket
    assert lo < u_hi and u_lo < hi  # the two brackets overlap


def _fake_classify(mu_u, survivors):
    """Synthetic outcomes: unbounded above ``mu_u`` (undecided within 1e-5 of it), collapse
    below 0, bounded in between, with at most half resorbed in ``survivors`` (an interval)."""
    def classify(problem, mu, cache=None):
        if abs(mu - mu_u) < 1e-5:
            outcome, reason = "undecided", "end time t_end = 500 reached"
        elif mu > mu_u:
            outcome, reason = "unbounded", "volume rose above 10000 V0"
        elif mu < 0.0:
            outcome, reason = "collapse", "every cell is resorbed"
        else:
            outcome, reason = "size_control", "steady"
        alive = survivors[0] <= mu < survivors[1]
        fraction = 1.0 if outcome == "collapse" else (0.1 if alive else 0.99)
        return RunRecord(mu=float(mu), outcome=outcome, t_final=100.0, t_end=500.0,
                         reason=reason, volume_ratio=2.0, resorbed_fraction=fraction,
                         resorbed_region="shell", seconds=0.0)
    return classify


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_no_bounded_survivor_gives_the_unbounded_line(monkeypatch, strategy):
    """Logic on synthetic outcomes: no bounded state keeps half of the body, unbounded growth
    above mu_u = 1.3; the survival search ends on the unbounded line, never runs the
    undecidable line itself twice, and reports why."""
    monkeypatch.setattr(boundary, "classify", _fake_classify(1.3, (9.0, 9.0)))
    problem = BoundaryProblem.of(chi=1.0, sigma=-0.4, n=8)
    point = find_boundary(problem, "survival", tol=1e-3, strategy=strategy,
                          check=_survival_check)
    assert point.status == "converged", point.reason
    assert "the survival line is the unbounded line" in point.reason
    lo, hi = point.bracket
    assert lo < 1.3 < hi and hi - lo <= 1e-3


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_a_bounded_survivor_below_the_unbounded_line_is_found(monkeypatch, strategy):
    """Logic on synthetic outcomes: bounded states with at most half resorbed from mu* = 0.7 up
    to the unbounded line 1.3; the survival search goes on below the unbounded line and finds
    0.7."""
    monkeypatch.setattr(boundary, "classify", _fake_classify(1.3, (0.7, 1.3)))
    problem = BoundaryProblem.of(chi=1.0, sigma=-0.4, n=8)
    point = find_boundary(problem, "survival", tol=1e-3, strategy=strategy,
                          check=_survival_check)
    assert point.status == "converged", point.reason
    assert "unbounded line" not in point.reason
    lo, hi = point.bracket
    assert lo < 0.7 <= hi and hi - lo <= 1e-3


def test_a_stretched_dead_shell_does_not_block_the_certain_growth_test():
    """A living core certain to grow inside a crushed shell (|G| ~ 1e-8) that the core
    stretches tangentially at a constant volume (rates -0.008, +0.004: d log|G|/dt = 0): the
    shell is resorbed, so growth is certain (before, its positive hoop rate made it living and
    the run went on until the shell's thickness was below round-off)."""
    n = 6
    log_g = np.full(n, -18.2)
    log_g[0] = 5.0
    rates = np.tile(np.array([[-0.008], [0.004]]), (1, n))
    rates[:, 0] = 0.004
    asymptotic = rates.copy()
    verdict = classify_state(100.0, rates, log_g, asymptotic, OutcomeOptions())
    assert verdict.outcome == "unbounded"
    assert list(verdict.resorbed) == [False] + [True] * (n - 1)
    # a small cell whose volume grows faster than steady_rate is living: nothing decided
    rates[:, 1] = (0.004, 0.004)
    verdict = classify_state(100.0, rates, log_g, asymptotic, OutcomeOptions())
    assert verdict.outcome is None and not verdict.resorbed[1]


def test_the_compiled_pre_test_lets_the_stretched_shell_verdict_through():
    """:func:`spheroid.kernels.dae_compiled._may_be_terminal` must not rule out a verdict that
    :func:`classify_state` reaches: the same state as above in the kernel's layout."""
    dae_compiled = pytest.importorskip("spheroid.kernels.dae_compiled")
    n = 6
    x = np.zeros(4 * n)
    phi = np.zeros(4 * n)
    x[0::4] = -6.1  # lR + 2 lT = -18.3 in the shell
    x[1::4] = -6.1
    x[0], x[1] = 1.0, 2.0  # log|G| = 5 at the centre
    phi[0::4], phi[1::4] = -0.008, 0.004
    phi[0], phi[1] = 0.004, 0.004
    options = OutcomeOptions()
    thresholds = np.array([-np.inf, math.log(options.unbounded_volume),
                           math.log(options.certain_growth_size), options.steady_rate,
                           math.log(options.resorbed_size)])
    assert dae_compiled._may_be_terminal(x, phi, 0.0, thresholds, 0.5)


def test_deviatoric_damping_does_not_switch_with_the_volumetric_rate():
    """f_d depends on |G| only: the same for a shrinking (damped, factor < 1) and a regrowing
    (factor = 1) cell, so the rates are continuous where the volumetric rate changes sign."""
    disc = Discretization(Grid(8), SpheroidParameters(mu=0.0, chi=9.0, sigma=-0.4))
    log_g = disc.log_floor + disc.floor_width * np.linspace(0.0, 1.2, 13)
    shrinking = disc.deviatoric_factor(log_g, np.full(13, 0.5))
    growing = disc.deviatoric_factor(log_g, np.ones(13))
    np.testing.assert_array_equal(shrinking[0], growing[0])
    np.testing.assert_array_equal(shrinking[1], growing[1])
    assert growing[0][0] == 0.0 and growing[0][-1] == 1.0


@pytest.mark.parametrize("kernels", ["auto", "numpy"])
def test_a_dead_cell_at_a_zero_volumetric_rate_does_not_stall_the_integrator(kernels):
    """sigma* = -0.4, chi = 9, N = 50, mu* = -0.344305 (a Fig. 7C collapse bracket): the cell
    next to the last living one sits in the damping band with a volumetric rate of -1e-10;
    with the deviatoric damping switched by its sign the run took steps of 1e-10 at t = 4.0886
    until the step limit (200000). Now it reaches the steady state in a few hundred steps."""
    params = SpheroidParameters(mu=-0.344305, chi=9.0, sigma=-0.4, kappa=1.0, load=-1.0)
    run = simulate(params, n=50, t_end=500.0, max_steps=5000, kernels=kernels, max_records=4)
    assert run.outcome == "size_control", run.reason
    assert run.stats.steps < 2000


def test_growth_from_the_central_cell_alone_is_decided_unbounded():
    """sigma* = -0.4, chi = 0.5, N = 25, mu* = 1.0844 (just above the unbounded line): only the
    central cell lives and grows; the run ends unbounded by the certain-growth test (before: a
    solver failure at t = 421 once the core's |G| was e^36 times the shell's)."""
    params = SpheroidParameters(mu=1.0844, chi=0.5, sigma=-0.4, kappa=1.0, load=-1.0)
    run = simulate(params, n=25, t_end=500.0, max_records=4)
    assert run.outcome == "unbounded", run.reason
    assert "infimum of the growth penalty" in run.reason
    assert run.profiles().resorbed_fraction > 0.99
