"""Fig. 5: the morphoelastic decomposition for a ball (``fig:relationships-sphere``).

A schematic. The initial ball ``B_0`` (unstressed, radius ``B``, material radius ``R <= B``) is
mapped by ``G`` to the reference configuration ``B_r`` (not sketched, as in the paper) and by
``A`` to the current ball ``B_t`` of radius ``b`` (its actual size); ``r`` is the current
position of the material radius ``R``.

Choices: the radius ``b`` of the sketch is the homogeneous sphere's (``eq:homogeneous-compressible-sphere``,
``b = (|A| |G|)^(1/3) B``) at an illustrative ``|G| = 4`` under ``p_ext = -1``, ``kappa = 1``
(``|A|`` from :class:`analysis.reduced.model.ReducedModel`; the values: docs/figures.md,
Fig. 5). The single arrow from ``B_0`` to ``B_t`` is split into its ``G`` and ``A`` parts at a
placeholder for the unsketched ``B_r``. The local basis ``e_R``, ``e_theta`` is drawn at the
material point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from analysis.reduced.model import ReducedModel

from ._common import check_quality, new_figure, save

__all__ = ["DET_G", "KAPPA", "P_EXT", "Fig5Data", "compute", "plot"]

DET_G = 4.0
KAPPA = 1.0
P_EXT = -1.0


@dataclass(frozen=True, eq=False)
class Fig5Data:
    """Radii of the sketch: ``B = 1``, ``b``; the material radius ``R`` and its image ``r``."""

    big_b: float
    small_b: float
    det_g: float
    a: float  # |A|^(1/3)
    radius_initial: float
    radius_current: float


def compute(quality: str = "draft") -> Fig5Data:
    """The radii of the sketch from the homogeneous sphere at ``|G| = 4``, ``p_ext = -1``."""
    check_quality(quality)
    a = float(ReducedModel("sphere", kappa=KAPPA, load=P_EXT).state.a)
    stretch = a * DET_G ** (1.0 / 3.0)  # r / R, uniform
    return Fig5Data(1.0, stretch, DET_G, a, 0.6, 0.6 * stretch)


def plot(data: Fig5Data, path):
    """Draw Fig. 5 to ``<path>.png`` and ``<path>.pdf``; return both paths."""
    from matplotlib.patches import Circle, FancyArrowPatch

    fig = new_figure((9.0, 4.2))
    ax = fig.add_axes([0.01, 0.01, 0.98, 0.98])
    ax.set_aspect("equal")
    ax.axis("off")
    fill, edge = "#9ec5e8", "#1f4e9c"
    centres = ((0.0, 0.0), (5.2, 0.0))
    radii = (data.big_b, data.small_b)
    angle = math.radians(35.0)
    material = (data.radius_initial, data.radius_current)
    names = (r"$\mathcal{B}_0$", r"$\mathcal{B}_t$")
    notes = ("initial: unstressed, undeformed", "current: actual size")
    boundary = (r"$B$", r"$b$")
    point = (r"$R$", r"$r$")
    for (cx, cy), radius, rho, name, note, bname, pname in zip(centres, radii, material, names,
                                                              notes, boundary, point):
        ax.add_patch(Circle((cx, cy), radius, fc=fill, ec=edge, lw=1.6, alpha=0.9))
        ax.add_patch(Circle((cx, cy), rho, fc="none", ec=edge, lw=0.7, ls="--"))
        ax.plot([cx], [cy], "k.", ms=4)
        # boundary radius, drawn downwards to the right
        down = -math.radians(30.0)
        ax.annotate("", xy=(cx + radius * math.cos(down), cy + radius * math.sin(down)),
                    xytext=(cx, cy), arrowprops={"arrowstyle": "->", "lw": 1.0})
        ax.text(cx + 0.6 * radius * math.cos(down) - 0.17 * math.sin(down),
                cy + 0.6 * radius * math.sin(down) + 0.17 * math.cos(down), bname, fontsize=12,
                ha="center", va="center")
        # material point at the radius R (r), with the local basis
        px, py = cx + rho * math.cos(angle), cy + rho * math.sin(angle)
        ax.plot([cx, px], [cy, py], color="k", lw=0.8)
        ax.plot([px], [py], "ko", ms=4)
        ax.text(cx + 0.5 * rho * math.cos(angle) - 0.12, cy + 0.5 * rho * math.sin(angle) + 0.05,
                pname, fontsize=11, ha="right")
        unit = 0.42
        for (dx, dy), label in (((math.cos(angle), math.sin(angle)), r"$\mathbf{e}_R$"),
                                ((-math.sin(angle), math.cos(angle)), r"$\mathbf{e}_\theta$")):
            tip = (px + unit * dx, py + unit * dy)
            ax.add_patch(FancyArrowPatch((px, py), tip, arrowstyle="-|>", mutation_scale=10,
                                         lw=1.0, color="#b22222"))
            ax.text(tip[0] + 0.1 * dx, tip[1] + 0.1 * dy, label, fontsize=9, color="#b22222",
                    ha="center", va="center")
        bottom = max(radii) + 0.2
        ax.text(cx, cy - bottom, name, fontsize=15, ha="center", va="top")
        ax.text(cx, cy - bottom - 0.45, note, fontsize=8.5, ha="center", va="top")
    # G then A through the unsketched reference configuration
    mid = (2.45, 1.55)
    ax.add_patch(FancyArrowPatch((0.95, 1.05), mid, arrowstyle="-|>", mutation_scale=15,
                                 lw=1.5, color="k", connectionstyle="arc3,rad=-0.2"))
    ax.add_patch(FancyArrowPatch(mid, (4.05, 1.2), arrowstyle="-|>", mutation_scale=15,
                                 lw=1.5, color="k", connectionstyle="arc3,rad=-0.2"))
    ax.plot(*mid, "o", mfc="white", mec="k", ms=6)
    ax.text(1.55, 1.65, r"$\mathbb{G}$", fontsize=14, ha="center")
    ax.text(3.4, 1.72, r"$\mathbb{A}$", fontsize=14, ha="center")
    ax.text(mid[0], mid[1] + 0.18, r"$\mathcal{B}_r$ (not sketched)", fontsize=8,
            ha="center", va="bottom")
    ax.text(7.6, -1.75, f"(drawn with $|\\mathbb{{G}}|={data.det_g:g}$, "
            f"$|\\mathbb{{A}}|^{{1/3}}={data.a:.3f}$:\n"
            rf"$b=(|\mathbb{{A}}||\mathbb{{G}}|)^{{1/3}}B={data.small_b:.2f}\,B$; "
            r"$\widehat{p}_{ext}=-1$, $\widehat{\kappa}=1$)", fontsize=7, color="0.35",
            ha="center", va="top")
    ax.set_xlim(-1.6, 8.9)
    ax.set_ylim(-2.4, 2.2)
    return save(fig, path)
