"""Every output says where it came from: the package version and the model fields that differ
from the paper's model (spheroid.results.provenance), and one naming of the fields everywhere."""

import json
from dataclasses import fields

import numpy as np
import pytest

from analysis.cli import main
from spheroid.model.parameters import SpheroidParameters
from spheroid.results.provenance import (
    MODEL_FIELDS,
    PAPER_MODEL,
    PROVENANCE_COLUMNS,
    figure_metadata,
    model_label,
    package_version,
    provenance,
)
from spheroid.model.scenarios import FIG6
from spheroid.solver import simulate


def run_cli(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_every_field_but_the_physical_point_is_a_model_field():
    """A field added to SpheroidParameters that chooses a model must be named by provenance:
    every field is either one of the paper's physical parameters or a model field."""
    names = {f.name for f in fields(SpheroidParameters)}
    assert names - set(MODEL_FIELDS) == {"mu", "chi", "sigma", "kappa", "load"}
    assert model_label(SpheroidParameters(**PAPER_MODEL)) == "paper model"


def test_provenance_names_the_fields_that_differ_and_the_version():
    paper = SpheroidParameters()
    assert model_label(paper) == "paper model"
    gradient = SpheroidParameters(growth_gradient=0.1, necrotic_floor=1e-3)
    assert model_label(gradient) == "growth_gradient=0.1, necrotic_floor=0.001"
    info = provenance(gradient)
    assert tuple(info) == PROVENANCE_COLUMNS
    assert info["version"] == package_version() and info["growth_gradient"] == 0.1
    assert provenance() == {"version": package_version()}
    json.dumps(info)  # plain data


def test_the_version_is_one_definition_that_the_build_reads():
    """The installed metadata (written by the build from ``symbolic.version``) and every
    output's provenance say the same version, with no metadata lookup at run time."""
    from importlib import metadata

    import spheroid.results.provenance as provenance_module
    from symbolic.version import __version__

    assert provenance_module.package_version() == __version__
    assert metadata.version("sizecontrol") == __version__


def test_version_flag(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out == f"sizecontrol {package_version()}\n"


def test_boundary_json_and_records_carry_growth_gradient_and_version(capsys, tmp_path):
    csv_path = tmp_path / "rows.csv"
    status, out, _ = run_cli(capsys, "boundary", "--sigma", "0.1", "--chi", "2", "--n", "10",
                             "--tol", "0.1", "--growth-gradient", "0.1", "--no-cache",
                             "--csv", str(csv_path), "--json")
    assert status == 0
    payload = json.loads(out)
    assert payload["provenance"]["growth_gradient"] == 0.1
    assert payload["provenance"]["version"] == package_version()
    assert payload["provenance"]["model"] == "growth_gradient=0.1"
    pandas = pytest.importorskip("pandas")
    table = pandas.read_csv(csv_path)
    assert set(table["growth_gradient"]) == {0.1} and set(table["side"]) == {"collapse",
                                                                             "unbounded"}
    assert set(table["version"].astype(str)) == {package_version()}
    # the text form names the model in its first line
    status, out, _ = run_cli(capsys, "boundary", "--sigma", "0.1", "--chi", "2", "--n", "10",
                             "--tol", "0.1", "--growth-gradient", "0.1", "--no-cache")
    assert out.splitlines()[0] == f"sizecontrol {package_version()}, growth_gradient=0.1"


def test_sweep_records_of_two_models_stay_apart():
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.sweep import BoundarySweep, boundary_sweep

    pandas = pytest.importorskip("pandas")
    frames = []
    for ell in (0.0, 0.1):
        sweep = boundary_sweep(BoundaryProblem.of(chi=0.0, sigma=0.1, n=10, growth_gradient=ell),
                               [2.0], tol=0.1)
        records = sweep.to_records()
        assert all(tuple(r) == BoundarySweep.COLUMNS for r in records)
        assert {r["growth_gradient"] for r in records} == {ell}
        assert {r["version"] for r in records} == {package_version()}
        frames.append(pandas.DataFrame(records))
    both = pandas.concat(frames)
    assert both.groupby("model").size().to_dict() == {"paper model": 2,
                                                      "growth_gradient=0.1": 2}


@pytest.fixture(scope="module")
def gradient_run():
    return simulate(SpheroidParameters(growth_gradient=0.1), n=12, t_end=2.0)


def test_xarray_netcdf_and_saved_runs_carry_the_provenance(gradient_run, tmp_path):
    ds = gradient_run.to_xarray()
    assert ds.attrs["sizecontrol_version"] == package_version()
    assert ds.attrs["model"] == "growth_gradient=0.1"
    assert ds.attrs["param_growth_gradient"] == 0.1
    path = tmp_path / "run.nc"
    ds.to_netcdf(path)
    import xarray as xr

    with xr.open_dataset(path) as back:
        assert back.attrs["model"] == "growth_gradient=0.1"
        assert back.attrs["sizecontrol_version"] == package_version()
    from spheroid.results.io import read_archive

    _, meta = read_archive(gradient_run.save(tmp_path / "run.npz"))
    assert meta["provenance"] == provenance(gradient_run.params)


def test_one_naming_of_fields_across_profiles_xarray_and_records(gradient_run):
    from spheroid.results.run import Profiles

    profile_names = {f.name for f in fields(Profiles)}
    ds = gradient_run.to_xarray()
    per_cell = {name for name, v in ds.data_vars.items() if v.dims == ("t", "cell")}
    assert set(gradient_run.FIELDS) <= profile_names
    assert per_cell == set(gradient_run.FIELDS) | {"log_gamma_r", "log_gamma_theta"}
    final = gradient_run.profiles()
    for name in gradient_run.FIELDS:
        np.testing.assert_array_equal(ds[name].isel(t=-1).values, getattr(final, name))
    assert all(name == name.lower() for name in ds.data_vars)  # no T_R / det_G spellings


def test_figure_files_carry_title_version_and_model(tmp_path, capsys):
    from PIL import Image

    png = tmp_path / "run.png"
    status, _, _ = run_cli(capsys, "simulate", "--n", "10", "--t-end", "0.5",
                           "--growth-gradient", "0.1", "--plot", str(png), "--json")
    assert status == 0
    info = Image.open(png).info
    assert info["Software"] == f"sizecontrol {package_version()}"
    assert "growth_gradient=0.1" in info["Description"]
    pdf = figure_metadata("t", SpheroidParameters(growth_gradient=0.1), "pdf")
    assert set(pdf) == {"Title", "Creator", "Subject"} and "growth_gradient=0.1" in pdf["Subject"]
    assert figure_metadata("t", None, "jpg") is None


def test_paper_figures_carry_metadata(tmp_path):
    from PIL import Image

    from paper_figs.build import build

    records = build(tmp_path, only=["fig2"], progress=None)
    png = next(f for f in records[0].files if str(f).endswith(".png"))
    info = Image.open(png).info
    assert info["Title"] == "fig2" and info["Software"] == f"sizecontrol {package_version()}"
    pdf = next(f for f in records[0].files if str(f).endswith(".pdf"))
    assert f"sizecontrol {package_version()}".encode() in pdf.read_bytes()


def test_titles_name_the_model(gradient_run):
    import matplotlib.pyplot as plt

    axes = gradient_run.plot()
    assert "growth_gradient=0.1" in axes[0].figure.get_suptitle()
    plt.close(axes[0].figure)
    paper = simulate(FIG6.params, n=10, t_end=0.5)
    axes = paper.plot()
    assert "paper model" in axes[0].figure.get_suptitle()
    plt.close(axes[0].figure)


def test_continuation_records_carry_the_provenance():
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.continuation import ContinuationRows

    problem = BoundaryProblem.of(chi=2.0, sigma=0.0, n=8, necrotic_floor=1e-3)
    rows = ContinuationRows([{"chi": 2.0, "mu_collapse": 0.5, "status": "fold"}], problem)
    (record,) = rows.to_records()
    assert tuple(record) == ContinuationRows.COLUMNS
    assert record["necrotic_floor"] == 1e-3 and record["model"] == "necrotic_floor=0.001"
    assert record["version"] == package_version()


def test_a_problem_without_model_fields_is_refused():
    """An object that does not carry the model fields is not taken for the paper's model."""
    with pytest.raises(AttributeError):
        provenance(object())


def test_the_reduced_diagrams_carry_the_version(tmp_path, capsys):
    from PIL import Image

    status, out, _ = run_cli(capsys, "diagrams", "--out", str(tmp_path), "--json")
    assert status == 0
    png = next(f for f in json.loads(out)["files"] if f.endswith(".png"))
    assert Image.open(png).info["Software"] == f"sizecontrol {package_version()}"


def test_horizon_sweep_rows_carry_the_provenance():
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.horizon import horizon_sweep

    problem = BoundaryProblem.of(chi=6.5, sigma=0.15, n=8, growth_gradient=0.4)
    (row,) = horizon_sweep(problem, [6.5], 0.5, tol=0.2)
    assert row["version"] == package_version()
    assert row["growth_gradient"] == 0.4 and row["model"] == "growth_gradient=0.4"


