"""The flags of quantities that are not grid-converged (spheroid/results/grid_dependence.py)."""

import pytest

from spheroid.results.grid_dependence import grid_dependence
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate


def test_sigma_zero_flags_nothing():
    flags = grid_dependence(SpheroidParameters(sigma=0.0), outcome="size_control",
                            resorbed_cells=3)
    assert flags == {}


def test_paper_centre_is_flagged_without_resorption():
    flags = grid_dependence(SpheroidParameters(), outcome="size_control", resorbed_cells=0)
    assert set(flags) == {"radial_stress_centre", "unloaded.hoop_stress_centre"}


def test_regular_centre_without_resorption_flags_nothing():
    for params in (SpheroidParameters(core_radius=0.1),
                   SpheroidParameters(anisotropy="current", ell=0.1)):
        assert grid_dependence(params, outcome="size_control", resorbed_cells=0) == {}


def test_long_time_and_finite_horizon_reasons_differ():
    long_time = grid_dependence(SpheroidParameters(), outcome="size_control", resorbed_cells=2)
    horizon = grid_dependence(SpheroidParameters(), outcome="undecided", resorbed_cells=2)
    assert set(long_time) == set(horizon)
    assert {"volume_ratio", "resorbed_fraction", "resorbed_core_radius"} <= set(horizon)
    assert long_time["resorbed_fraction"] != horizon["resorbed_fraction"]
    assert grid_dependence(SpheroidParameters(), outcome="collapse", resorbed_cells=50) == {}


def test_flags_match_what_the_grid_does(compiled_kernels):
    """Fig. 6 at N = 16, 32, 64: the flagged centre stress moves by more than the unflagged
    edge hoop stress by orders of magnitude, and the edge stress's differences shrink ~4x."""
    runs = [simulate(n=n, t_end=500.0) for n in (16, 32, 64)]
    payloads = [r.as_dict() for r in runs]
    for p in payloads:
        assert "radial_stress_centre" in p["not_grid_converged"]
        assert "hoop_stress_edge" not in p["not_grid_converged"]
    centre = [p["radial_stress_centre"] for p in payloads]
    edge = [p["hoop_stress_edge"] for p in payloads]
    d_centre = [abs(b - a) for a, b in zip(centre, centre[1:])]
    d_edge = [abs(b - a) for a, b in zip(edge, edge[1:])]
    assert min(d_centre) > 100 * max(d_edge)
    assert d_edge[0] / d_edge[1] == pytest.approx(4.0, rel=0.25)


def test_phase_lines_flags():
    from spheroid.results.grid_dependence import line_grid_dependence

    paper = SpheroidParameters()
    assert line_grid_dependence(paper, "unbounded", n=50) is None
    assert line_grid_dependence(paper, "collapse", n=50) is not None
    assert line_grid_dependence(paper, "survival", n=50) is not None
    assert line_grid_dependence(paper, "horizon", n=50) is not None
    assert line_grid_dependence(SpheroidParameters(sigma=0.0), "collapse", n=50) is None
    gradient = SpheroidParameters(growth_gradient=0.1)
    assert line_grid_dependence(gradient, "collapse", n=50) is None
    assert "resolved" in line_grid_dependence(gradient, "unbounded", n=25)


def test_resolved_gradient_model_flags_its_centre_unresolved_flags_all():
    gradient = SpheroidParameters(growth_gradient=0.1)
    assert set(grid_dependence(gradient, n=100, outcome="size_control", resorbed_cells=0)) == {
        "radial_stress_centre", "unloaded.hoop_stress_centre"}
    flags = grid_dependence(gradient, n=20, outcome="size_control", resorbed_cells=0)
    assert "volume_ratio" in flags and "resolved" in flags["volume_ratio"]


def test_boundary_command_reports_its_flags(capsys):
    import json

    from analysis.cli import main

    assert main(["boundary", "--sigma", "0", "--chi", "6.5", "--n", "16", "--json",
                 "--no-cache"]) == 0
    assert json.loads(capsys.readouterr().out)["not_grid_converged"] == {}
    assert main(["boundary", "--sigma", "0.15", "--chi", "6.5", "--n", "16", "--tol", "0.05",
                 "--json", "--no-cache"]) == 0
    flags = json.loads(capsys.readouterr().out)["not_grid_converged"]
    assert set(flags) == {"mu_collapse"}
