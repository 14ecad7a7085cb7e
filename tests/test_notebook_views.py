"""At home in a notebook: short reprs and HTML views of runs and sweeps, progress bars that
show in a terminal or a notebook and stay silent in pipes and under pytest, plots that compose
(label, colour, fill, one legend) and run snapshots where the state changes."""

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from analysis.phase.boundary import BoundaryProblem  # noqa: E402
from analysis.phase.sweep import boundary_sweep  # noqa: E402
from analysis.reduced.model import ReducedModel  # noqa: E402
from analysis.reduced.overlay import GID  # noqa: E402
from analysis.reduced.regions import regions  # noqa: E402
from spheroid.model.parameters import SpheroidParameters  # noqa: E402
from spheroid.model.scenarios import FIG6  # noqa: E402
from spheroid.solver import simulate  # noqa: E402
from symbolic.errors import ParameterError  # noqa: E402


@pytest.fixture(scope="module")
def run():
    return simulate(FIG6.params, n=12, t_end=200.0)


@pytest.fixture(scope="module")
def sweeps():
    return [boundary_sweep(BoundaryProblem.of(chi=0.0, sigma=0.1, n=10, growth_gradient=ell),
                           [2.0, 6.5], tol=0.1) for ell in (0.0, 0.1)]


def test_a_run_repr_is_a_few_lines(run):
    text = repr(run)
    assert len(text.splitlines()) <= 10 and len(text) < 600
    assert "size_control" in text and "paper model" in text and "N = 12" in text
    html = run._repr_html_()
    assert html.startswith("<table>") and "sizecontrol" in html and "[" not in html


def test_a_sweep_repr_is_a_table_of_its_points(sweeps):
    text = repr(sweeps[1])
    assert text.splitlines()[0].startswith("BoundarySweep(sigma=0.1")
    assert "growth_gradient=0.1, N = 10" in text
    assert len(text.splitlines()) == 2 + 4  # title, header, 2 chi x 2 sides (under MAX_ROWS)
    assert "<table>" in sweeps[1]._repr_html_()


def test_continuation_rows_repr():
    from analysis.phase.continuation import ContinuationRows

    rows = ContinuationRows([{"chi": 2.0, "mu_collapse": 0.5, "status": "fold", "kind": "global",
                              "runs": 3}], BoundaryProblem.of(chi=2.0, sigma=0.0, n=8))
    assert repr(rows).startswith("ContinuationRows(sigma=0") and "fold" in repr(rows)
    assert "<table>" in rows._repr_html_()


def test_progress_is_silent_under_pytest_even_on_a_terminal(monkeypatch):
    import spheroid.integrate.progress as progress

    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: True)
    assert not progress.watched()  # PYTEST_CURRENT_TEST is set
    monkeypatch.delenv("PYTEST_CURRENT_TEST")
    assert progress.watched()


def test_progress_shows_in_a_notebook_kernel(monkeypatch):
    """A Jupyter kernel's stderr is no terminal; the bar is drawn there all the same, by
    ``tqdm.auto``."""
    import sys
    import types

    import spheroid.integrate.progress as progress

    class ZMQInteractiveShell:  # the name IPython's kernel shell has
        pass

    fake = types.ModuleType("IPython")
    fake.get_ipython = lambda: ZMQInteractiveShell()
    monkeypatch.setitem(sys.modules, "IPython", fake)
    monkeypatch.setitem(sys.modules, "ipykernel", types.ModuleType("ipykernel"))
    monkeypatch.setattr(progress, "_stderr_is_terminal", lambda: False)
    monkeypatch.setattr(progress, "_silenced", lambda: False)
    assert progress.watched()
    fake.get_ipython = lambda: None  # IPython imported, no kernel running
    assert not progress.watched()


def test_overlaid_sweeps_have_one_legend_and_both_stay_visible(sweeps):
    ax = sweeps[0].plot()
    sweeps[1].plot(ax)
    legend = ax.get_legend()
    labels = [t.get_text() for t in legend.get_texts()]
    assert len(labels) == len(set(labels))  # no duplicated entry
    assert {"paper model, N = 10", "growth_gradient=0.1, N = 10", "collapse"} <= set(labels)
    # the second fills only its band, translucent and hatched: the first's regions show
    bands = [c for c in ax.collections if c.get_gid() == GID + "-band"]
    assert len(bands) == 1 and bands[0].get_alpha() < 0.5 and bands[0].get_hatch()
    opaque = [c for c in ax.collections if c.get_gid() == GID]
    assert len(opaque) == 3  # the first sweep's three regimes, drawn once
    # distinct colours, and a title that says two models are drawn
    lines = [line for line in ax.get_lines() if line.get_gid() == GID
             and not line.get_label().startswith("_")]
    assert len({matplotlib.colors.to_hex(line.get_color()) for line in lines}) == 2
    assert "2 models" in ax.get_title()
    plt.close(ax.figure)


