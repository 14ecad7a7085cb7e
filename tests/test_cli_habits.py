"""The command line's habits: no abbreviated flags, no silently repeated flag, "did you mean",
``--chi`` ranges, ``--csv``, one error style and plain, true help texts."""

import argparse
import csv
import json
import re
import subprocess
import sys

import pytest

from analysis.cli import GROUPS, build_parser, main
from analysis.cli._common import RANGE_MAX, number_or_range


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_an_abbreviated_flag_is_refused_naming_it():
    """Acceptance: ``sizecontrol simulate --sig 0.2`` exits 2 naming the unknown flag (the
    console script's process, so nothing of pytest stands between)."""
    done = subprocess.run([sys.executable, "-m", "analysis.cli", "simulate", "--sig", "0.2"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == ("error: sizecontrol simulate: argument --sig: unknown flag (did you "
                           "mean --sigma?)\n")


@pytest.mark.parametrize("argv, flag", [
    (["simulate", "--mu", "1", "--mu", "2"], "--mu"),
    (["simulate", "--json", "--n", "8", "--json"], "--json"),
    (["regions", "--chi", "1", "--chi=2"], "--chi"),
    (["boundary", "--sigma", "0", "--chi", "1", "--n", "8", "--n", "9"], "--n"),
])
def test_a_repeated_flag_is_an_error(capsys, argv, flag):
    status, out, err = run(capsys, *argv)
    assert status == 2
    assert err == f"error: sizecontrol {argv[0]}: argument {flag}: given more than once\n"
    assert out == ("" if "--json" not in argv else out)


@pytest.mark.parametrize("argv, expected", [
    (["simulat"], "(did you mean simulate?)"),
    (["simulate", "--sigam", "0.2"], "argument --sigam: unknown flag (did you mean --sigma?)"),
    (["boundary", "--sigma", "0", "--chi", "1", "--method", "bisect"],
     "(did you mean bisection?)"),
    (["regions", "--modle", "bar", "--chi", "1"], "(did you mean --model?)"),
])
def test_did_you_mean(capsys, argv, expected):
    status, _, err = run(capsys, *argv)
    assert status == 2 and err.count("\n") == 1 and expected in err


def test_an_unknown_word_far_from_every_flag_has_no_suggestion(capsys):
    status, _, err = run(capsys, "simulate", "--zzzzzz")
    assert status == 2 and "unknown flag" in err and "did you mean" not in err


@pytest.mark.parametrize("text, values", [
    ("1:8:0.5", [1.0 + 0.5 * i for i in range(15)]),
    ("0:1:0.1", [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]),  # stop included
    ("0:1:0.3", [0.0, 0.3, 0.6, 0.9]),
    ("2:2:1", [2.0]),
    ("6.5", [6.5]),
    ("-1e-3", [-0.001]),
])
def test_ranges_are_inclusive(text, values):
    assert number_or_range(text) == values


@pytest.mark.parametrize("text, why", [
    ("1:8:0", "STEP must be > 0"), ("1:8:-1", "STEP must be > 0"),
    ("8:1:1", "STOP must be >= START"), ("1:inf:1", "finite"), ("1:nan:1", "finite"),
    ("0:1e9:1e-3", f"more than {RANGE_MAX}"), ("a:b:c", "must be numbers"),
    ("1:2", "a number or a range"), ("x", "a number or a range"),
])
def test_bad_ranges_are_refused(text, why):
    with pytest.raises(argparse.ArgumentTypeError, match=re.escape(why)):
        number_or_range(text)


def test_chi_ranges_on_the_command_line(capsys, tmp_path):
    status, out, _ = run(capsys, "regions", "--chi", "0:2:0.5", "5", "--json")
    assert status == 0
    assert [r["chi"] for r in json.loads(out)["rows"]] == [0.0, 0.5, 1.0, 1.5, 2.0, 5.0]
    status, _, err = run(capsys, "regions", "--chi", "2:1:0.5")
    assert status == 2 and "argument --chi: range '2:1:0.5': STOP must be >= START" in err
    status, _, err = run(capsys, "regions", "--chi", "-1:1:1")  # a value, not a flag
    assert status == 2 and "`chi` must be >= 0" in err


def test_csv_of_regions(capsys, tmp_path):
    path = tmp_path / "regions.csv"
    status, out, _ = run(capsys, "regions", "--model", "bar", "--load", "-1", "--chi", "0:2:1",
                         "--csv", str(path), "--json")
    assert status == 0 and json.loads(out)["csv"] == str(path)
    rows = list(csv.DictReader(path.open()))
    assert [float(r["chi"]) for r in rows] == [0.0, 1.0, 2.0]
    assert {r["model"] for r in rows} == {"bar"} and "version" in rows[0]
    assert [float(r["mu_unbounded"]) for r in rows] == [r["mu_unbounded"] for r in
                                                        json.loads(out)["rows"]]
    status, _, err = run(capsys, "regions", "--chi", "1", "--csv", str(tmp_path / "x.txt"))
    assert status == 2 and "argument --csv" in err


def test_csv_of_convergence(capsys, tmp_path):
    path = tmp_path / "convergence.csv"
    status, out, _ = run(capsys, "convergence", "--n", "8", "16", "--t-end", "0.5",
                         "--no-cache", "--csv", str(path), "--json")
    assert status == 0
    payload = json.loads(out)
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 2 * len(payload["quantities"])
    first = payload["quantities"]["volume_ratio"]["values"]
    assert [float(r["value"]) for r in rows if r["quantity"] == "volume_ratio"] == first


def test_one_error_style(capsys):
    """Parser errors, handler errors and library errors read alike: ``error: sizecontrol
    COMMAND: ...``."""
    lines = []
    for argv in (["simulate", "--n", "3"], ["simulate", "--kappa", "-1", "--n", "8"],
                 ["simulate", "--ell", "0.1", "--n", "8"], ["regions", "--chi", "-1"]):
        status, _, err = run(capsys, *argv)
        assert status == 2
        lines.append(err)
    assert all(line.startswith(f"error: sizecontrol {argv}: ") for line, argv in
               zip(lines, ["simulate", "simulate", "simulate", "regions"])), lines


def _all_parsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return parser, sub


def test_help_texts_are_plain():
    """No reStructuredText markup (double backticks, roles) in any help text."""
    parser, sub = _all_parsers()
    texts = [parser.format_help()] + [p.format_help() for p in sub.choices.values()]
    for text in texts:
        assert "``" not in text and ":mod:" not in text and ":func:" not in text


def test_boundary_method_help_does_not_call_warm_starts_the_default():
    _, sub = _all_parsers()
    action = next(a for a in sub.choices["boundary"]._actions if "--method" in a.option_strings)
    assert "warm start" not in action.help


def test_every_command_is_still_registered():
    _, sub = _all_parsers()
    assert list(sub.choices) == [c for commands in GROUPS.values() for c in commands]


def test_chi_ranges_in_the_flags_made_from_fields():
    """``boundary --chi`` is built from the parameters' field metadata: its ranges are read
    and every value is checked against the field's range while parsing."""
    parser = build_parser("boundary")
    args = parser.parse_args(["boundary", "--sigma", "0", "--chi", "1:2:0.5", "6.5"])
    assert args.chi == [1.0, 1.5, 2.0, 6.5]
    with pytest.raises(Exception, match="argument --chi: must be >= 0"):
        parser.parse_args(["boundary", "--sigma", "0", "--chi", "-1:1:1"])


def test_the_well_posed_length_is_accepted_as_a_length_over_the_radius(capsys):
    """``--growth-gradient`` takes a cell scale over the initial radius, with or without
    units; a bad ratio is one clear error naming the flag, before any work."""
    from analysis.cli.fields import length_ratio

    assert length_ratio("20um/0.2mm") == 0.1
    assert length_ratio("15 \u00b5m / 300 \u00b5m") == 0.05 and length_ratio("1/8") == 0.125
    args = build_parser().parse_args(["simulate", "--growth-gradient", "10um/200um"])
    assert args.growth_gradient == 0.05
    for text, message in (("20um/200", "with units, or neither"), ("3mm/2mm", "must be <= 1"),
                          ("1ft/2ft", "is not a length"), ("1/0", "must be > 0"),
                          ("x", "or a ratio LENGTH/RADIUS")):
        code, out, err = run(capsys, "simulate", "--growth-gradient", text)
        assert code == 2 and "--growth-gradient" in err and message in err, (text, err)
