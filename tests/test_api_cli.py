"""The same point through the Python API and the command line gives the same answer.

Both read their defaults from the same dataclass fields (:class:`spheroid.model.parameters.
SpheroidParameters`, :class:`spheroid.integrate.options.RunOptions`), so nothing is passed here that the
command line does not also leave at its default.
"""

from __future__ import annotations

import json
from dataclasses import fields

import pytest

from analysis.cli import main
from spheroid.integrate.options import RunOptions
from spheroid.model.parameters import SpheroidParameters

#: the point of a new user's report: undecided in Python (end time 100) and size control at
#: t = 112.7 on the command line (end time 500) while the defaults differed
POINT = {"mu": 2.9, "chi": 4.0, "sigma": 0.2, "growth_gradient": 0.1}
FLAGS = ["--mu", "2.9", "--chi", "4", "--sigma", "0.2", "--growth-gradient", "0.1"]


def cli_json(capsys, *argv) -> dict:
    status = main([*argv, "--json"])
    out = capsys.readouterr().out
    assert status == 0, out
    return json.loads(out)


def test_simulate_defaults_agree(capsys):
    from spheroid.solver import simulate

    run = simulate(SpheroidParameters(**POINT))
    shown = cli_json(capsys, "simulate", *FLAGS)
    assert run.outcome == shown["outcome"] == "size_control"
    assert run.t_final == shown["t_final"]
    assert float(run.volume_ratio[-1]) == shown["volume_ratio"]
    assert run.as_dict()["hoop_stress_edge"] == shown["hoop_stress_edge"]


def test_boundary_defaults_agree(capsys):
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.sweep import boundary_sweep

    params = SpheroidParameters(**POINT)
    (row,) = boundary_sweep(BoundaryProblem(params, RunOptions(n=16)), [params.chi]).rows()
    shown = cli_json(capsys, "boundary", *FLAGS[2:], "--n", "16", "--no-cache")
    (cli_row,) = shown["rows"]
    for key in ("mu_collapse", "mu_unbounded", "runs", "brackets"):
        assert json.loads(json.dumps(row[key])) == cli_row[key], key
    assert shown["tol"] == BoundaryProblem(params).line_tol()


def test_convergence_defaults_agree(capsys):
    from analysis.studies.convergence import convergence

    result = convergence(SpheroidParameters(**POINT), n=(16, 24)).as_dict()
    shown = cli_json(capsys, "convergence", *FLAGS, "--n", "16", "24")
    assert result["outcomes"] == shown["outcomes"]
    assert result["quantities"] == shown["quantities"]


def test_regions_defaults_agree(capsys):
    from analysis.reduced.model import ReducedModel
    from analysis.reduced.regions import regions

    diagram = regions(ReducedModel("sphere"), [4.0])
    shown = cli_json(capsys, "regions", "--chi", "4")
    assert shown["rows"][0]["mu_collapse"] == float(diagram.mu_collapse[0])
    assert shown["rows"][0]["mu_unbounded"] == float(diagram.mu_unbounded[0])
    # the reduced sphere's mechanical defaults are the full model's
    model = ReducedModel("sphere")
    assert (model.kappa, model.load) == (SpheroidParameters().kappa, SpheroidParameters().load)


@pytest.mark.parametrize("cls", [SpheroidParameters, RunOptions])
def test_every_field_has_a_help_text_and_a_range_or_choices(cls):
    for f in fields(cls):
        meta = f.metadata
        assert meta["help"], f.name
        assert meta["choices"] or meta["kind"] in (int, float), f.name


def test_a_flag_out_of_range_is_refused_at_parse_time_naming_it(capsys):
    status = main(["simulate", "--necrotic-floor", "0.7"])
    err = capsys.readouterr().err
    assert status == 2 and "--necrotic-floor" in err and "<= 0.5" in err


def test_the_documented_valid_ranges_are_the_fields_ranges():
    """symbolic.errors.VALID_RANGES is the table users read; the fields' metadata is what is
    checked. They must be one table."""
    from spheroid.model.fields import spec
    from symbolic.errors import VALID_RANGES

    for name, (lower, upper) in VALID_RANGES.items():
        owner = next((cls for cls in (SpheroidParameters, RunOptions)
                      if name in {f.name for f in fields(cls)}), None)
        if owner is None:
            continue  # a range of another API (reduced models, seeds, boundary tol)
        meta = spec(owner, name)
        assert (meta["lower"], meta["upper"]) == (lower, upper), name