def test_plot_takes_label_color_and_fill(sweeps):
    ax = sweeps[1].plot(label="mine", color="tab:red", fill=False)
    assert [c for c in ax.collections if (c.get_gid() or "").startswith(GID)] == []
    # a lone sweep is named by its title, and gets no legend entry of its own
    line = next(line for line in ax.get_lines() if line.get_label().endswith("mine"))
    assert matplotlib.colors.to_hex(line.get_color()) == matplotlib.colors.to_hex("tab:red")
    assert ax.get_title().endswith(": mine")
    assert "mine" not in [t.get_text() for t in ax.get_legend().get_texts()]
    with pytest.raises(ParameterError, match="`fill`"):
        sweeps[0].plot(ax, fill="solid")
    plt.close(ax.figure)


def test_region_diagrams_overlay():
    ax = regions(ReducedModel("sphere", kappa=1.0, load=-1.0), [0.0, 10.0]).plot()
    regions(ReducedModel("none"), [0.0, 10.0]).plot(ax, label="no mechanics")
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(labels) == len(set(labels)) and "no mechanics" in labels
    assert sum(1 for c in ax.collections if c.get_gid() == GID + "-band") == 1
    plt.close(ax.figure)


def test_run_snapshots_fall_in_the_transient(run):
    from spheroid.results.views import snapshot_indices

    picks = snapshot_indices(run.t, 5)
    times = run.t[picks]
    assert times[0] == run.t[0] and times[-1] == run.t[-1]
    assert np.sum(times < 2.0) >= 3  # evenly spaced times would put one there (t = 0)
    assert np.all(np.diff(picks) > 0)
    axes = run.plot()
    labels = [t.get_text() for t in axes[1].get_legend().get_texts()]
    assert len(labels) == len(picks)
    assert "paper model" in axes[0].figure.get_suptitle()
    plt.close(axes[0].figure)


def test_snapshots_of_short_and_static_records():
    from spheroid.results.views import snapshot_indices

    assert snapshot_indices([0.0, 1.0], 5).tolist() == [0, 1]
    assert snapshot_indices(np.zeros(10), 3).tolist() == [0, 9]


@pytest.mark.slow
def test_figs_6d_and_7b_have_no_legend_or_inset_on_the_data(tmp_path, monkeypatch):
    """Figs. 6D and 7B: nothing drawn over the axes of the data (draft quality)."""
    from paper_figs import fig6, fig7

    figures = {}
    for module in (fig6, fig7):
        monkeypatch.setattr(module, "save", lambda fig, path, m=module: figures.setdefault(
            m.__name__, fig))
        module.plot(module.compute("draft"), tmp_path / "x")
    six = figures["paper_figs.fig6"]
    panel_d = next(ax for ax in six.axes if ax.get_title(loc="left").startswith("D"))
    seven = figures["paper_figs.fig7"]
    panel_b = next(ax for ax in seven.axes if ax.get_title(loc="left").startswith("B"))
    for fig, ax in ((six, panel_d), (seven, panel_b)):
        fig.canvas.draw()
        assert ax.child_axes == []
        box = ax.get_window_extent()
        legend = ax.get_legend()
        if legend is not None:
            assert not legend.get_window_extent().overlaps(box)
        for other in fig.axes:
            if other is not ax:
                assert not other.get_window_extent().overlaps(box)


def test_diagram_and_convergence_reprs_are_short():
    diagram = regions(ReducedModel("bar", load=-1.0), np.linspace(0.0, 10.0, 200))
    text = repr(diagram)
    assert text.startswith("RegionDiagram(bar (kappa=1, F_ext=-1)") and len(text.splitlines()) <= 11
    assert "192 more rows" in text and "<table>" in diagram._repr_html_()
    from analysis.studies.convergence import convergence

    result = convergence(SpheroidParameters(growth_gradient=0.1), n=(8, 16), t_end=0.5,
                         quantities=["volume_ratio"])
    text = repr(result)
    assert text.splitlines()[0] == ("ConvergenceResult(growth_gradient=0.1, N = 8, 16; outcomes "
                                    "undecided, undecided)")
    assert len(text.splitlines()) == 2 + 2 and "<table>" in result._repr_html_()
