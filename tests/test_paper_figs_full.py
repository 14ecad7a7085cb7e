"""The paper's figures from the full spheroid model (Figs. 6 and 8, Table 1): each
``compute("draft")`` runs once (module-scoped fixtures) and its data carry the claims of the
caption, or the documented differences. The claims are tested, not exact values: the integrator
internals may change (results shift slightly), the claims must not."""

import dataclasses

import numpy as np
import pytest

from paper_figs import fig6, fig8, table1
from paper_figs.build import FIGURES, build, outputs


@pytest.fixture(scope="module")
def data6():
    return fig6.compute("draft")


@pytest.fixture(scope="module")
def data8():
    return fig8.compute("draft")


@pytest.fixture(scope="module")
def data_table(data6, data8):
    return table1.compute("draft", fig6=data6, fig8=data8)


def _assert_frozen_plain(data):
    assert dataclasses.is_dataclass(data)
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(data, dataclasses.fields(data)[0].name, None)
    for field in dataclasses.fields(data):
        value = getattr(data, field.name)
        if dataclasses.is_dataclass(value):
            _assert_frozen_plain(value)
        elif isinstance(value, tuple):
            assert all(isinstance(v, str) for v in value), field.name
        else:  # None: an optional model field that does not apply (``ell`` of the paper model)
            assert value is None or isinstance(value, (np.ndarray, float, int, str, bool)), (
                field.name)


# ----------------------------------------------------------------------------- Fig. 6
def test_fig6_models_and_grids(data6):
    _assert_frozen_plain(data6)
    assert (data6.mu, data6.chi, data6.sigma, data6.kappa, data6.load) == (2, 6.5, 0.15, 1, -1)
    assert (data6.wellposed_coarse.n, data6.wellposed.n) == fig6.WELL_POSED_N["draft"]
    assert (data6.wellposed.params.growth_gradient == data6.wellposed_coarse.params.growth_gradient
            == 0.1)
    assert data6.paper.params.growth_gradient == 0.0 and data6.paper.n == fig6.PAPER_MODEL_N
    assert list(data6.difference.n) == list(fig6.WELL_POSED_N["draft"])


@pytest.mark.parametrize("model", ["wellposed", "wellposed_coarse", "paper"])
def test_fig6_size_control(data6, model):
    run = getattr(data6, model)
    assert run.outcome == "size_control", run.reason
    # the volume rises from V0, then settles
    assert run.volume_ratio[0] == pytest.approx(1.0)
    assert 1.5 < run.volume_final < 2.5
    assert run.volume_ratio.max() > run.volume_final
    assert run.snap_t[-1] == run.t_final
    assert list(run.snap_t[:-1]) == list(fig6.SNAPSHOT_TIMES)


def test_fig6_wellposed_grids_agree(data6):
    """The drawn model is grid-converged: N = 50 and 100 differ far below what the figure can
    show (measured 6e-6 in V/V0, 5e-4 in the edge stresses, 1.5e-2 at the innermost cell)."""
    d = data6.difference
    assert d.volume < 1e-4 and d.volume_final < 1e-4
    assert max(d.loaded_hoop_edge, d.unloaded_hoop_edge) < 2e-3
    assert max(d.det_g, d.det_a) < 5e-3
    assert max(d.t_r, d.t_theta, d.unloaded_t_r, d.unloaded_t_theta) < 5e-2
    assert d.where_t_r < 0.05  # the largest stress difference is at the centre


def test_fig6_noisy_start_smooth_end(data6):
    """Fig. 6B: the initial |G| wiggles (noise), the steady one rises monotonically."""
    def wiggles(g):
        return np.count_nonzero(np.diff(np.sign(np.diff(g))))

    run = data6.wellposed
    living = run.snap_living[-1]
    assert wiggles(run.snap_det_g[0]) >= 3 and np.ptp(run.snap_det_g[0]) > 0.1
    assert wiggles(run.snap_det_g[-1][living]) == 0
    assert wiggles(run.snap_det_a[-1][living]) == 0


