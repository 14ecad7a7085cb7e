"""The paper's figures from the reduced models: each ``compute("draft")`` runs and its data carry
the claims of the figure's caption (or, for Fig. 9B at p = 0, the documented discrepancy)."""

import dataclasses

import numpy as np
import pytest

from analysis.reduced.fixed_points import fixed_points
from analysis.reduced.model import ReducedModel, h
from analysis.reduced.regions import regions
from paper_figs import fig1, fig2, fig3, fig4, fig5, fig9
from paper_figs.build import FIGURES, build, summary
from symbolic.errors import ParameterError

BAR = ReducedModel("bar", kappa=1.0, load=-1.0)


@pytest.fixture(scope="module")
def data2():
    return fig2.compute("draft")


@pytest.fixture(scope="module")
def data4():
    return fig4.compute("draft")


@pytest.fixture(scope="module")
def data9():
    return fig9.compute("draft")


def _assert_plain(data):
    """Frozen dataclasses of numpy arrays, floats, ints, strings (nested allowed)."""
    assert dataclasses.is_dataclass(data)
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(data, dataclasses.fields(data)[0].name, None)
    for field in dataclasses.fields(data):
        value = getattr(data, field.name)
        if dataclasses.is_dataclass(value):
            _assert_plain(value)
        elif isinstance(value, tuple):
            assert all(isinstance(v, str) for v in value)
        else:
            assert isinstance(value, (np.ndarray, float, int, str)), field.name


@pytest.mark.parametrize("module", [fig1, fig3, fig5])
def test_schematics_compute(module):
    _assert_plain(module.compute("draft"))


def test_fig2_boundaries_are_analytic(data2):
    _assert_plain(data2)
    d = regions(ReducedModel("none"), [fig2.CHI])
    s = data2.sizes
    assert s.mu_collapse == d.mu_collapse[0] == pytest.approx(-5 / 54, rel=1e-15)
    assert s.mu_unbounded == d.mu_unbounded[0] == 0.5
    # the final size is 0 below, finite in between, infinite above
    assert np.all(s.final_size[s.mu < s.mu_collapse] == 0)
    control = (s.mu >= s.mu_collapse) & (s.mu < s.mu_unbounded)
    assert np.all(np.isfinite(s.final_size[control])) and np.all(s.final_size[control] >= 0.5)
    assert np.all(np.isinf(s.final_size[s.mu >= s.mu_unbounded]))
    # the basin edge lies below the final size; the final size grows with mu*
    assert np.all(s.g_minus[control] <= s.final_size[control])
    assert np.all(np.diff(s.final_size[control]) > 0)


def test_fig2_insets_one_point_per_region(data2):
    rhs = data2.sizes.rhs
    assert list(rhs.regime) == [0, 1, 2]
    assert np.all(rhs.f[0] < 0) and np.all(rhs.f[2] > 0)      # no zeros outside size control
    assert rhs.f[1].min() < 0 < rhs.f[1].max()                 # two zeros inside
    np.testing.assert_allclose(rhs.f[:, 0], rhs.mu + fig2.CHI * -0.5)


def test_fig4_boundaries_are_analytic(data4):
    _assert_plain(data4)
    d = regions(BAR, data4.chi_diagram)
    np.testing.assert_array_equal(data4.mu_collapse, d.mu_collapse)
    np.testing.assert_array_equal(data4.mu_unbounded, d.mu_unbounded)
    assert data4.c_hat == BAR.c_hat
    for s in (data4.b, data4.c):
        d = regions(BAR, [s.chi])
        assert (s.mu_collapse, s.mu_unbounded) == (d.mu_collapse[0], d.mu_unbounded[0])


def test_fig4_marked_point_is_size_control(data4):
    assert (data4.mu_mark, data4.chi_mark) == (1.0, 2.0)
    assert data4.b.mu_collapse < data4.mu_mark < data4.b.mu_unbounded
    point = fixed_points(BAR, data4.chi_mark, data4.mu_mark)
    assert point.regime == "size_control"
    assert data4.g_plus == point.final_size and data4.g_minus == point.collapse_threshold


def test_fig4a_trajectories_above_g_minus_reach_one_size(data4):
    above = data4.above
    assert above.sum() >= 5 and np.all(data4.g0[above] > data4.g_minus)
    assert set(data4.outcome[above]) == {"size_control"}
    np.testing.assert_allclose(data4.g_final[above], data4.g_plus, rtol=1e-8)
    # the start below the basin edge collapses (the caption's "independently of initial
    # conditions" holds above g_minus only)
    assert np.all(data4.outcome[~above] == "collapse")
    assert data4.g.shape == (len(data4.g0), len(data4.t))


def test_fig4c_has_no_size_control(data4):
    c = data4.c
    assert c.chi == 0.0
    assert c.mu_collapse == c.mu_unbounded == -BAR.c_hat
    assert not np.any(c.regime == 1)
    assert np.all(c.final_size[c.mu < -BAR.c_hat] == 0)
    assert np.all(np.isinf(c.final_size[c.mu > -BAR.c_hat]))
    assert list(c.rhs.regime) == [0, 2]  # mu* = 0.3 collapses, mu* = 1 grows without bound


def test_fig9b_no_finite_size_without_mechanics(data9):
    """The caption claims a finite size at p = 0; at mu* = 0.7, chi = 1 growth is unbounded."""
    _assert_plain(data9)
    assert data9.p[0] == 0.0 and data9.c_hat[0] == 0.0
    assert data9.regime[0] == 2
    assert data9.rate_min_at_zero_load == pytest.approx(3 * (0.7 - 0.5))
    assert np.all(data9.rate[:, 0] > 0)


