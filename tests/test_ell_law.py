"""The ell-law of the well-posed model's collapse line: the derivation as identities
(:mod:`symbolic.ell_law`) and the laws of :mod:`analysis.studies.ell_law`."""

import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.studies.ell_law import FIT_ELL_MAX, fit_laws, grid_for, measured_exponents, table
from symbolic import ell_law
from symbolic.centre import J, radial_rate_limit, w
from symbolic.errors import ParameterError
from symbolic.model import mu, sigma


def test_asymptotic_slope_is_the_centre_exponent_in_the_initial_radius():
    assert sp.simplify(ell_law.law_slope_expression() - 3 * sigma / (1 - sigma)) == 0
    assert sp.simplify(ell_law.radius_exponent() - 1 / (1 - sigma)) == 0
    assert ell_law.law_slope(0.15) == pytest.approx(0.45 / 0.85)
    assert ell_law.law_slope(-0.4) == 0.0 and ell_law.law_slope(0.0) == 0.0


def test_the_centre_keeps_a_finite_growth_volume():
    """The assumption of the mass balance: ``|G| = gamma_R gamma_theta^2`` has exponent 0."""
    gamma_r, gamma_theta, det = ell_law.growth_exponents()
    assert sp.simplify(det) == 0
    assert sp.simplify(gamma_r + 2 * sigma / (1 - sigma)) == 0


def test_centre_potential_tends_to_the_centre_rate_limit():
    """``phi - log J`` at ``J -> 0`` on the branch is :func:`symbolic.centre.radial_rate_limit`
    without ``mu*``: the two derivations of the centre's rate agree."""
    phi = ell_law.centre_potential().subs(w, sp.Rational(3, 2) * sigma)
    limit = sp.limit(phi - sp.log(J), J, 0)
    assert sp.simplify(limit - (radial_rate_limit() - mu)) == 0
    assert ell_law.tension_centre_exponent() == 0


@settings(max_examples=40, deadline=None)
@given(s=st.floats(-0.9, 0.9), j=st.floats(1e-6, 2.0))
def test_branch_hoop_is_the_positive_root_of_the_steady_cubic(s, j):
    hoop = ell_law.branch_hoop(j, s)
    assert hoop > 0
    assert hoop**3 - 1.5 * s * hoop**2 == pytest.approx(j**2, rel=1e-9, abs=1e-14)


@settings(max_examples=20, deadline=None)
@given(s=st.floats(0.02, 0.6))
def test_finite_centre_slope_tends_to_the_asymptote(s):
    law = ell_law.CentreLaw(s)
    assert law.slope(1e-9) == pytest.approx(ell_law.law_slope(s), rel=1e-6)
    assert law.exponent(1e-9) == pytest.approx(ell_law.law_slope(s), rel=1e-6)


def test_centre_law_is_its_slope_integrated():
    """``d mu*_c / d ln(1/ell)`` of the parametric law (finite difference) is ``S(J_c)``, and a
    law taken from one state goes through that state."""
    law = ell_law.CentreLaw(0.15).constants_from([(0.1, 0.527, 0.344)])
    assert law(0.1) == pytest.approx(0.527, abs=1e-12)
    assert law.centre_j(0.1) == pytest.approx(0.344, rel=1e-10)
    for ell in (0.1, 0.02, 0.004):
        h = 1e-4
        numeric = (law(ell * math.exp(-h)) - law(ell * math.exp(h))) / (2 * h)
        assert numeric == pytest.approx(law.local_slope(ell), rel=1e-6)
    assert 0.45 < law.local_slope(0.05) < ell_law.law_slope(0.15)
    with pytest.raises(ParameterError, match="`sigma`"):
        ell_law.CentreLaw(-0.4)


def _rows(sigma, chi, ells, mus, centres=None, side="collapse"):
    return [{"sigma": sigma, "chi": chi, "ell": e, "n": grid_for(e), "side": side,
             "status": "converged", "mu": m, "bracket": [m - 1e-4, m + 1e-4], "runs": 1,
             "seconds": 0.0, **({} if centres is None else
                                {"centre_J": c, "centre_G": 0.34})}
            for e, m, c in zip(ells, mus, centres or [None] * len(ells))]


def test_laws_recover_synthetic_lines():
    ells = [0.4, 0.2, 0.1, 0.05, 0.025]
    truth = ell_law.CentreLaw(0.15, K=0.73, log_ell_ref=-3.0)
    mus = [truth(e) for e in ells]
    centres = [truth.centre_j(e) for e in ells]
    laws = fit_laws(0.15, _rows(0.15, 6.5, ells, [m - 1e-4 for m in mus], centres))
    assert set(laws) == {"straight", "asymptote", "centre", "centre_one_state"}
    # the states sit at the brackets' upper ends, 1e-4 above the lines' midpoints
    assert np.allclose(laws["centre"].residuals, -1e-4, atol=1e-9)
    assert len(laws["centre"].residuals) == 3
    assert laws["centre"].constants["K"] == pytest.approx(0.73)
    assert laws["asymptote"].constants["B"] == pytest.approx(ell_law.law_slope(0.15))
    edge = fit_laws(-0.4, _rows(-0.4, 4.0, ells, [1.05 - 3.0 * e for e in ells],
                                side="survival"))
    assert set(edge) == {"straight", "surface"}
    assert edge["surface"].constants["C"] == pytest.approx(-3.0)
    assert edge["surface"].max_residual < 1e-12
    assert fit_laws(0.15, _rows(0.15, 6.5, [0.4, 0.1], [0.1, 0.5])) == {}  # one line held
    assert FIT_ELL_MAX == 0.1