@pytest.mark.parametrize("model", ["wellposed", "paper"])
def test_fig6_loaded_stress_compressive(data6, model):
    run = getattr(data6, model)
    assert run.loaded_hoop_edge < 0
    living = run.snap_living[-1]
    assert np.all(run.snap_t_r[-1][living] < 0)
    assert np.all(run.snap_t_theta[-1][living] < 0)


@pytest.mark.parametrize("model", ["wellposed", "wellposed_coarse", "paper"])
def test_fig6_residual_stress(data6, model):
    """Fig. 6D: unloaded hoop stress tensile at the edge, compressive at the centre; radial
    stress compressive throughout."""
    run = getattr(data6, model)
    assert run.unloaded_hoop_edge > 0
    assert run.unloaded_hoop_centre < 0
    assert run.unloaded_radial_max < 0
    living = run.unloaded_living
    assert 0 < run.unloaded_hoop_zero < run.unloaded_radius
    hoop = run.unloaded_t_theta[living]
    assert np.count_nonzero(np.diff(np.signbit(hoop))) == 1  # one sign change: - inside, + out


def test_fig6_resorbed_core_only_in_the_paper_model(data6):
    """DESIGN point 5: the paper's model has a few resorbed cells at the singular centre and a
    living body around them; the well-posed model resorbs nothing."""
    paper = data6.paper
    assert 1 <= paper.resorbed_cells <= 5
    assert 0 < paper.resorbed_core_radius <= 0.1
    assert not np.any(paper.snap_living[-1][: paper.resorbed_cells])
    assert np.all(paper.snap_living[-1][paper.resorbed_cells:])
    for run in (data6.wellposed, data6.wellposed_coarse):
        assert run.resorbed_cells == 0 and np.all(run.snap_living[-1])
    # the paper's centre stress is far beyond the well-posed one (it grows with N)
    assert paper.unloaded_hoop_centre < 2 * data6.wellposed.unloaded_hoop_centre


# ----------------------------------------------------------------------------- Fig. 8
def test_fig8a_necrotic_core_during_transient(data8):
    _assert_frozen_plain(data8)
    assert (data8.chi, data8.kappa, data8.load) == (10, 1, 0)
    for a in (data8.a, data8.a_paper):
        assert (a.params.mu, a.params.sigma) == (4.5, 0.49)
        assert a.t[-1] == pytest.approx(fig8.WINDOW_A)
        # no necrotic core during the rapid growth, then one of positive radius
        assert a.necrotic_max > 0
        assert 0.1 < a.necrotic_onset < 1.0
        assert np.all(a.necrotic[a.t < 0.1] == 0)
        assert np.all(a.necrotic <= a.radius * (1 + 1e-12))
    assert data8.a.params.growth_gradient == 0.1 and data8.a_paper.params.growth_gradient == 0.0
    assert data8.a.n == fig8.WELL_POSED_N["draft"][1] and data8.a_paper.n == fig8.PAPER_MODEL_N


def test_fig8_wellposed_grids_agree(data8):
    """The drawn model is grid-converged in the windows: the onset on both grids within two of
    the stored time steps (measured one, 0.005), body radius and material points within 1e-3
    (measured 3e-5 and 4e-4)."""
    for d in (data8.a_difference, data8.b_difference):
        assert list(d.n) == list(fig8.WELL_POSED_N["draft"])
        assert d.radius < 1e-3 and d.marked < 2e-3
    step = 0.05 * fig8.WINDOW_A / fig8.SAMPLES_PER_WINDOW
    assert 0 <= data8.a_difference.necrotic_onset <= 2 * step + 1e-12
    assert data8.b_difference.necrotic_onset == 0.0
    # A's necrotic radius: largest where the proliferating rim reappears (a threshold crossing)
    assert data8.a_difference.necrotic < 0.1
    assert data8.b_difference.necrotic == 0.0


def test_fig8a_points_move_out_then_in(data8):
    for a in (data8.a, data8.a_paper):
        r = a.marked_r
        assert np.all(r[a.t <= 0.2][-1] > r[0])            # initially all move outward
        assert a.inward_fraction > 0.9                      # late: below their maximum radius
        late = r[-1] < 0.98 * r.max(axis=0)
        assert late.mean() > 0.9
        assert a.radius_max > a.radius[-1] > a.radius[0]
        # relative to the body, the marked points moved to the centre compared to t = 0
        assert np.mean(r[-1] / a.radius[-1]) < np.mean(r[0] / a.radius[0])


