"""Fig. 3: a single bar growing uniaxially (``fig:two-bars-in-parallel``).

A schematic. ``B_0`` (stress-free, all reference lengths 1) grows by
``G = diag(1, 1, gamma_z)`` into ``B_r`` (stress-free; ``gamma_z`` is the rest length of a
non-linear spring) and is deformed elastically by ``A = diag(alpha, alpha, alpha_z)`` into
``B_t``, of observed length ``lambda_z = alpha_z gamma_z`` and cross-section ``alpha^2``, under the
force ``F_ext`` on its end faces.

Choices: the label of the paper's figure says "two bars in parallel" but the caption and the text
describe a single bar; a single bar is drawn. The proportions are not arbitrary: ``gamma_z = 1.8``
(illustrative) and ``alpha``, ``alpha_z`` are the bar's elastic stretches at the parameters of
Fig. 4, ``kappa = 1``, ``F_ext = -1`` (from :class:`analysis.reduced.model.ReducedModel`; their
values: docs/figures.md, Fig. 3), so ``B_t`` is shorter and wider than ``B_r``. The
compressive force (``F_ext < 0``) is drawn as arrows pushing on the end faces. Boxes are drawn in
an oblique projection.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.reduced.model import ReducedModel

from ._common import check_quality, new_figure, save

__all__ = ["F_EXT", "GAMMA_Z", "KAPPA", "Fig3Data", "compute", "plot"]

GAMMA_Z = 1.8
KAPPA = 1.0
F_EXT = -1.0
_DEPTH = np.array([0.42, 0.28])  # oblique projection of a unit depth


@dataclass(frozen=True, eq=False)
class Fig3Data:
    """Dimensions of the three boxes: ``(width, height)`` of B_0, B_r, B_t, and the stretches."""

    gamma_z: float
    alpha: float
    alpha_z: float
    lambda_z: float
    force: float
    sizes: np.ndarray  # (3, 2): width (= depth) and height of B_0, B_r, B_t


def compute(quality: str = "draft") -> Fig3Data:
    """The stretches of the bar under ``F_ext = -1`` at ``kappa = 1`` and the box sizes."""
    check_quality(quality)
    state = ReducedModel("bar", kappa=KAPPA, load=F_EXT).state
    alpha, alpha_z = float(state.alpha), float(state.alpha_z)
    sizes = np.array([[1.0, 1.0], [1.0, GAMMA_Z], [alpha, alpha_z * GAMMA_Z]])
    return Fig3Data(GAMMA_Z, alpha, alpha_z, alpha_z * GAMMA_Z, F_EXT, sizes)


def _box(ax, x0, width, height, colour):
    from matplotlib.patches import Polygon

    d = width * _DEPTH
    front = [(x0, 0), (x0 + width, 0), (x0 + width, height), (x0, height)]
    top = [(x0, height), (x0 + width, height), (x0 + width + d[0], height + d[1]),
           (x0 + d[0], height + d[1])]
    side = [(x0 + width, 0), (x0 + width + d[0], d[1]), (x0 + width + d[0], height + d[1]),
            (x0 + width, height)]
    for poly, shade in ((side, 0.75), (top, 0.88), (front, 1.0)):
        rgb = tuple(shade * c for c in colour)
        ax.add_patch(Polygon(poly, closed=True, fc=rgb, ec="#1f4e9c", lw=1.0))


def plot(data: Fig3Data, path):
    """Draw Fig. 3 to ``<path>.png`` and ``<path>.pdf``; return both paths."""
    from matplotlib.patches import FancyArrowPatch

    fig = new_figure((10.0, 3.7))
    ax = fig.add_axes([0.01, 0.01, 0.98, 0.98])
    ax.set_aspect("equal")
    ax.axis("off")
    colour = (0.62, 0.77, 0.91)
    xs = (0.0, 3.6, 7.4)
    names = (r"$\mathcal{B}_0$", r"$\mathcal{B}_r$", r"$\mathcal{B}_t$")
    notes = ("initial: stress-free,\nall lengths 1", ("reference: stress-free,\n"
             r"rest length $\gamma_z$ (a spring)"), ("current: length "
             r"$\lambda_z=\alpha_z\gamma_z$," "\n"
             r"loaded by $\widehat{F}_{ext}$ on the area $\alpha^2$"))
    heights = (r"$1$", r"$\gamma_z$", r"$\lambda_z$")
    widths = (r"$1$", r"$1$", r"$\alpha$")
    for x0, (width, height), name, note, h_label, w_label in zip(xs, data.sizes, names, notes,
                                                              heights, widths):
        _box(ax, x0, width, height, colour)
        ax.text(x0 + 0.5 * width, -0.68, name, fontsize=15, ha="center", va="top")
        ax.text(x0 + 0.5 * width, -1.12, note, fontsize=8, ha="center", va="top")
        # dimension lines: height outside on the left, width inside the front face
        ax.annotate("", xy=(x0 - 0.18, 0), xytext=(x0 - 0.18, height),
                    arrowprops={"arrowstyle": "<->", "lw": 0.8})
        ax.text(x0 - 0.26, 0.5 * height, h_label, fontsize=10, ha="right", va="center")
        ax.annotate("", xy=(x0 + 0.02, 0.16), xytext=(x0 + width - 0.02, 0.16),
                    arrowprops={"arrowstyle": "<->", "lw": 0.8, "shrinkA": 0, "shrinkB": 0})
        ax.text(x0 + 0.5 * width, 0.2, w_label, fontsize=10, ha="center", va="bottom")
    # maps
    for (start, end), label in (((1.7, 3.0), r"$\mathbb{G}=\mathrm{diag}(1,1,\gamma_z)$"),
                                ((5.3, 6.8), (r"$\mathbb{A}=\mathrm{diag}(\alpha,\alpha,"
                                               r"\alpha_z)$"))):
        ax.add_patch(FancyArrowPatch((start, 1.15), (end, 1.15), arrowstyle="-|>",
                                     mutation_scale=16, lw=1.5, color="k",
                                     connectionstyle="arc3,rad=-0.3"))
        ax.text(0.5 * (start + end), 1.6, label, fontsize=9.5, ha="center", va="bottom")
    # the force on the end faces of B_t; compressive (F_ext < 0) arrows push into the faces
    width, height = data.sizes[2]
    length = 0.5
    inward = data.force < 0
    # top: the centre of the (visible) top face; bottom: below the front face
    for x_mid, y_face, outside in ((xs[2] + 0.5 * width * (1 + _DEPTH[0]),
                                    height + 0.5 * width * _DEPTH[1], +1.0),
                                   (xs[2] + 0.5 * width, 0.0, -1.0)):
        far, near = y_face + outside * (length + 0.03), y_face + outside * 0.03
        tail, tip = (far, near) if inward else (near, far)
        ax.add_patch(FancyArrowPatch((x_mid, tail), (x_mid, tip), arrowstyle="-|>",
                                     mutation_scale=15, lw=2.0, color="#b22222", zorder=5))
        ax.text(x_mid + 0.1, y_face + outside * 0.5 * length, r"$\widehat{F}_{ext}$",
                fontsize=10, color="#b22222", va="center")
    # axis e_z
    ax.add_patch(FancyArrowPatch((10.2, 0.0), (10.2, 0.8), arrowstyle="-|>", mutation_scale=12,
                                 lw=1.2, color="k"))
    ax.text(10.28, 0.75, r"$\mathbf{e}_z$", fontsize=11, va="center")
    ax.text(10.2, -0.15, f"(drawn with $\\gamma_z={data.gamma_z:g}$,\n"
            f"$\\alpha={data.alpha:.3f}$, $\\alpha_z={data.alpha_z:.3f}$:\n"
            r"$\widehat{\kappa}=1$, $\widehat{F}_{ext}=-1$)", fontsize=7, va="top", ha="center",
            color="0.35")
    ax.set_xlim(-0.9, 11.3)
    ax.set_ylim(-1.8, 2.55)
    return save(fig, path)
