"""Examples are code the tests run: the README's Python snippet and every doctest of the package."""

from __future__ import annotations

import doctest
import importlib
import re

import matplotlib.pyplot as plt
import pytest

from analysis.runtime.fingerprint import PACKAGES, ROOT


def _modules_with_doctests() -> list[str]:
    names = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            if ">>>" in path.read_text(encoding="utf-8"):
                parts = path.relative_to(ROOT).with_suffix("").parts
                names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


@pytest.mark.parametrize("name", _modules_with_doctests())
def test_doctests(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


def test_there_are_doctests():
    assert "analysis.reduced.regions" in _modules_with_doctests()


def readme_python_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_snippet_runs_and_says_what_it_shows(tmp_path, monkeypatch):
    """The snippet as a user would paste it (with the cache in a temporary folder); the values
    its comments quote are what it computes."""
    monkeypatch.setenv("SIZECONTROL_CACHE", str(tmp_path))
    (block,) = readme_python_blocks()
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)
    plt.close("all")
    assert namespace["size"] == pytest.approx(1.589710608, abs=5e-10)
    run = namespace["run"]
    assert run.outcome == "size_control"
    assert run.volume_ratio[-1] == pytest.approx(1.8685, abs=5e-5)
    rows = namespace["sweep"].rows()
    assert [row["chi"] for row in rows] == [2.0, 6.5]
    assert all(row["mu_collapse"] < row["mu_unbounded"] for row in rows)


def test_readme_console_example_prints_what_it_shows(capsys):
    """The README's command-line example, run: its output is the one printed there."""
    from analysis.cli import main

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    (block,) = re.findall(r"```console\n(.*?)```", text, flags=re.S)
    command, *shown = block.strip("\n").split("\n")
    assert command.startswith("$ sizecontrol ")
    assert main(command.split()[2:]) == 0
    assert capsys.readouterr().out.strip("\n").split("\n") == shown
