"""``analysis.studies.convergence`` and ``sizecontrol convergence``: the verdict rule on
synthetic sequences, a converging and a non-converging parameter point."""

import json

import pytest

from analysis.cli import main
from analysis.studies.convergence import VERDICTS, convergence, judge, verdict
from spheroid.model.parameters import SpheroidParameters


def test_verdict_rule_on_synthetic_sequences():
    n = (25, 50, 100, 200)
    assert verdict(n, [1 + 1 / k**2 for k in n])  # second order: ratio 4
    assert not verdict(n, [1 + 1 / k for k in n])  # first order: ratio 2 < 3
    assert not verdict(n, [0.03, 0.07, 0.17, 0.34])  # growing differences
    assert not verdict(n[:3], [1.0, 1.1, 1.05])  # sign change
    assert not verdict(n[:2], [2.0, 2.0 + 1e-12])  # below the absolute floor: unresolved
    assert not verdict(n[:2], [2.0, 2.1])  # one difference, not small: no evidence


def test_verdicts_on_synthetic_sequences():
    n = (25, 50, 100, 200)
    assert judge(n, [1 + 1 / k**2 for k in n]) == "converged"
    assert judge(n, [1 + 1 / k for k in n]) == "not_converged"
    assert judge(n, [0.0, 0.0, 0.0, 0.0]) == "converged"  # the same value on every grid
    assert judge(n, [2.0, 2.0, 2.0, 2.0 + 1e-12]) == "unresolved"  # below the absolute floor
    assert judge(n, [0.5, 0.5, 0.5, 0.5], resolution=1e-3) == "unresolved"  # identical brackets
    # differences shrinking at second order but below the brackets' width: unresolved
    assert judge(n, [1 + 1e-3 / k**2 for k in n], resolution=1e-4) == "unresolved"
    assert judge(n, [1.0, float("nan"), 1.1, 1.2]) == "not_converged"
    assert judge(n, [1.0, 2.0, 3.0, 4.0], applicable=False) == "not_applicable"


