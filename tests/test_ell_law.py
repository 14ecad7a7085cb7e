"""The ell-law of the well-posed model's collapse line: the derivation as identities
(:mod:`symbolic.ell_law`) and the fit of :mod:`analysis.studies.ell_law`."""

import math

import numpy as np
import pytest
import sympy as sp

from analysis.studies.ell_law import FIT_ELL_MAX, fit_law, grid_for, table
from symbolic import ell_law
from symbolic.model import chi, kappa, sigma


def test_slope_is_the_centre_exponent_in_the_initial_radius():
    assert sp.simplify(ell_law.law_slope_expression() - 3 * sigma / (1 - sigma)) == 0
    assert sp.simplify(ell_law.radius_exponent() - 1 / (1 - sigma)) == 0
    assert ell_law.law_slope(0.15) == pytest.approx(0.45 / 0.85)
    assert ell_law.law_slope(-0.4) == 0.0 and ell_law.law_slope(0.0) == 0.0


def test_the_centre_keeps_a_finite_growth_volume():
    """The assumption of the mass balance: ``|G| = gamma_R gamma_theta^2`` has exponent 0."""
    gamma_r, gamma_theta, det = ell_law.growth_exponents()
    assert sp.simplify(det) == 0
    assert sp.simplify(gamma_r + 2 * sigma / (1 - sigma)) == 0


def test_offset_closed_part_and_the_tension_centre():
    expected = sigma / 2 - (1 - kappa) / 2 - sp.Rational(5, 54) * chi
    assert sp.simplify(ell_law.offset_closed_part() - expected) == 0
    assert ell_law.tension_centre_exponent() == 0


def test_fit_recovers_a_synthetic_law_and_reports_residuals():
    ells = np.array([0.4, 0.2, 0.1, 0.05, 0.025])
    lines = 0.3 + 0.5 * np.log(1 / ells)
    free = fit_law(0.15, 6.5, ells, lines, fitted=True)
    assert free.slope == pytest.approx(0.5) and free.offset == pytest.approx(0.3)
    assert free.max_residual < 1e-12 and len(free.residuals) == 3  # ell <= FIT_ELL_MAX only
    closed = fit_law(0.15, 6.5, ells, lines)
    assert closed.slope == pytest.approx(ell_law.law_slope(0.15))
    assert closed.max_residual > 0.01
    assert FIT_ELL_MAX == 0.1


def test_grid_rule_and_table():
    assert [grid_for(e) for e in (0.4, 0.1, 0.05, 0.00625)] == [50, 100, 200, 1600]
    rows = [{"sigma": 0.15, "chi": 6.5, "ell": e, "n": grid_for(e), "status": "converged",
             "mu": 0.2 + 0.47 * math.log(1 / e), "bracket": [0.0, 1.0], "runs": 1,
             "seconds": 0.0} for e in (0.1, 0.05, 0.025)]
    text = table(rows)
    assert "| 0.15, 6.5 | 0.05 | 200 |" in text and "0.4700" in text
