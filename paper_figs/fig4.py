"""Fig. 4: dynamics and final size of a bar growing uniaxially (``fig:1D-model``).

Caption parameters: ``kappa = 1``, ``F_ext = -1`` (compression), "``mu* = 1``". The reduced law is
``eq:homogeneous-bar-short``, ``d log gamma_z/dt = mu* + chi h(gamma_z) + c_hat`` with ``c_hat``
from the force balance ``eq:implicit-alpha-alphaZ`` (physical branch,
:class:`analysis.reduced.model.ReducedModel`). The bar has one growing direction, so the package's time
(that of the tensor law) equals the paper's here.

* **A** the region diagram in ``(mu*, chi)`` (:meth:`analysis.reduced.regions.RegionDiagram.plot`),
  ``chi`` in ``[0, 10]``, the marked point ``(mu*, chi) = (1, 2)`` and an inset of trajectories
  ``|G|(t)`` there (:func:`analysis.reduced.trajectories.trajectories`).
* **B** final size against ``mu*`` at ``chi = 2`` with the right-hand side ``f(|G|)`` as insets at
  ``mu* = 0.3`` (collapse), ``1`` (size control, the marked point), ``2.3`` (unbounded).
* **C** the same at ``chi = 0`` (classical theory): collapse for ``mu* < -c_hat`` and unbounded
  growth above, no size-control interval; insets at ``mu* = 0.3`` and ``mu* = 1``.

The choices where the caption is silent or ambiguous (the marked point's ``chi``, the starts of
the inset, the resampling, the axes) and the values of ``c_hat``, the boundaries and the roots
``g_minus``, ``g_plus``: docs/figures.md, Fig. 4.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.reduced.fixed_points import fixed_points
from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import regions
from analysis.reduced.trajectories import trajectories

from ._common import (
    REGIME_LABELS,
    FinalSizeSlice,
    check_quality,
    draw_final_size,
    final_size_slice,
    new_figure,
    save,
)

__all__ = ["CHI_MARK", "F_EXT", "KAPPA", "MU_MARK", "Fig4Data", "compute", "model", "plot"]

KAPPA = 1.0
F_EXT = -1.0
MU_MARK = 1.0
CHI_MARK = 2.0
CHI_MAX = 10.0
DIAGRAM_MU_RANGE = (-2.5, 8.5)
MU_RANGE = (-0.3, 2.8)
REPRESENTATIVE_B = (0.3, MU_MARK, 2.3)
REPRESENTATIVE_C = (0.3, MU_MARK)
G0_ABOVE = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
G0_BELOW = (0.1,)
Y_MAX = 6.0
INSET_G_MIN, INSET_G_MAX = 0.03, 12.0  # vertical range of the trajectory inset
_SAMPLES = {"draft": (400, 200, 300), "paper": (4000, 800, 1500)}  # mu, inset, time samples


def model() -> ReducedModel:
    """The bar of the figure: ``kappa = 1``, ``F_ext = -1``."""
    return ReducedModel("bar", kappa=KAPPA, load=F_EXT)


@dataclass(frozen=True, eq=False)
class Fig4Data:
    """Data of Fig. 4.

    Attributes
    ----------
    c_hat : the bar's constant at ``kappa = 1, F_ext = -1``.
    chi_diagram, mu_collapse, mu_unbounded : (n,) the analytic V of panel A.
    mu_mark, chi_mark : the marked point; ``g_minus``, ``g_plus`` its two roots.
    g0 : (k,) initial sizes; ``above`` (k,) bool, start above ``g_minus``.
    g_final : (k,) last size of each run (from the integrator); ``outcome`` (k,) str.
    t : (m,) common time grid of the inset; ``g`` (k, m) sizes on it (NaN after a collapse).
    b, c : the final-size slices at ``chi = chi_mark`` and ``chi = 0``.
    """

    c_hat: float
    chi_diagram: np.ndarray
    mu_collapse: np.ndarray
    mu_unbounded: np.ndarray
    mu_mark: float
    chi_mark: float
    g_minus: float
    g_plus: float
    g0: np.ndarray
    above: np.ndarray
    g_final: np.ndarray
    outcome: np.ndarray
    t: np.ndarray
    g: np.ndarray
    b: FinalSizeSlice
    c: FinalSizeSlice


def _settle_time(run, g_final: float, tol: float = 0.01) -> float:
    """First time after which ``run`` stays within ``tol`` (in log) of ``g_final``."""
    off = np.flatnonzero(np.abs(np.log(run.g / g_final)) > tol)
    return float(run.t[min(off[-1] + 1, len(run.t) - 1)]) if off.size else 0.0


def _resample(run, t, outcome) -> np.ndarray:
    log_g = np.interp(t, run.t, np.log(run.g))
    if outcome == "collapse":
        log_g[t > run.t[-1]] = np.nan
    return np.exp(log_g)


def compute(quality: str = "draft") -> Fig4Data:
    """Region diagram, trajectories at the marked point and the two final-size slices."""
    n_mu, n_inset, n_t = _SAMPLES[check_quality(quality)]
    bar = model()
    chi = np.linspace(0.0, CHI_MAX, 201 if quality == "draft" else 1001)
    diagram = regions(bar, chi)
    point = fixed_points(bar, CHI_MARK, MU_MARK)
    if point.regime != "size_control":  # the marked point must show size control
        raise RuntimeError(f"marked point (mu*, chi) = ({MU_MARK}, {CHI_MARK}) is "
                             f"{point.regime}, not size control")
    g_minus, g_plus = point.collapse_threshold, point.final_size
    g0 = np.array(G0_BELOW + G0_ABOVE)
    runs = trajectories(bar, CHI_MARK, MU_MARK, g0, t_end=1e3).runs
    outcome = np.array([run.outcome for run in runs])
    g_final = np.array([run.g_final for run in runs])
    # time axis of the inset: until every controlled run is within 1 % of g_plus
    settle = [_settle_time(run, g_plus) for run in runs if run.outcome == "size_control"]
    gone = [float(run.t[np.argmax(run.g < INSET_G_MIN)]) for run in runs
            if run.outcome == "collapse"]  # time a collapsing run leaves the inset's frame
    t_show = 1.15 * max(settle + gone)
    t = np.linspace(0.0, min(t_show, 1e3), n_t)
    g = np.array([_resample(run, t, o) for run, o in zip(runs, outcome)])
    b = final_size_slice(bar, CHI_MARK, MU_RANGE, REPRESENTATIVE_B, n=n_mu, g_max_inset=4.0,
                         n_inset=n_inset)
    c = final_size_slice(bar, 0.0, MU_RANGE, REPRESENTATIVE_C, n=n_mu, g_max_inset=4.0,
                         n_inset=n_inset)
    return Fig4Data(float(bar.c_hat), chi, diagram.mu_collapse, diagram.mu_unbounded, MU_MARK,
                    CHI_MARK, float(g_minus), float(g_plus), g0, g0 > g_minus, g_final, outcome,
                    t, g, b, c)


def _panel_a(ax, data: Fig4Data) -> None:
    regions(model(), data.chi_diagram).plot(ax, mu_range=DIAGRAM_MU_RANGE, chi_max=CHI_MAX,
                                            points=[(data.mu_mark, data.chi_mark)], legend=False)
    ax.set_title("")
    ax.set_xlabel(r"$\widehat{\mu}^*$")
    ax.set_ylabel(r"$\widehat{\chi}$")
    ax.text(2.6, 7.0, REGIME_LABELS["size_control"], ha="center", fontsize=8)
    ax.text(-1.6, 7.0, REGIME_LABELS["collapse"], ha="center", fontsize=8)
    ax.text(6.6, 9.0, "unbounded\ngrowth", ha="center", fontsize=8)
    ax.annotate("classical theory\n" r"($\widehat{\chi}=0$): no size control",
                xy=(-data.c_hat, 0.0), xytext=(-2.2, 1.2), fontsize=7,
                arrowprops={"arrowstyle": "->", "lw": 0.7})
    ax.annotate(rf"$(\widehat{{\mu}}^*,\widehat{{\chi}})=({data.mu_mark:g},{data.chi_mark:g})$",
                xy=(data.mu_mark, data.chi_mark), xytext=(1.6, 3.3), fontsize=7,
                arrowprops={"arrowstyle": "-", "lw": 0.6})
    inset = ax.inset_axes([0.56, 0.07, 0.41, 0.36], zorder=6)
    for k in range(len(data.g0)):
        if data.above[k]:
            inset.plot(data.t, data.g[k], lw=1.1)
        else:
            inset.plot(data.t, data.g[k], color="0.45", lw=1.1, ls=":")
    inset.axhline(data.g_plus, color="k", lw=0.6)
    inset.axhline(data.g_minus, color="k", lw=0.6, ls="--")
    inset.set_yscale("log")
    inset.set_ylim(INSET_G_MIN, INSET_G_MAX)
    inset.set_xlim(0.0, float(data.t[-1]))
    inset.text(0.98, data.g_plus * 1.15, r"$g_+$", transform=inset.get_yaxis_transform(),
               ha="right", va="bottom", fontsize=6)
    inset.text(0.98, data.g_minus * 1.15, r"$g_-$", transform=inset.get_yaxis_transform(),
               ha="right", va="bottom", fontsize=6)
    below = np.flatnonzero(~data.above)
    if below.size:
        inset.text(0.3 * float(data.t[-1]), 0.045, r"start below $g_-$: collapse", fontsize=5.5,
                   color="0.3", va="center")
    inset.tick_params(labelsize=5.5, length=2, pad=1)
    inset.set_xlabel(r"$\widehat{t}$ (time of the tensor law)", fontsize=6, labelpad=0)
    inset.set_ylabel(r"$|\mathbb{G}| = \gamma_z$", fontsize=6, labelpad=0)
    inset.set_title(rf"trajectories at $\widehat{{\mu}}^*={data.mu_mark:g}$, "
                    rf"$\widehat{{\chi}}={data.chi_mark:g}$", fontsize=6, pad=2)
    inset.patch.set_alpha(0.95)


def plot(data: Fig4Data, path):
    """Draw Fig. 4 to ``<path>.png`` and ``<path>.pdf``; return both paths."""
    fig = new_figure((12.0, 7.6))
    ax_a = fig.add_axes([0.055, 0.08, 0.40, 0.86])
    ax_b = fig.add_axes([0.53, 0.57, 0.45, 0.37])
    ax_c = fig.add_axes([0.53, 0.08, 0.45, 0.37])
    _panel_a(ax_a, data)
    rhs_label = r"insets: $f=\widehat{\mu}^*+\widehat{\chi}\,h(\gamma_z)+\widehat{c}$"
    draw_final_size(ax_b, data.b, y_max=Y_MAX,
                    inset_bounds=([0.09, 0.40, 0.19, 0.36], [0.38, 0.52, 0.19, 0.36],
                                  [0.74, 0.36, 0.19, 0.36]),
                    legend_loc="lower right", rhs_label=rhs_label)
    draw_final_size(ax_c, data.c, y_max=Y_MAX,
                    inset_bounds=([0.09, 0.40, 0.19, 0.36], [0.47, 0.30, 0.19, 0.36]),
                    legend_loc="lower right", rhs_label=rhs_label)
    for ax, letter in ((ax_a, "A"), (ax_b, "B"), (ax_c, "C")):
        ax.text(-0.06 if ax is not ax_a else -0.1, 1.02, letter, transform=ax.transAxes,
                fontsize=13, fontweight="bold", va="bottom")
    for ax, label in ((ax_b, rf"$\widehat{{\chi}}={data.b.chi:g}$"),
                      (ax_c, r"$\widehat{\chi}=0$ (classical theory)")):
        ax.text(0.02, 0.15, label, transform=ax.transAxes, fontsize=9, ha="left",
                va="center")
    fig.text(0.055, 0.975, rf"uniaxially growing bar, $\widehat{{\kappa}}={KAPPA:g}$, "
             rf"$\widehat{{F}}_{{ext}}={F_EXT:g}$ ($\widehat{{c}}={data.c_hat:.4f}$)",
             fontsize=9, va="top")
    return save(fig, path)
