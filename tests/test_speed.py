"""The speed benchmark runs and writes its document (tiny sizes; nothing is timed as a test)."""

import pytest

from analysis.cli import main

pytest.importorskip("numba")


@pytest.mark.slow  # times whole processes of both kernel paths (about 20 s)
def test_speed_table_document():
    from analysis.studies import speed as benchmarks

    table = benchmarks.speed_table(None, ns=(8,), repeats=1, exponent_ns=(8, 10))
    variants = {r["variant"] for r in table["rows"]}
    assert variants == {"numpy", "numba"}
    assert all(r["dV"] < 1e-8 for r in table["rows"])
    text = benchmarks.document(table, "cmd")
    assert text.startswith("# Speed of the spheroid solver") and "Regenerate: `cmd`" in text
    assert [name for name, _ in table["phases"]][1] == "import numpy"
    process = table["process"]
    assert process["new"] > 0 and process["cached"]["new"] > 0
    assert "| new, later runs | cached |" in text


def test_bench_speed_options_are_checked(capsys):
    assert main(["bench", "reduced", "--baseline", "."]) == 2
    assert "`baseline` applies to `bench speed` only" in capsys.readouterr().err
    assert main(["bench", "speed", "--baseline", "/nonexistent/checkout"]) == 2
    assert "`baseline` must be a checkout directory" in capsys.readouterr().err
