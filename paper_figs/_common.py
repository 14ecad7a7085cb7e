"""Helpers shared by the figure modules: the ``quality`` check, figure creation and saving, and the
right-hand-side insets and regime bands of the final-size panels (Figs. 2, 4B, 4C).

Plotting helpers import matplotlib on demand and draw on a :class:`matplotlib.figure.Figure`
attached to an Agg canvas, never through pyplot's global state: building a figure neither
changes the user's backend nor leaves figures open.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.reduced.fixed_points import size_curve
from analysis.reduced.model import ReducedModel, h
from analysis.reduced.regions import REGIME_COLORS, REGIMES
from symbolic.errors import ParameterError
from symbolic.files import save_figure

from . import QUALITIES

__all__ = [
    "DPI",
    "model_text",
    "QUALITIES",
    "PAPER_MODEL_COLOR",
    "PAPER_MODEL_N",
    "REGIME_LABELS",
    "WELL_POSED_COLOR",
    "WELL_POSED_GRIDS",
    "FinalSizeSlice",
    "ParameterError",
    "RhsCurves",
    "check_quality",
    "draw_final_size",
    "draw_regime_bands",
    "draw_rhs_inset",
    "final_size_slice",
    "new_figure",
    "rhs_curves",
    "save",
]

#: accepted values of every ``compute(quality=...)``
#: resolution of the PNG files
DPI = 150
#: colour of the well-posed model (a gradient regularisation of growth) in Figs. 6, 7 and 8
WELL_POSED_COLOR = "#5b2a86"
#: colour of the paper's model where Figs. 6 and 8 draw it thinly for comparison
PAPER_MODEL_COLOR = "0.15"
#: the well-posed model's two grids (coarse, fine) at each quality in Figs. 6, 7 and 8: both
#: resolve the well-posed model's length 0.1 (``N ell_g >= 5``,
#: :data:`spheroid.results.grid_dependence.RESOLVED_CELLS`); the fine one is drawn, the coarse one gives
#: the grid difference each panel states
WELL_POSED_GRIDS = {"draft": (50, 100), "paper": (100, 200)}
#: the paper's model's grid where Figs. 6 and 8 draw it for comparison: the paper's likely
#: resolution (Fig. 7's paper build uses it too)
PAPER_MODEL_N = 50
#: legend / band labels of the regimes
REGIME_LABELS = {"collapse": "collapse", "size_control": "size control",
                 "unbounded": "unbounded growth"}
#: colour of the right-hand-side curves (the paper: "shown as a blue curve in the insets")
RHS_COLOR = "#1f4e9c"


def model_text(params) -> str:
    """The model of ``params`` in a caption (:func:`spheroid.results.provenance.model_label`:
    ``"paper model"``, or the fields in which it differs from it as ``name=value``)."""
    from spheroid.results.provenance import model_label

    return model_label(params)


def check_quality(quality) -> str:
    """Return ``quality`` if it is ``"draft"`` or ``"paper"``; raise :class:`ParameterError`."""
    if not isinstance(quality, str) or quality not in QUALITIES:
        raise ParameterError(f"`quality` must be one of {', '.join(map(repr, QUALITIES))}, "
                             f"got {quality!r}")
    return quality


def new_figure(figsize):
    """A matplotlib Figure on an Agg canvas (no pyplot, no global state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def save(fig, path, params=None) -> list[Path]:
    """Write ``<path>.png`` (``DPI``) and ``<path>.pdf``; ``path`` is a stem (a ``.png`` or
    ``.pdf`` suffix is dropped). Creates the directory. Returns ``[png, pdf]``. Both files'
    metadata carry the figure's name as title, the package version and, with ``params``, the
    model (:func:`spheroid.results.provenance.figure_metadata`)."""
    from spheroid.results.provenance import figure_metadata

    stem = Path(path)
    if stem.suffix.lower() in (".png", ".pdf"):
        stem = stem.with_suffix("")
    stem.parent.mkdir(parents=True, exist_ok=True)
    png = stem.parent / f"{stem.name}.png"
    pdf = stem.parent / f"{stem.name}.pdf"
    # atomically: a failed write keeps the previous file
    save_figure(fig, png, dpi=DPI, metadata=figure_metadata(stem.name, params, "png"))
    save_figure(fig, pdf, metadata=figure_metadata(stem.name, params, "pdf"))
    return [png, pdf]


# ----------------------------------------------------------------------- right-hand-side insets
@dataclass(frozen=True, eq=False)
class RhsCurves:
    """The right-hand side ``f(g) = mu + chi h(g) + c_hat`` at a few representative points.

    ``d log g/dt = n f(g)``; ``f`` is the paper's printed right-hand side (``n`` = 3 for isotropic
    growth is a rescaling of time and does not move the zeros).

    Attributes
    ----------
    mu : (k,) the representative ``mu*``; ``chi`` and ``c_hat`` are shared.
    regime : (k,) regime index (0 collapse, 1 size control, 2 unbounded), analytic.
    g : (m,) the sizes at which ``f`` is sampled (from 0).
    f : (k, m) the right-hand side.
    final_size, g_minus : (k,) the final size (0, g_plus or inf) and the unstable root
        (NaN outside size control).
    """

    chi: float
    c_hat: float
    mu: np.ndarray
    regime: np.ndarray
    g: np.ndarray
    f: np.ndarray
    final_size: np.ndarray
    g_minus: np.ndarray


def rhs_curves(model: ReducedModel, chi: float, mus, g_max: float, n: int) -> RhsCurves:
    """Sample ``f(g) = mu + chi h(g) + c_hat`` on ``[0, g_max]`` for every ``mu`` in ``mus``."""
    mu = np.asarray(mus, dtype=float)
    g = np.linspace(0.0, g_max, n)
    f = mu[:, None] + chi * h(g)[None, :] + model.c_hat
    curve = size_curve(model, chi, mu)
    g_minus = np.where(curve.regime == 1, curve.collapse_threshold, np.nan)
    return RhsCurves(float(chi), float(model.c_hat), mu, np.asarray(curve.regime), g, f,
                     np.asarray(curve.final_size, dtype=float), g_minus)


def draw_regime_bands(ax, edges, mu_range, *, labels=True, label_offset=5.0):
    """Colour ``ax`` in vertical bands: collapse below ``edges[0]``, size control up to
    ``edges[1]``, unbounded above (``edges[0] == edges[1]`` leaves no size-control band)."""
    lo, hi = mu_range
    bounds = [lo, min(max(edges[0], lo), hi), min(max(edges[1], lo), hi), hi]
    for k, regime in enumerate(REGIMES):
        left, right = bounds[k], bounds[k + 1]
        if right <= left:
            continue
        ax.axvspan(left, right, color=REGIME_COLORS[regime], lw=0, zorder=0)
        if labels:
            ax.annotate(REGIME_LABELS[regime], xy=(0.5 * (left + right), 1.0),
                        xycoords=("data", "axes fraction"), xytext=(0, label_offset),
                        textcoords="offset points", ha="center", va="bottom", fontsize=8)
    for edge in sorted(set(edges)):
        if lo < edge < hi:
            ax.axvline(edge, color="k", lw=0.8, zorder=1)
    ax.set_xlim(lo, hi)


def draw_rhs_inset(parent, bounds, curves: RhsCurves, k: int, *, ylabel=True, fontsize=6):
    """Inset axes at ``bounds`` (axes fraction ``[x0, y0, w, h]`` of ``parent``) with
    ``f(g)`` of representative point ``k``, the zero line and the fixed points
    (filled: stable, open: unstable). Returns the inset Axes."""
    ax = parent.inset_axes(bounds, zorder=6)
    f = curves.f[k]
    ax.axhline(0.0, color="k", lw=0.6)
    ax.plot(curves.g, f, color=RHS_COLOR, lw=1.3)
    regime = int(curves.regime[k])
    if regime == 1:
        ax.plot([curves.g_minus[k]], [0.0], "o", mfc="white", mec="k", ms=3.5, mew=0.8)
        ax.plot([curves.final_size[k]], [0.0], "o", color="k", ms=3.5)
    span = max(float(np.max(np.abs(f))), 1e-12)
    low, high = min(float(f.min()), 0.0), max(float(f.max()), 0.0)
    pad = 0.12 * span
    ax.set_ylim(low - pad, high + pad)
    ax.set_xlim(0.0, float(curves.g[-1]))
    ax.tick_params(labelsize=fontsize - 0.5, length=2, pad=1)
    ax.set_xlabel(r"$|\mathbb{G}|$", fontsize=fontsize, labelpad=0)
    if ylabel:
        ax.set_ylabel(r"$f$", fontsize=fontsize, labelpad=1)
    ax.set_title(rf"$\widehat{{\mu}}^*={curves.mu[k]:.3g}$: {REGIME_LABELS[REGIMES[regime]]}",
                 fontsize=fontsize, pad=2)
    ax.patch.set_alpha(0.92)
    return ax


# ----------------------------------------------------------------------- final size against mu*
@dataclass(frozen=True, eq=False)
class FinalSizeSlice:
    """Final size against ``mu*`` at fixed ``chi`` (a horizontal slice of a region diagram).

    Attributes
    ----------
    chi, c_hat : the growth penalty and the mechanical constant of the model.
    mu_collapse, mu_unbounded : the analytic boundaries (``analysis.reduced.regions.regions``).
    mu : (n,) sorted samples of ``mu*`` (refined next to the boundaries).
    regime : (n,) 0 collapse, 1 size control, 2 unbounded.
    final_size : (n,) 0, ``g_plus`` or ``inf``; the limit from any start above ``g_minus``.
    g_minus : (n,) the unstable root, the edge of the basin (NaN outside size control).
    rhs : right-hand sides at the representative points (the insets).
    """

    chi: float
    c_hat: float
    mu_collapse: float
    mu_unbounded: float
    mu: np.ndarray
    regime: np.ndarray
    final_size: np.ndarray
    g_minus: np.ndarray
    rhs: RhsCurves

    @property
    def mu_range(self) -> tuple[float, float]:
        return float(self.mu[0]), float(self.mu[-1])


def final_size_slice(model: ReducedModel, chi: float, mu_range, representative, *, n: int,
                     g_max_inset: float, n_inset: int) -> FinalSizeSlice:
    """Sample the final size of ``model`` at ``chi`` for ``mu*`` in ``mu_range``."""
    from analysis.reduced.regions import regions

    diagram = regions(model, [chi])
    mu_c, mu_u = float(diagram.mu_collapse[0]), float(diagram.mu_unbounded[0])
    lo, hi = map(float, mu_range)
    refine = np.geomspace(1e-9, 1e-1, max(n // 10, 8)) * (hi - lo)
    mu = np.concatenate([np.linspace(lo, hi, n), [mu_c], mu_c + refine, mu_u - refine])
    mu = np.unique(mu[(mu >= lo) & (mu <= hi)])
    if chi == 0:  # mu = -c_hat at chi = 0 is degenerate (every size neutral): leave it out
        mu = mu[mu + model.c_hat != 0]
    curve = size_curve(model, chi, mu)
    g_minus = np.where(curve.regime == 1, curve.collapse_threshold, np.nan)
    return FinalSizeSlice(float(chi), float(model.c_hat), mu_c, mu_u, mu,
                          np.asarray(curve.regime), np.asarray(curve.final_size, dtype=float),
                          g_minus, rhs_curves(model, chi, representative, g_max_inset, n_inset))


def draw_final_size(ax, data: FinalSizeSlice, *, y_max: float, inset_bounds, legend_loc=None,
                    legend_title=None, rhs_label=None):
    """Final-size panel: regime bands, ``g_plus`` (solid), ``g_minus`` (dashed), final size 0 in
    the collapse band, black circles at the representative points and their ``f(g)`` insets at
    ``inset_bounds`` (one ``[x0, y0, w, h]`` in axes fraction per point)."""
    draw_regime_bands(ax, (data.mu_collapse, data.mu_unbounded), data.mu_range)
    control = data.regime == 1
    collapse = data.regime == 0
    final_label = (r"final size (stable root $g_+$, or 0)" if control.any()
                   else "final size 0 (collapse)")
    if control.any():
        ax.plot(data.mu[control], data.final_size[control], color="k", lw=2.0, zorder=3,
                label=final_label)
        final_label = None
    ax.plot(data.mu[collapse], np.zeros(collapse.sum()), color="k", lw=2.0, zorder=3,
            solid_capstyle="butt", label=final_label, clip_on=False)
    if control.any():
        ax.plot(data.mu[control], data.g_minus[control], color="k", lw=1.2, ls="--", zorder=3,
                label=r"unstable root $g_-$ (basin edge)")
    rhs = data.rhs
    for k, mu in enumerate(rhs.mu):
        regime = int(rhs.regime[k])
        if regime == 2:
            ax.plot([mu], [y_max], "o", color="k", ms=6, clip_on=False, zorder=8)
            ax.annotate("", xy=(mu, y_max), xytext=(mu, 0.89 * y_max),
                        arrowprops={"arrowstyle": "->", "lw": 1.2}, zorder=8)
            ax.text(mu, 0.875 * y_max, r"$|\mathbb{G}|\to\infty$", ha="center", va="top",
                    fontsize=8)
        else:
            ax.plot([mu], [rhs.final_size[k]], "o", color="k", ms=6, clip_on=False, zorder=8)
        draw_rhs_inset(ax, inset_bounds[k], rhs, k)
    ax.set_ylim(0.0, y_max)
    ax.set_xlabel(r"$\widehat{\mu}^*$")
    ax.set_ylabel(r"final size $|\mathbb{G}|$")
    if rhs_label is not None:
        ax.plot([], [], color=RHS_COLOR, lw=1.3, label=rhs_label)
    if legend_loc is not None:
        anchor = (1.0, 0.03) if legend_loc == "lower right" else None
        ax.legend(loc=legend_loc, bbox_to_anchor=anchor, fontsize=7, framealpha=0.9,
                  title=legend_title, title_fontsize=7)
