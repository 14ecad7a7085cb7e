"""The command line: JSON contract, human-readable tables, and one-line errors."""

import json
import subprocess
import sys

import pytest

from analysis.cli import main


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_regions_json_contract(capsys):
    status, out, err = run(capsys, "regions", "--model", "bar", "--kappa", "1", "--load", "-1",
                           "--chi", "0", "1", "5", "--json")
    assert status == 0 and err == ""
    payload = json.loads(out)
    assert set(payload) == {"model", "c_hat", "rows", "provenance"}
    assert payload["model"] == "bar"
    assert [row["chi"] for row in payload["rows"]] == [0.0, 1.0, 5.0]
    for row in payload["rows"]:
        assert set(row) == {"chi", "mu_collapse", "mu_unbounded"}
        assert row["mu_unbounded"] - row["mu_collapse"] == pytest.approx(row["chi"] * 32 / 54)


def test_fixed_points_json_contract(capsys):
    status, out, _ = run(capsys, "fixed-points", "--model", "sphere", "--kappa", "1", "--load",
                         "-1", "--chi", "6.5", "--mu", "2", "--json")
    payload = json.loads(out)
    assert status == 0 and set(payload) == {"regime", "fixed_points", "final_size", "provenance"}
    assert payload["regime"] == "size_control"
    assert [fp["stable"] for fp in payload["fixed_points"]] == [True, False, True]
    assert payload["final_size"] == payload["fixed_points"][-1]["g"]


def test_unbounded_final_size_is_null_not_infinity(capsys):
    _, out, _ = run(capsys, "fixed-points", "--model", "none", "--chi", "1", "--mu", "3", "--json")
    assert json.loads(out)["final_size"] is None and "Infinity" not in out


def test_human_readable_tables(capsys):
    status, out, _ = run(capsys, "regions", "--model", "none", "--chi", "1")
    assert status == 0 and "mu_collapse" in out and "-0.09259259259" in out
    status, out, _ = run(capsys, "fixed-points", "--model", "none", "--chi", "1", "--mu", "0.2")
    assert status == 0 and "size_control" in out and "collapse" in out


@pytest.mark.parametrize("argv, name", [
    (["regions", "--model", "sphere", "--kappa", "-1", "--chi", "1"], "`kappa`"),
    (["regions", "--model", "bar", "--chi", "-2"], "`chi`"),
    (["regions", "--chi", "nan"], "`chi`"),
    (["fixed-points", "--chi", "1", "--mu", "nan"], "`mu`"),
    (["regions", "--model", "cube", "--chi", "1"], "--model"),
    (["regions", "--model", "sphere", "--kappa", "0.001", "--load", "2", "--chi", "1"], "`load`"),
    (["regions", "--model", "none", "--load", "1", "--chi", "1"], "`load`"),
    (["regions", "--chi", "one"], "--chi"),
    (["regions"], "--chi"),
])
def test_bad_input_is_one_line_naming_the_argument(capsys, argv, name):
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    flag = "argument --" + name.strip("`").replace("_", "-") + ":"
    assert err.count("\n") == 1 and (name in err or flag in err) and "Traceback" not in err


def test_console_script_entry_point_runs():
    out = subprocess.run([sys.executable, "-m", "analysis.cli", "regions", "--model", "none",
                          "--chi", "1", "--json"], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)["rows"][0]["mu_unbounded"] == 0.5


def test_diagrams_writes_files(tmp_path, capsys):
    status, out, _ = run(capsys, "diagrams", "--out", str(tmp_path), "--json")
    files = json.loads(out)["files"]
    assert status == 0 and len(files) == 2
    assert (tmp_path / "reduced_region_diagrams.png").stat().st_size > 10_000


@pytest.mark.parametrize("argv, name", [
    (["simulate", "--n", "8", "--t-end", "1", "--ell", "0.1"], "`ell`"),
    (["simulate", "--n", "8", "--t-end", "1", "--anisotropy", "material"], "--anisotropy"),
    (["simulate", "--n", "8", "--t-end", "1", "--anisotropy", "current", "--ell", "-1"], "`ell`"),
    (["boundary", "--sigma", "0.1", "--chi", "1", "--ell", "0.1"], "`ell`"),
    (["convergence", "--n", "8", "16", "--ell", "0.1"], "`ell`"),
])
def test_anisotropy_options_are_checked(capsys, argv, name):
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    flag = "argument --" + name.strip("`").replace("_", "-") + ":"
    assert err.count("\n") == 1 and (name in err or flag in err) and "Traceback" not in err


def test_simulate_with_current_anisotropy(capsys):
    status, out, _ = run(capsys, "simulate", "--n", "12", "--t-end", "20", "--anisotropy",
                         "current", "--ell", "0.1", "--json")
    assert status == 0 and json.loads(out)["outcome"]


def _commands(parser) -> list[str]:
    import argparse

    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return list(sub.choices)


def test_each_group_registers_the_commands_it_is_listed_with():
    from analysis.cli import GROUPS, build_parser

    listed = [command for commands in GROUPS.values() for command in commands]
    assert _commands(build_parser()) == listed  # the order of ``sizecontrol --help``
    for commands in GROUPS.values():
        for command in commands:
            assert _commands(build_parser(command)) == list(commands)
    assert _commands(build_parser("--help")) == listed


#: what ``sizecontrol simulate`` must not import (tests/test_spheroid_aot.py checks the whole
#: process on the ahead-of-time kernels)
HEAVY = ("scipy", "sympy", "matplotlib", "numba")

# the ``simulate`` command up to its run: the handler's simulate is replaced by a report of the
# packages imported so far
_UP_TO_THE_RUN = """
import json, sys
import spheroid.solver

def report(*args, **kwargs):
    print(json.dumps(sorted({m.split(".")[0] for m in sys.modules})))
    sys.exit(0)

spheroid.solver.simulate = report
from analysis.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_simulate_imports_no_heavy_package_before_its_run():
    done = subprocess.run([sys.executable, "-c", _UP_TO_THE_RUN, "simulate", "--n", "50",
                           "--json"], capture_output=True, text=True, check=True)
    imported = set(json.loads(done.stdout))
    assert "spheroid" in imported and not imported & set(HEAVY)


def test_bad_simulate_input_is_refused_before_numpy_is_imported():
    code = ("import json, sys; from analysis.cli import main; status = main(sys.argv[1:]); "
            "print(json.dumps([status, 'numpy' in sys.modules]))")
    done = subprocess.run([sys.executable, "-c", code, "simulate", "--n", "3", "--json"],
                          capture_output=True, text=True, check=True)
    error, verdict = done.stdout.strip().splitlines()
    assert json.loads(error)["argument"] == "n"
    assert json.loads(verdict) == [2, False]
    assert done.stderr.count("\n") == 1 and "--n" in done.stderr
