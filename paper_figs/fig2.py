"""Fig. 2: final size in the absence of mechanical feedback (``fig:no-mechanical-feedback``).

Caption parameters: ``chi = 1``, no mechanics (``c_hat = 0``, ``eq:growth-dynamics-no-MF``).

What is drawn: the final size ``|G|(t -> inf)`` against ``mu*`` with the three regions as
vertical bands (red collapse, blue size control, yellow unbounded growth) whose edges are the
analytic values ``mu*_collapse = -5/54`` and ``mu*_unbounded = 1/2`` (from
:func:`analysis.reduced.regions.regions`); in the size-control band the stable root ``g_plus`` (solid)
and the unstable root ``g_minus`` (dashed); three insets of the right-hand side
``f(|G|) = mu* + chi h(|G|)`` at one representative point per region, marked by black circles.

The choices where the caption is silent or ambiguous (the representative points, the vertical
axis, why ``g_minus`` is drawn, the factor 3 of the time): docs/figures.md, Fig. 2.
"""

from __future__ import annotations

from dataclasses import dataclass

from analysis.reduced.model import ReducedModel

from ._common import (
    FinalSizeSlice,
    check_quality,
    draw_final_size,
    final_size_slice,
    new_figure,
    save,
)

__all__ = ["CHI", "MU_RANGE", "REPRESENTATIVE_MU", "Fig2Data", "compute", "plot"]

CHI = 1.0
MU_RANGE = (-0.6, 1.0)
REPRESENTATIVE_MU = (-0.3, 0.2, 0.75)
Y_MAX = 8.0
_SAMPLES = {"draft": (400, 200), "paper": (4000, 800)}  # (mu samples, inset samples)


@dataclass(frozen=True, eq=False)
class Fig2Data:
    """The final-size slice at ``chi = 1`` without mechanics (see :class:`FinalSizeSlice`)."""

    sizes: FinalSizeSlice


def compute(quality: str = "draft") -> Fig2Data:
    """Final size, basin edge and right-hand sides at ``chi = 1`` for ``mu*`` in ``MU_RANGE``."""
    n, n_inset = _SAMPLES[check_quality(quality)]
    data = final_size_slice(ReducedModel("none"), CHI, MU_RANGE, REPRESENTATIVE_MU, n=n,
                            g_max_inset=4.0, n_inset=n_inset)
    return Fig2Data(data)


def plot(data: Fig2Data, path):
    """Draw Fig. 2 to ``<path>.png`` and ``<path>.pdf``; return both paths."""
    fig = new_figure((7.0, 4.6))
    ax = fig.add_axes([0.09, 0.11, 0.88, 0.83])
    insets = ([0.08, 0.50, 0.21, 0.27],   # collapse band, above the final size 0
              [0.38, 0.55, 0.21, 0.27],   # size-control band, above the g_plus curve
              [0.755, 0.40, 0.21, 0.27])  # unbounded band, below the arrow
    draw_final_size(ax, data.sizes, y_max=Y_MAX, inset_bounds=insets,
                    legend_loc="lower right",
                    legend_title=r"no mechanical feedback, $\widehat{\chi}=1$",
                    rhs_label=r"insets: $f=\widehat{\mu}^*+\widehat{\chi}\,h(|\mathbb{G}|)$")
    return save(fig, path)