def test_fig9b_size_control_interval(data9):
    lo, hi = data9.p_collapse, data9.p_unbounded
    assert -1.5 < lo < hi < 0
    for p, regime in ((hi + 1e-9, "unbounded"), (hi - 1e-9, "size_control"),
                      (lo + 1e-9, "size_control"), (lo - 1e-9, "collapse")):
        model = ReducedModel("sphere", kappa=1.0, load=p)
        assert fixed_points(model, data9.chi, data9.mu).regime == regime
    inside = (data9.p >= lo) & (data9.p < hi)
    assert np.all(data9.regime[inside] == 1)
    assert np.all(data9.regime[data9.p > hi] == 2) and np.all(data9.regime[data9.p < lo] == 0)


def test_fig9b_size_decreases_with_compression(data9):
    p, g_plus, g_minus = data9.branch_p, data9.branch_g_plus, data9.branch_g_minus
    assert np.all(np.diff(p) < 0)              # compression increases along the branch
    assert np.all(np.diff(g_plus) < 0)         # the final size decreases
    assert np.all(g_minus <= g_plus) and np.all(np.diff(g_minus) > 0)
    assert g_plus[-1] == pytest.approx(0.5, rel=1e-3)  # fold at the collapse edge
    # the equilibria are zeros of the sampled rate: sign change across g_plus
    for q, g in zip(p[::25], g_plus[::25]):
        c_hat = ReducedModel("sphere", kappa=1.0, load=float(q)).c_hat
        rate = [3 * (data9.mu + data9.chi * h(x) + c_hat) for x in (g * 0.99, g * 1.01)]
        assert rate[0] > 0 > rate[1]


def test_fig9a_sketch_is_non_monotonic(data9):
    s, r = data9.sketch_stress, data9.sketch_rate
    assert np.all(r[s < 0] < 0)                                   # compression resorbs
    assert data9.sketch_optimum > 0 and s[np.argmax(r)] == pytest.approx(data9.sketch_optimum,
                                                                       abs=0.05)
    assert r[-1] < 0                                              # strong tension resorbs


@pytest.mark.parametrize("module", list(FIGURES.values()))
def test_quality_is_validated(module):
    with pytest.raises(ParameterError, match="`quality`"):
        module.compute("final")


def test_registry_in_paper_order():
    assert list(FIGURES) == ["fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8",
                             "table1", "fig9"]


def test_build_writes_fig2(tmp_path):
    lines = []
    records = build(tmp_path, only=["fig2"], progress=lines.append)
    assert [r.name for r in records] == ["fig2"]
    png, pdf = tmp_path / "fig2.png", tmp_path / "fig2.pdf"
    assert records[0].files == (png, pdf)
    assert png.stat().st_size > 0 and pdf.stat().st_size > 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and pdf.read_bytes()[:5] == b"%PDF-"
    assert len(lines) == 1 and lines[0].startswith("[1/1] fig2 ... ") and str(png) in lines[0]
    assert "fig2" in summary(records) and "total" in summary(records)


def test_build_rejects_unknown_names(tmp_path):
    valid = "fig1, fig2, fig3, fig4, fig5, fig6, fig7, fig8, table1, fig9"
    with pytest.raises(ParameterError, match=f"`only`.*fig10.*{valid}"):
        build(tmp_path, only=["fig2", "fig10"], progress=None)
    with pytest.raises(ParameterError, match="`quality`"):
        build(tmp_path, quality="final", progress=None)
    assert not any(tmp_path.iterdir())  # nothing computed or written


def test_build_passes_jobs_and_cache_to_the_figures_that_take_them(tmp_path, monkeypatch):
    """fig7's ``compute`` takes ``jobs`` and ``cache``; fig2's takes neither and is called as
    before. ``sizecontrol figures --jobs/--no-cache/--cache-dir`` come here."""
    import types

    import paper_figs.build as build_module
    from analysis.cli import main
    from analysis.runtime.cache import ResultCache

    seen = {}

    def compute(quality="draft", *, cache=None, jobs=None):
        seen.update(quality=quality, cache=cache, jobs=jobs)
        return None

    def plot(data, stem):
        files = [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
        for f in files:
            f.write_bytes(b"x")
        return files

    fake = types.SimpleNamespace(compute=compute, plot=plot)
    monkeypatch.setitem(build_module.FIGURES, "fig7", fake)
    build(tmp_path, only=["fig7", "fig2"], progress=None, jobs=3,
          cache=ResultCache(tmp_path / "c", enabled=False))
    assert seen["jobs"] == 3 and seen["cache"].root == tmp_path / "c"
    assert not seen["cache"].enabled
    assert main(["figures", "--only", "fig7", "--out", str(tmp_path / "out"), "--jobs", "1",
                 "--cache-dir", str(tmp_path / "d"), "--json"]) == 0
    assert seen["jobs"] == 1 and seen["cache"].root == tmp_path / "d" and seen["cache"].enabled
    assert main(["figures", "--only", "fig7", "--out", str(tmp_path / "out"), "--no-cache",
                 "--json"]) == 0
    assert not seen["cache"].enabled
    with pytest.raises(ParameterError, match="`jobs`"):
        build(tmp_path, only=["fig7"], progress=None, jobs=0)


def test_fig7_jobs_default_to_its_settings():
    import inspect

    from paper_figs import fig7

    assert inspect.signature(fig7.compute).parameters["jobs"].default is None
    assert fig7.SETTINGS["draft"]["jobs"] == 2