def test_grid_rule_table_and_exponents():
    assert [grid_for(e) for e in (0.4, 0.1, 0.05, 0.00625)] == [50, 100, 200, 1600]
    ells = (0.1, 0.05, 0.025)
    truth = ell_law.CentreLaw(0.15, K=0.73, log_ell_ref=-3.0)
    rows = _rows(0.15, 6.5, ells, [truth(e) for e in ells], [truth.centre_j(e) for e in ells])
    text = table(rows)
    assert "| 0.15, 6.5 | 0.05 | 200 |" in text and "| 0.15, 6.5 | centre |" in text
    for ell, measured, b in measured_exponents(rows):
        assert measured == pytest.approx(b, rel=2e-3), ell  # the law's own J_c(ell)
    assert np.isfinite([b for *_, b in measured_exponents(rows)]).all()


def test_band_closure_refuses_what_it_cannot_bisect():
    from analysis.studies.ell_law import band_closure
    from spheroid.model.parameters import SpheroidParameters

    with pytest.raises(ParameterError, match="`parameter`"):
        band_closure(SpheroidParameters().well_posed(0.1), "chi", 1.0, 2.0)
    with pytest.raises(ParameterError, match="`params`"):
        band_closure(SpheroidParameters(), "sigma", 0.6, 0.45)


@pytest.mark.slow
def test_band_closure_in_sigma_brackets_the_closing_anisotropy():
    """At ell = 0.1, chi = 3 the band is open at sigma* = 0.45 and closed at 0.6; the bisection
    ends with a closed and an open sigma* within its resolution, each decided by both lines."""
    from analysis.studies.ell_law import band_closure
    from spheroid.model.parameters import SpheroidParameters

    out = band_closure(SpheroidParameters(chi=3.0).well_posed(0.1), "sigma", 0.6, 0.45,
                       resolution=0.05)
    assert 0.45 <= out["open"] < out["closed"] <= 0.6
    assert out["closed"] - out["open"] <= 0.05
    bands = {step["sigma"]: step["band"] for step in out["steps"]}
    assert bands[out["closed"]] == "closed" and bands[out["open"]] == "open"


def test_fold_lengths_meet_the_saved_secant_lines_and_draw(tmp_path):
    """The fold followed in ell at the two longest lengths (N = 50) lies in the saved secant
    brackets widened by their width; the figure is written."""
    import json
    from pathlib import Path

    from analysis.studies.ell_law_figure import draw, fold_lengths

    folds = fold_lengths(0.15, 6.5, ells=(0.4, 0.2), per_halving=1)
    assert [f["ell"] for f in folds] == [0.4, 0.2] and all(f["n"] == 50 for f in folds)
    saved = Path(__file__).resolve().parents[1] / "docs" / "data" / "ell_law_lines.jsonl"
    rows = [json.loads(line) for line in saved.read_text().splitlines() if line.strip()]
    for fold in folds:
        row = next(r for r in rows if (r["sigma"], r["ell"]) == (0.15, fold["ell"]))
        lo, hi = row["bracket"]
        assert lo - (hi - lo) <= fold["mu_fold"] <= hi + (hi - lo), (fold, row["bracket"])
        assert fold["status"] == "fold_collapse"
    out = tmp_path / "ell_law.png"
    draw(rows, {(0.15, 6.5): folds}, str(out))
    assert out.stat().st_size > 10_000


def test_centre_state_reports_the_fold_centre_and_outer_exponents():
    """One fold state of the saved table (sigma* = 0.15, ell = 0.1, N = 100): its central |A|
    is the saved one, and the outer exponents are finite and positive."""
    import json
    from pathlib import Path

    from analysis.studies.ell_law import add_centre

    saved = Path(__file__).resolve().parents[1] / "docs" / "data" / "ell_law_lines.jsonl"
    rows = [json.loads(line) for line in saved.read_text().splitlines() if line.strip()]
    row = next(r for r in rows if (r["sigma"], r["ell"]) == (0.15, 0.1))
    again = add_centre({k: v for k, v in row.items() if not k.startswith(("centre", "outer"))})
    assert again["centre_J"] == pytest.approx(row["centre_J"], rel=1e-9)
    assert 0 < again["outer_J_slope"] < 1 and 0 < again["outer_G_slope"] < 1