def test_fig8b_no_necrotic_core_in_window_points_move_out(data8):
    for b in (data8.b, data8.b_paper):
        assert (b.params.mu, b.params.sigma) == (6.5, 0.52)
        assert b.outcome == "unbounded", b.reason
        assert "10000 V0" in b.reason  # the certain-growth test is off: the run passes the window
        assert b.t[-1] == pytest.approx(fig8.WINDOW_B)
        assert b.necrotic_max == 0 and np.isnan(b.necrotic_onset)
        assert b.outward_fraction == 1.0
        assert np.all(b.marked_r[-1] > b.marked_r[0])
    # the well-posed model never has one; the paper's model has one after the window (from the
    # centre, grid-dependent), small against the body
    assert np.isnan(data8.b.after_onset) and np.all(data8.b.full_necrotic == 0)
    paper = data8.b_paper
    assert paper.after_onset > fig8.WINDOW_B
    assert np.max(paper.full_necrotic) < 0.1 * paper.full_radius[-1]


def test_fig8a_long_runs(data8):
    """The paper's model: a resorbed core grows from the centre far beyond the caption's window
    (where it stops depends on the grid); the well-posed model comes to rest with nothing
    resorbed, the same on both grids."""
    long = data8.long
    assert list(long.n) == list(fig8._LONG["draft"]) and long.params.growth_gradient == 0
    window = long.t <= fig8.WINDOW_A
    assert np.nanmax(long.front[:, window]) <= 0.1
    assert np.all(long.front_final >= 0.3)
    assert np.all(long.volume_final < np.nanmax(long.volume, axis=1))
    well = data8.long_wellposed
    assert list(well.n) == list(fig8.WELL_POSED_N["draft"]) and well.params.growth_gradient == 0.1
    assert list(well.outcome) == ["size_control", "size_control"]
    assert np.all(well.front == 0) and np.all(well.front_final == 0)
    assert abs(well.volume_final[1] - well.volume_final[0]) < 1e-3
    assert np.all(well.t_final < 100)
    # the well-posed model's necrotic core is transient: it is gone before the body comes to
    # rest, on both grids; the paper's model keeps its resorbed core to the end
    assert np.all(fig8.WINDOW_A < well.necrotic_end) and np.all(well.necrotic_end < well.t_final)
    assert np.all(long.necrotic_end == long.t_final)


# ----------------------------------------------------------------------------- Table 1
def test_table1_present_column_is_computed(data_table, data6, data8):
    _assert_frozen_plain(data_table)
    t = data_table
    assert t.rows == table1.ROWS and t.columns == table1.COLUMNS
    assert t.cells.shape == (4, 4)
    assert table1.residual_stress_as_in_experiments(data6.wellposed)
    assert bool(t.present[0]) is True and bool(t.present[1]) is True
    assert bool(t.present[1]) == table1.necrotic_core_present(data8)
    assert t.paper_model_residual
    assert not t.present[2] and t.present[3]
    assert t.state_per_cell == 2
    assert list(t.n6) == list(fig6.WELL_POSED_N["draft"])
    assert list(t.n8) == list(fig8.WELL_POSED_N["draft"])
    assert list(t.cells[:, -1]) == ["✓", "✓", "×", "✓"]
    assert np.all(t.agrees_with_paper)
    for column, values in table1.LITERATURE.items():
        assert list(t.cells[:, t.columns.index(column)]) == list(values)


def test_table1_follows_its_checks(data6, data8):
    """The present column changes when the computed evidence changes, on either grid."""
    for change in ({"unloaded_hoop_edge": -0.1}, {"unloaded_hoop_centre": 0.2},
                   {"unloaded_radial_max": 0.05}):
        for grid in ("wellposed", "wellposed_coarse"):
            run = dataclasses.replace(getattr(data6, grid), **change)
            assert not table1.residual_stress_as_in_experiments(run)
            flipped = dataclasses.replace(data6, **{grid: run})
            assert not table1.compute("draft", fig6=flipped, fig8=data8).present[0]
    quiet = dataclasses.replace(data8, a=dataclasses.replace(data8.a, necrotic_max=0.0))
    assert not table1.compute("draft", fig6=data6, fig8=quiet).present[1]
    one_grid = dataclasses.replace(data8, a_difference=dataclasses.replace(
        data8.a_difference, necrotic_onset=float("nan")))
    assert not table1.compute("draft", fig6=data6, fig8=one_grid).present[1]


