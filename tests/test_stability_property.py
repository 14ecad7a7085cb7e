"""Property over the whole parameter box of the stability map: every run of the spheroid ends
decided, or undecided for a documented reason (:data:`analysis.phase.stability_map.UNDECIDED_REASONS`:
its end time or its step limit, never a solver failure), within its step budget, with finite
numbers; a tension beyond the homogeneous sphere's limit is the one project error, and it is
refused before any step.

The box: ``mu*`` from 5 below the analytic ``sigma* = 0`` collapse line to 5 above the unbounded
one, ``chi`` in ``[0, 100]``, ``sigma*`` in ``[-0.6, 0.6]``, ``kappa`` in ``[1e-3, 1e4]``
(log-uniform), ``p_ext`` from ``-10`` to the tension limit, the paper's model or the well-posed
one (``growth_gradient`` with ``N ell >= 10``), resorption floors from ``1e-9`` to ``1e-1``,
``t_end`` up to ``1e6``. The default run draws a few examples on coarse grids with a small step
budget (seconds); ``pytest -m slow`` draws many more, on grids up to ``N = 50``.
"""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.phase.stability_map import (
    UNDECIDED_REASONS,
    MapCell,
    analytic_boundaries,
    reason_kind,
    run_cell,
    tension_limit,
)

pytestmark = pytest.mark.usefixtures("compiled_kernels")

NUMBERS = ("t_final", "volume_ratio", "resorbed_fraction", "hoop_stress_edge",
           "radial_stress_centre", "min_det_g", "max_det_g")


@st.composite
def cells(draw, *, n_max: int, max_steps: int):
    kappa = 10.0 ** draw(st.floats(-3.0, 4.0))
    chi = draw(st.floats(0.0, 100.0))
    sigma = draw(st.floats(-0.6, 0.6))
    limit = min(0.3, tension_limit(kappa))  # 0.3: the maps' tension where there is no limit
    load = draw(st.floats(-10.0, limit * 0.99))
    lo, hi = analytic_boundaries(chi, kappa, load)
    mu = draw(st.floats(lo - 5.0, hi + 5.0))
    n = draw(st.integers(8, n_max))
    ell = draw(st.one_of(st.just(0.0), st.floats(10.0 / n, 0.4))) if n >= 25 else 0.0
    floor = 10.0 ** draw(st.floats(-9.0, -1.0))
    t_end = 10.0 ** draw(st.floats(0.0, 6.0))
    return MapCell.of(mu=mu, chi=chi, sigma=sigma, kappa=kappa, load=load, growth_gradient=ell,
                   necrotic_floor=floor, n=n, t_end=t_end, max_steps=max_steps)


def _check(cell):
    result = run_cell(cell)
    assert result["finite"], result["nonfinite"]
    assert result["outcome"] != "error", result["reason"]
    assert 0 < result["steps"] <= cell.max_steps
    if not result["decided"]:
        assert reason_kind(result["reason"]) in UNDECIDED_REASONS, result["reason"]
    for name in NUMBERS:
        assert math.isfinite(result[name]), name


@settings(max_examples=10, deadline=None)
@given(cells(n_max=30, max_steps=1500))
def test_every_run_in_the_box_ends_decided_or_for_a_documented_reason(cell):
    _check(cell)


@pytest.mark.slow
@settings(max_examples=60, deadline=None)
@given(cells(n_max=50, max_steps=20_000))
def test_every_run_in_the_box_ends_decided_or_for_a_documented_reason_wide(cell):
    _check(cell)


def test_a_tension_beyond_the_limit_is_refused_before_any_step():
    kappa = 1e-3
    result = run_cell(MapCell.of(mu=2.0, chi=6.5, sigma=0.15, kappa=kappa,
                              load=1.01 * tension_limit(kappa)))
    assert result["outcome"] == "error" and result["error_type"] == "NoEquilibriumError"
    assert "`load`" in result["error"] and result["steps"] is None
