"""The documentation builds and runs: the tutorial (docs/tutorial.md, a jupytext MyST notebook)
is executed cell by cell in a Jupyter kernel, and the API reference (docs/api) is built by
Sphinx with warnings as errors."""

import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: guards against a runaway build (a cell that starts production-size work), far above the
#: measured times (``pytest --durations``: tutorial 16-26 s, Sphinx 7-25 s on a 2-core machine,
#: quiet to heavily loaded), so that load alone does not fail them
TUTORIAL_SECONDS = 120.0
SPHINX_SECONDS = 90.0


def test_the_tutorial_runs_without_errors_or_warnings():
    jupytext = pytest.importorskip("jupytext")
    nbclient = pytest.importorskip("nbclient")

    notebook = jupytext.read(ROOT / "docs" / "tutorial.md")
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert len(code) >= 10
    start = time.perf_counter()
    nbclient.NotebookClient(notebook, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(ROOT)}}).execute()
    seconds = time.perf_counter() - start
    streams = [out for cell in code for out in cell.outputs if out.output_type == "stream"]
    stderr = "".join(out.text for out in streams if out.name == "stderr")
    assert "Warning" not in stderr and "Traceback" not in stderr, stderr
    assert stderr == ""  # no progress bar under pytest, no warning
    text = "".join(out.text for out in streams if out.name == "stdout")
    # the dask sweep gives the serial sweep's boundaries (the last cell prints it)
    assert text.rstrip().endswith("True"), text
    # the notebook shows the short views, not 9,000 characters of arrays
    shown = [out for cell in code for out in cell.outputs if out.output_type == "execute_result"]
    assert any("SpheroidRun" in out.data.get("text/html", "") for out in shown)
    assert seconds < TUTORIAL_SECONDS, f"the tutorial took {seconds:.1f} s: move it under -m slow"


def test_the_api_reference_builds_without_warnings(tmp_path):
    pytest.importorskip("sphinx")
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q",
                           "-b", "html", str(ROOT / "docs" / "api"), str(tmp_path / "html")],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    seconds = time.perf_counter() - start
    assert done.returncode == 0, done.stderr
    assert done.stderr == "", done.stderr
    page = (tmp_path / "html" / "spheroid.html").read_text(encoding="utf-8")
    assert "SpheroidParameters" in page and "provenance" in page
    assert seconds < SPHINX_SECONDS, f"the API reference took {seconds:.1f} s"


@pytest.mark.slow  # a kernel of its own, about 6 s; the fast test fakes the kernel
def test_a_notebook_shows_the_progress_of_a_run():
    """In a real Jupyter kernel (stderr no terminal) a run draws its tqdm.auto bar; pytest's
    marker variable is removed from the kernel's environment, as in a user's notebook."""
    import os

    nbclient = pytest.importorskip("nbclient")
    nbformat = pytest.importorskip("nbformat")

    notebook = nbformat.v4.new_notebook()
    notebook.cells = [nbformat.v4.new_code_cell(
        "from spheroid.solver import simulate\nrun = simulate(n=8, t_end=0.5, progress=True)")]
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
    nbclient.NotebookClient(notebook, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(ROOT)}}).execute(env=env)
    stderr = "".join(out.text for out in notebook.cells[0].outputs
                     if out.output_type == "stream" and out.name == "stderr")
    assert "100%" in stderr and "0.5/0.5" in stderr, stderr