def test_table1_markdown(data_table, tmp_path):
    files = table1.plot(data_table, tmp_path / "table1")
    assert files == [tmp_path / "table1.md"]
    text = files[0].read_text(encoding="utf-8")
    assert "| residual stress as in experiments | × | ✓ | only at periphery | ✓ |" in text
    assert "| oxygen diffusion is modeled | ✓ | ✓ | ✓ | × |" in text
    assert "computed (Fig. 6, two grids)" in text and "computed (Fig. 8A, two grids)" in text
    assert "growth_gradient=0.1" in text


# ----------------------------------------------------------------------------- build
def test_registry_places_full_model_figures_in_paper_order():
    names = list(FIGURES)
    assert names.index("fig5") < names.index("fig6") < names.index("fig8")
    assert names.index("fig8") < names.index("table1") < names.index("fig9")
    assert outputs("table1", "out") == (outputs("fig6", "out")[0].parent / "table1.md",)
    assert [p.suffix for p in outputs("fig8", "out")] == [".png", ".pdf"]


def test_build_table1_reuses_figure_data(tmp_path, monkeypatch, data6, data8):
    """build passes the data of fig6 and fig8 to table1 instead of recomputing them."""
    monkeypatch.setattr(fig6, "compute", lambda quality: data6)
    monkeypatch.setattr(fig8, "compute", lambda quality: data8)
    calls = []
    original = table1.compute

    def spy(quality, **kwargs):
        calls.append(sorted(kwargs))
        return original(quality, **kwargs)

    monkeypatch.setattr(table1, "compute", spy)
    records = build(tmp_path, only=["table1", "fig6", "fig8"], progress=None)
    assert [r.name for r in records] == ["fig6", "fig8", "table1"]
    assert calls == [["fig6", "fig8"]]
    assert records[2].files == (tmp_path / "table1.md",)
    for record in records[:2]:
        png, pdf = record.files
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and pdf.read_bytes()[:5] == b"%PDF-"


def test_build_rejects_undeclared_files(tmp_path, monkeypatch, data6):
    monkeypatch.setattr(fig6, "compute", lambda quality: data6)
    monkeypatch.setattr(fig6, "OUTPUTS", (".md",), raising=False)
    with pytest.raises(RuntimeError, match="fig6.*declares.*fig6.md"):
        build(tmp_path, only=["fig6"], progress=None)


# ---------------------------------------------------------------------------------- Fig. 7
@pytest.fixture(scope="module")
def data7(tmp_path_factory):
    from analysis.runtime.cache import ResultCache
    from paper_figs import fig7

    return fig7.compute("draft", cache=ResultCache(tmp_path_factory.mktemp("cache7")))


def test_fig7_numeric_intervals_are_narrower_than_the_analytic_one(data7):
    """Fig. 7B/C: at chi = 6.5 the surviving size-control interval is narrower than the
    sigma* = 0 one for both anisotropies; the collapse side moves inwards."""
    k_analytic = int(np.argmin(np.abs(data7.analytic_chi - 6.5)))
    width0 = data7.analytic_unbounded[k_analytic] - data7.analytic_collapse[k_analytic]
    for panel in data7.panels:
        k = int(np.flatnonzero(panel.chi == 6.5)[0])
        assert panel.converged[k]
        assert panel.mu_unbounded[k] - panel.mu_survival[k] < width0
        assert panel.mu_survival[k] > data7.analytic_collapse[k_analytic]
        assert panel.mu_collapse[k] <= panel.mu_survival[k]


