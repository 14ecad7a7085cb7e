"""``analysis.studies.convergence`` and ``sizecontrol convergence``: the verdict rule on
synthetic sequences, a converging and a non-converging parameter point."""

import json

import pytest

from analysis.cli import main
from analysis.studies.convergence import convergence, verdict
from spheroid.discretization import SpheroidParameters


def test_verdict_rule_on_synthetic_sequences():
    n = (25, 50, 100, 200)
    assert verdict(n, [1 + 1 / k**2 for k in n])  # second order: ratio 4
    assert not verdict(n, [1 + 1 / k for k in n])  # first order: ratio 2 < 3
    assert not verdict(n, [0.03, 0.07, 0.17, 0.34])  # growing differences
    assert not verdict(n[:3], [1.0, 1.1, 1.05])  # sign change
    assert verdict(n[:2], [2.0, 2.0 + 1e-12])  # below the absolute floor
    assert not verdict(n[:2], [2.0, 2.1])  # one difference, not small: no evidence


def test_paper_model_resorbed_fraction_does_not_converge(capsys):
    code = main(["convergence", "--mu", "1", "--sigma", "0.15", "--chi", "6.5",
                 "--n", "25", "50", "100", "--json"])
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n"] == [25, 50, 100]
    q = out["quantities"]
    assert set(q) == {"volume_ratio", "hoop_stress_edge", "radial_stress_centre",
                      "resorbed_fraction", "front_radius"}
    assert q["resorbed_fraction"]["converged"] is False
    assert q["resorbed_fraction"]["observed_order"] is None
    assert q["hoop_stress_edge"]["converged"] is True
    assert q["hoop_stress_edge"]["observed_order"] == pytest.approx(2.0, abs=0.2)


def test_regularised_centre_converges():
    result = convergence(SpheroidParameters(core_radius=0.1), n=(50, 100, 200), t_end=2000.0)
    q = result.as_dict()["quantities"]
    assert q["volume_ratio"]["converged"] and q["hoop_stress_edge"]["converged"]
    assert q["resorbed_fraction"]["values"] == [0.0, 0.0, 0.0]
    assert q["resorbed_fraction"]["converged"]
