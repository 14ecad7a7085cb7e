"""Fig. 9: Shraiman's mechanical feedback compared with the present model
(``fig:shraiman-vs-us``).

Caption parameters (panel B): ``mu* = 0.7``, ``chi = 1``, ``kappa = 1``; the homogeneous sphere
(``eq:homogeneous-dynamics-short``) under the pressure ``p_ext`` (negative compresses), ``c_hat``
from ``eq:detA-positive-root`` and ``eq:c-definition`` (:class:`analysis.reduced.model.ReducedModel`).

* **A** a *qualitative* sketch of Shraiman's non-monotonic feedback, adapted from Hufnagel et al.
  (2007), Fig. 3: a bell ``(1 + c) exp(-((s - s0)/w)^2) - c``; it carries no data.
* **B** the growth rate ``d log|G|/dt = 3 (mu* + chi h(|G|) + c_hat(p_ext))`` as a colour map
  over ``(p_ext, |G|)``, ``p_ext`` from 0 down to ``-1.5``, with the equilibria (the analytic
  roots, :func:`analysis.reduced.fixed_points.size_curve`): ``g_plus`` solid, ``g_minus`` dashed.

**Discrepancy with the caption.** The caption says a finite size is reached at ``p = 0``; at its
parameters ``f >= mu* - chi/2 > 0`` there and the body grows without bound. The ``p_ext``
interval of size control is computed in :func:`compute` (bisection on ``p_ext``) and marked;
the parameters are not changed. The argument, the interval and the other choices:
docs/figures.md, Fig. 9.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from analysis.reduced.fixed_points import size_curve
from analysis.reduced.model import ReducedModel, h
from analysis.reduced.regions import REGIME_COLORS, REGIMES, classify

from ._common import REGIME_LABELS, check_quality, new_figure, save

__all__ = ["CHI", "KAPPA", "MU", "P_MIN", "Fig9Data", "compute", "load_boundary", "plot"]

MU = 0.7
CHI = 1.0
KAPPA = 1.0
P_MIN = -1.5
G_RANGE = (1e-3, 1e2)
_SAMPLES = {"draft": (121, 160, 200), "paper": (601, 600, 1000)}  # p map, |G| map, branch


@dataclass(frozen=True, eq=False)
class Fig9Data:
    """Data of Fig. 9.

    Attributes
    ----------
    sketch_stress, sketch_rate : (k,) the qualitative curve of panel A; ``sketch_optimum`` the
        stress of the maximal rate (> 0, tension).
    mu, chi, kappa : parameters of panel B; ``directions`` = 3 (``d log|G|/dt = 3 f``).
    p : (n,) ``p_ext`` from 0 down to ``P_MIN`` (compression increasing); ``c_hat`` (n,).
    regime : (n,) 0 collapse, 1 size control, 2 unbounded, at each ``p``.
    g : (m,) sizes; ``rate`` (m, n) ``d log|G|/dt`` on the grid.
    p_collapse, p_unbounded : the size-control interval is ``[p_collapse, p_unbounded)``.
    branch_p : (b,) ``p`` inside that interval, decreasing; ``branch_g_plus`` (stable, the final
        size), ``branch_g_minus`` (unstable) the equilibria there.
    rate_min_at_zero_load : ``inf_|G| d log|G|/dt`` at ``p = 0``: ``3 (mu - chi/2) > 0``, so
        the body grows without bound without mechanical feedback.
    """

    sketch_stress: np.ndarray
    sketch_rate: np.ndarray
    sketch_optimum: float
    mu: float
    chi: float
    kappa: float
    directions: int
    p: np.ndarray
    c_hat: np.ndarray
    regime: np.ndarray
    g: np.ndarray
    rate: np.ndarray
    p_collapse: float
    p_unbounded: float
    branch_p: np.ndarray
    branch_g_plus: np.ndarray
    branch_g_minus: np.ndarray
    rate_min_at_zero_load: float


def _sphere(p: float) -> ReducedModel:
    return ReducedModel("sphere", kappa=KAPPA, load=float(p))


def load_boundary(target_c_hat: float, lo: float = P_MIN, hi: float = 0.0) -> float:
    """The pressure in ``[lo, hi]`` at which ``c_hat(p_ext) = target_c_hat`` (bisection;
    ``c_hat`` increases with ``p_ext``). Returns the end of the interval nearest to it if the
    target is outside ``c_hat([lo, hi])``."""
    if _sphere(lo).c_hat >= target_c_hat:
        return lo
    if _sphere(hi).c_hat < target_c_hat:
        return hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if _sphere(mid).c_hat < target_c_hat:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 4e-16 * max(1.0, abs(mid)):
            break
    return hi  # the smallest p with c_hat >= target, to rounding


def _sketch(n: int):
    optimum, width = 1.0, 1.0
    decay = math.exp(-(optimum / width) ** 2)
    offset = decay / (1.0 - decay)  # so that the rate vanishes at s = 0 and s = 2 s0
    stress = np.linspace(-2.5, 4.5, n)
    rate = (1.0 + offset) * np.exp(-((stress - optimum) / width) ** 2) - offset
    return stress, rate, optimum


def compute(quality: str = "draft") -> Fig9Data:
    """The sketch of panel A and the growth-rate map and equilibria of panel B."""
    n_p, n_g, n_branch = _SAMPLES[check_quality(quality)]
    stress, sketch_rate, optimum = _sketch(400)
    directions = _sphere(0.0).directions
    p = np.linspace(0.0, P_MIN, n_p)
    c_hat = np.array([_sphere(q).c_hat for q in p])
    regime = np.array([int(classify(_sphere(q), CHI, MU)) for q in p])
    g = np.geomspace(*G_RANGE, n_g)
    rate = directions * (MU + CHI * h(g)[:, None] + c_hat[None, :])
    # size control <=> -mu - 5 chi/54 <= c_hat < chi/2 - mu  (analysis.reduced.regions)
    p_collapse = load_boundary(-MU - CHI * float(h(0.5)))
    p_unbounded = load_boundary(CHI / 2 - MU)
    refine = np.geomspace(1e-9, 1e-1, max(n_branch // 8, 8)) * (p_unbounded - p_collapse)
    branch_p = np.concatenate([np.linspace(p_unbounded, p_collapse, n_branch),
                               p_unbounded - refine, p_collapse + refine])
    branch_p = np.unique(branch_p[(branch_p >= p_collapse) & (branch_p <= p_unbounded)])[::-1]
    plus, minus, keep = [], [], []
    for q in branch_p:
        curve = size_curve(_sphere(q), CHI, MU)
        keep.append(int(curve.regime) == 1)
        plus.append(float(curve.final_size))
        minus.append(float(curve.collapse_threshold))
    keep = np.array(keep)
    rate_min = directions * (MU + CHI * float(h(0.0)) + _sphere(0.0).c_hat)
    return Fig9Data(stress, sketch_rate, optimum, MU, CHI, KAPPA, directions, p, c_hat, regime, g,
                    rate, float(p_collapse), float(p_unbounded), branch_p[keep],
                    np.array(plus)[keep], np.array(minus)[keep], float(rate_min))


def _panel_a(ax, data: Fig9Data) -> None:
    s, r = data.sketch_stress, data.sketch_rate
    ax.axhline(0.0, color="k", lw=0.8)
    ax.axvline(0.0, color="0.5", lw=0.6, ls=":")
    ax.fill_between(s, 0.0, r, where=r >= 0, color="#8fc98f", alpha=0.6, lw=0)
    ax.fill_between(s, 0.0, r, where=r < 0, color="#b9a3d6", alpha=0.6, lw=0)
    ax.plot(s, r, color="k", lw=1.8)
    ax.set_xlim(float(s[0]), float(s[-1]))
    ax.set_ylim(-0.9, 1.25)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_xlabel("stress  (compression  |  tension)")
    ax.set_ylabel("growth rate")
    ax.annotate("optimal growth\nat moderate tension", xy=(data.sketch_optimum, 1.0),
                xytext=(1.9, 1.05), fontsize=8, arrowprops={"arrowstyle": "->", "lw": 0.7})
    ax.text(-1.3, -0.35, "compression:\nresorption", ha="center", fontsize=8)
    ax.text(3.55, -0.35, "strong tension:\nresorption", ha="center", fontsize=8)
    ax.text(1.0, 0.3, "growth", ha="center", fontsize=8)
    ax.text(0.02, 0.02, "qualitative sketch, adapted from\nHufnagel et al. (2007), Fig. 3",
            transform=ax.transAxes, fontsize=7, color="0.3", va="bottom")
    ax.set_title("Shraiman: non-monotonic mechanical feedback", fontsize=9)


def _panel_b(fig, ax, strip, cax, data: Fig9Data) -> None:
    from matplotlib.colors import TwoSlopeNorm

    rate = data.rate
    norm = TwoSlopeNorm(vmin=min(float(rate.min()), -1e-3), vcenter=0.0,
                        vmax=max(float(rate.max()), 1e-3))
    mesh = ax.pcolormesh(data.p, data.g, rate, cmap="PRGn", norm=norm, shading="nearest",
                         rasterized=True)
    ax.plot(data.branch_p, data.branch_g_plus, color="k", lw=2.0,
            label=r"stable equilibrium $g_+$ (final size)")
    ax.plot(data.branch_p, data.branch_g_minus, color="k", lw=1.2, ls="--",
            label=r"unstable equilibrium $g_-$")
    for edge in (data.p_collapse, data.p_unbounded):
        ax.axvline(edge, color="k", lw=0.6, ls=":")
        strip.axvline(edge, color="k", lw=0.6)
    ax.set_yscale("log")
    ax.set_ylim(*G_RANGE)
    ax.set_xlim(float(data.p[0]), float(data.p[-1]))  # p = 0 on the left: compression grows ->
    ax.set_xlabel(r"$\widehat{p}_{ext}$   (compression increases $\rightarrow$)")
    ax.set_ylabel(r"$|\mathbb{G}|$")
    ax.legend(loc="lower right", fontsize=7, framealpha=0.9)
    ax.text(0.98, 0.97,
            rf"at $\widehat{{p}}_{{ext}}=0$ (left edge): rate $\geq {data.rate_min_at_zero_load:.2g}"
            r" > 0$ for all $|\mathbb{G}|$," "\n"
            rf"unbounded growth; finite size only for $\widehat{{p}}_{{ext}}$ in "
            rf"$[{data.p_collapse:.3f}, {data.p_unbounded:.3f})$",
            transform=ax.transAxes, fontsize=7, va="top", ha="right",
            bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "0.5", "alpha": 0.9})
    cbar = fig.colorbar(mesh, cax=cax)
    cbar.set_label(r"growth rate $d\log|\mathbb{G}|/d\widehat{t}$ (tensor-law time)", fontsize=8)
    cbar.ax.tick_params(labelsize=7)
    # regime strip
    bounds = [float(data.p[0]), data.p_unbounded, data.p_collapse, float(data.p[-1])]
    for (right, left), regime in zip(itertools.pairwise(bounds), REGIMES[::-1]):
        strip.axvspan(left, right, color=REGIME_COLORS[regime], lw=0)
        strip.text(0.5 * (left + right), 0.5, "unbounded" if regime == "unbounded" else REGIME_LABELS[regime],
                   ha="center", va="center", fontsize=7)
    strip.set_xlim(ax.get_xlim())
    strip.set_ylim(0, 1)
    strip.set_xticks([])
    strip.set_yticks([])
    strip.set_title(rf"present model, homogeneous sphere: $\widehat{{\mu}}^*={data.mu:g}$, "
                    rf"$\widehat{{\chi}}={data.chi:g}$, $\widehat{{\kappa}}={data.kappa:g}$",
                    fontsize=9)


def plot(data: Fig9Data, path):
    """Draw Fig. 9 to ``<path>.png`` and ``<path>.pdf``; return both paths."""
    fig = new_figure((11.5, 4.6))
    ax_a = fig.add_axes([0.045, 0.12, 0.37, 0.78])
    ax_b = fig.add_axes([0.50, 0.12, 0.40, 0.70])
    strip = fig.add_axes([0.50, 0.83, 0.40, 0.06])
    cax = fig.add_axes([0.915, 0.12, 0.015, 0.70])
    _panel_a(ax_a, data)
    _panel_b(fig, ax_b, strip, cax, data)
    fig.text(0.015, 0.96, "A", fontsize=13, fontweight="bold", va="top")
    fig.text(0.47, 0.96, "B", fontsize=13, fontweight="bold", va="top")
    return save(fig, path)