def test_fig7_residual_hoop_stress_insets(data7):
    """Insets: tensile hoop stress at the edge for sigma* = 0.15 (consistent with cutting
    experiments), compressive for sigma* = -0.4."""
    by_sigma = {p.sigma: p for p in data7.panels}
    assert by_sigma[0.15].inset_outcome == by_sigma[-0.4].inset_outcome == "size_control"
    assert by_sigma[0.15].hoop_edge > 0 > by_sigma[0.15].hoop_centre
    assert by_sigma[-0.4].hoop_edge < 0


def test_fig7_draws_undecided_points_as_their_bracket(data7, tmp_path, monkeypatch):
    """A row with an undecided point is not filled; the point is drawn as its bracket so far,
    with a legend entry (as in the paper build for sigma* = -0.4 at chi <= 1)."""
    import matplotlib

    matplotlib.use("Agg")
    from paper_figs import fig7

    panel = data7.panels[1]
    converged = panel.converged.copy()
    converged[0] = False
    chi0 = float(panel.chi[0])
    undecided = ((chi0, "unbounded", 0.80, 0.83, "mu = 0.83: solver failure"),)
    changed = dataclasses.replace(panel, converged=converged, undecided=undecided)
    seen = {}
    original = fig7._draw_undecided

    def spy(ax, p):
        original(ax, p)
        seen["labels"] = ax.get_legend_handles_labels()[1]

    monkeypatch.setattr(fig7, "_draw_undecided", spy)
    files = fig7.plot(dataclasses.replace(data7, panels=(data7.panels[0], changed)),
                      tmp_path / "fig7")
    assert "undecided (bracket so far)" in seen["labels"]
    assert all(p.exists() and p.stat().st_size > 0 for p in files)


def test_fig7_wellposed_lines_agree_on_two_grids(data7):
    """Fig. 7B/C: the well-posed model's collapse and unbounded lines are computed on two grids
    that resolve the gradient length, every point converged, and the two grids agree to within
    twice the bisection tolerance (the stated band), far below the paper model's drift."""
    from paper_figs import fig7
    from spheroid.results.grid_dependence import RESOLVED_CELLS

    for panel in data7.panels:
        lines = panel.wellposed
        assert lines.length == fig7.GROWTH_GRADIENT > 0
        assert lines.n == fig7.SETTINGS["draft"]["wellposed_n"]
        assert min(lines.n) * lines.length >= RESOLVED_CELLS
        assert lines.grid_dependent == {"collapse": None, "unbounded": None}
        assert lines.mu_collapse.shape == lines.mu_unbounded.shape == (2, len(lines.chi))
        assert lines.converged.all()
        for side in ("collapse", "unbounded"):
            assert 0.0 < lines.difference(side) <= 2.0 * lines.tol
        assert np.all(lines.mu_collapse < lines.mu_unbounded)


def test_fig7_marks_the_paper_models_grid_dependent_lines(data7, tmp_path, monkeypatch):
    """The paper model's collapse and survival lines are flagged grid-dependent for
    sigma* != 0 (spheroid.results.grid_dependence), its unbounded line is not; the legend names the
    model of every line, and the well-posed lines and their band are drawn."""
    import matplotlib

    matplotlib.use("Agg")
    from paper_figs import fig7

    for panel in data7.panels:
        assert panel.grid_dependent["collapse"] and panel.grid_dependent["survival"]
        assert panel.grid_dependent["unbounded"] is None
    seen = []
    original = fig7._draw_wellposed

    def spy(ax, lines, note_ax):
        original(ax, lines, note_ax)
        seen.append(ax.get_legend_handles_labels()[1])

    monkeypatch.setattr(fig7, "_draw_wellposed", spy)
    files = fig7.plot(data7, tmp_path / "fig7")
    assert len(seen) == 2
    n = data7.panels[0].n
    for labels in seen:
        assert f"paper model, N = {n}: collapse, grid-dependent" in labels
        assert f"paper model, N = {n}: survival, grid-dependent" in labels
        assert f"paper model, N = {n}: unbounded, grid-converged" in labels
        assert any(lab.startswith("well-posed model") for lab in labels)
        assert "well-posed: band N = 50 vs 100" in labels
    assert all(p.exists() and p.stat().st_size > 0 for p in files)