def test_paper_model_resorbed_fraction_does_not_converge(capsys):
    code = main(["convergence", "--mu", "1", "--sigma", "0.15", "--chi", "6.5",
                 "--n", "25", "50", "100", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n"] == [25, 50, 100]
    q = out["quantities"]
    assert set(q) == {"volume_ratio", "hoop_stress_edge", "radial_stress_centre",
                      "resorbed_fraction", "front_radius", "unloaded_hoop_stress_edge",
                      "unloaded_hoop_stress_centre"}
    assert q["resorbed_fraction"]["converged"] is False
    assert q["resorbed_fraction"]["verdict"] == "not_converged"
    assert q["resorbed_fraction"]["observed_order"] is None
    assert q["hoop_stress_edge"]["converged"] is True
    assert q["hoop_stress_edge"]["verdict"] == "converged"
    assert all(v["verdict"] in VERDICTS for v in q.values())
    assert q["hoop_stress_edge"]["observed_order"] == pytest.approx(2.0, abs=0.2)


def test_regularised_centre_converges():
    result = convergence(SpheroidParameters(core_radius=0.1), n=(50, 100, 200), t_end=2000.0)
    q = result.as_dict()["quantities"]
    assert q["volume_ratio"]["converged"] and q["hoop_stress_edge"]["converged"]
    assert q["resorbed_fraction"]["values"] == [0.0, 0.0, 0.0]
    assert q["resorbed_fraction"]["converged"]


@pytest.mark.slow
def test_current_anisotropy_converges_without_resorption_and_not_past_it():
    """docs/numerics.md, "A well-posed anisotropy": Fig. 6 converges at second order with a finite
    centre stress; at mu* = 1, ell = 0.1 a core is resorbed and the fraction grows with N."""
    params = SpheroidParameters(anisotropy="current", ell=0.1)
    q = convergence(params, n=(50, 100, 200), t_end=2000.0).as_dict()["quantities"]
    assert q["resorbed_fraction"]["values"] == [0.0, 0.0, 0.0]
    assert q["volume_ratio"]["converged"] and 1.8 < q["volume_ratio"]["observed_order"] < 2.2
    assert q["radial_stress_centre"]["converged"]
    params = SpheroidParameters(mu=1.0, anisotropy="current", ell=0.1)
    q = convergence(params, n=(50, 100, 200), t_end=2000.0).as_dict()["quantities"]
    fraction = q["resorbed_fraction"]
    assert not fraction["converged"] and fraction["values"][2] > 2 * fraction["values"][1] > 0


def test_long_time_lines_at_sigma_zero_match_the_homogeneous_sphere():
    """sigma* = 0: uniform growth is exact on every grid, so each line is the analytic one
    within its bracket and does not move with N."""
    from analysis.phase.boundary import BoundaryProblem

    result = convergence(SpheroidParameters(sigma=0.0, chi=6.5), n=(16, 32),
                         lines=("collapse", "unbounded"), line_tol=1e-3)
    collapse, unbounded = BoundaryProblem.of(chi=6.5, sigma=0.0).analytic()
    q = result.quantities
    for name, exact in (("mu_collapse", collapse), ("mu_unbounded", unbounded)):
        # the lines do not move with N beyond their brackets: unresolved, not "converged"
        assert q[name].verdict == "unresolved" and not q[name].converged
        assert all(abs(v - exact) < 1e-3 for v in q[name].values)
    sides = [(b["side"], b["n"], b["status"]) for b in result.boundaries]
    assert sides == [("collapse", 16, "converged"), ("collapse", 32, "converged"),
                     ("unbounded", 16, "converged"), ("unbounded", 32, "converged")]


def test_lines_and_thresholds_are_checked():
    from symbolic.errors import ParameterError

    with pytest.raises(ParameterError, match="`lines`"):
        convergence(n=(16, 32), lines=("sideways",))
    with pytest.raises(ParameterError, match="`lines`"):
        convergence(n=(16, 32), lines=("collapse",), observe_at=10.0)


def test_boundary_problem_outcome_follows_the_floor():
    from analysis.phase.boundary import BoundaryProblem
    from spheroid.integrate.outcome import OutcomeOptions
    from symbolic.errors import ParameterError

    problem = BoundaryProblem.of(chi=6.5, sigma=0.15, n=16, necrotic_floor=1e-2)
    assert problem.outcome.resorbed_size > 1e-6  # the top of the floor's damping band
    assert BoundaryProblem.of(chi=6.5, sigma=0.15, n=16).outcome == OutcomeOptions()
    with pytest.raises(ParameterError, match="`outcome.resorbed_size`"):
        BoundaryProblem.of(chi=6.5, sigma=0.15, n=16, necrotic_floor=1e-2,
                        outcome=OutcomeOptions())


def test_an_undecided_line_is_null_in_json_and_not_converged():
    from analysis.studies.convergence import _study

    study = _study("mu_unbounded", (16, 32, 64), [1.0, float("nan"), 1.1], 1e-9, 1e-7)
    data = study.as_dict()
    assert data["values"] == [1.0, None, 1.1] and not data["converged"]
    assert json.dumps(data, allow_nan=False)


def test_fig6_residual_stress_of_both_models_on_the_noisy_start(capsys):
    """docs/numerics.md, "Figs. 6, 8 and Table 1 on two grids": the residual edge hoop stress
    converges in both models; the centre's converges in neither at the rule's rate, but in the
    well-posed model it stays finite (differences shrinking), in the paper's it grows with N."""
    values = {}
    for gradient in ("0.1", "0"):
        code = main(["convergence", "--growth-gradient", gradient, "--noise", "0.05", "--seed",
                     "1", "--n", "50", "100", "200", "--json"])
        assert code == 0
        q = json.loads(capsys.readouterr().out)["quantities"]
        assert q["unloaded_hoop_stress_edge"]["converged"], gradient
        assert all(v > 0 for v in q["unloaded_hoop_stress_edge"]["values"])
        values[gradient] = q["unloaded_hoop_stress_centre"]["values"]
    well, paper = values["0.1"], values["0"]
    assert all(v < 0 for v in well + paper)
    assert abs(well[2] - well[1]) < abs(well[1] - well[0]) < 5e-3
    assert paper[0] > paper[1] > paper[2] < 2 * well[2]


def test_noise_needs_a_seed(capsys):
    assert main(["convergence", "--noise", "0.05", "--n", "25", "50"]) == 2
    assert "seed" in capsys.readouterr().err


def test_fig8a_window_state_converges_in_the_well_posed_model():
    """Fig. 8A at t = 8.5: body radius and necrotic radius of the well-posed model converge at
    second order; the paper's necrotic radius and front do not (the necrotic radius needs four
    grids to show it: 50 / 100 / 200 alone shrink by 10x, then the next difference stalls)."""
    base = dict(mu=4.5, sigma=0.49, chi=10.0, load=0.0)
    well = convergence(SpheroidParameters(**base, growth_gradient=0.1), n=(50, 100, 200),
                       observe_at=8.5).as_dict()["quantities"]
    for name in ("radius", "necrotic_radius", "volume_ratio"):
        assert well[name]["converged"], name
    assert well["necrotic_radius"]["observed_order"] == pytest.approx(2.0, abs=0.3)
    paper = convergence(SpheroidParameters(**base), n=(50, 100, 200, 400),
                        observe_at=8.5).as_dict()["quantities"]
    assert paper["radius"]["converged"]
    assert not paper["necrotic_radius"]["converged"] and not paper["front_radius"]["converged"]


def test_quantities_of_a_collapsed_body_are_not_applicable(capsys):
    """A body that collapses completely on every grid: its stresses and volume belong to tissue
    at the resorption floor (not_applicable, also in the table); the resorbed fraction is 1 on
    every grid (converged)."""
    code = main(["convergence", "--mu", "-1", "--sigma", "0.15", "--chi", "6.5", "--n", "16",
                 "32", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["outcomes"] == ["collapse", "collapse"]
    q = out["quantities"]
    assert q["resorbed_fraction"]["values"] == [1.0, 1.0]
    assert q["resorbed_fraction"]["verdict"] == "converged"
    for name in ("volume_ratio", "hoop_stress_edge", "radial_stress_centre",
                 "unloaded_hoop_stress_edge"):
        assert q[name]["verdict"] == "not_applicable" and q[name]["converged"] is False, name
    assert main(["convergence", "--mu", "-1", "--sigma", "0.15", "--chi", "6.5", "--n", "16",
                 "32"]) == 0
    assert "hoop_stress_edge: " in (text := capsys.readouterr().out) and "not_applicable" in text


def test_ell_trend_reports_the_law_and_its_residuals(capsys):
    """``convergence --lengths``: the collapse line on N = max(50, 10/ell) per length, both laws
    and their residuals; the line rises as ell falls (sigma* > 0)."""
    code = main(["convergence", "--sigma", "0.15", "--chi", "6.5", "--lengths", "0.4", "0.2",
                 "0.1", "--line-tol", "2e-3", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    mus = [r["mu"] for r in out["lines"]]
    assert [r["ell"] for r in out["lines"]] == [0.4, 0.2, 0.1]
    assert [r["n"] for r in out["lines"]] == [50, 50, 100]
    assert mus[0] < mus[1] < mus[2]
    assert out["law"] == {}  # one line with ell <= 0.1: nothing to fit
