"""Region diagrams that compose: several models drawn on one Axes.

:meth:`analysis.reduced.regions.RegionDiagram.plot` and
:meth:`analysis.phase.sweep.BoundarySweep.plot` draw through :func:`draw_diagram`. The first
diagram on an Axes fills the three regimes in the paper's colours (``fill="regions"``); a
diagram drawn over it fills only its own size-control band, hatched and translucent in its
colour (``fill="band"``), so the first stays visible; ``fill=False`` draws the lines alone.
:func:`one_legend` gives the Axes a single legend with every label once, however many diagrams
were drawn.
"""

from __future__ import annotations

import numpy as np

__all__ = ["FILLS", "GID", "OVERLAY_COLORS", "has_diagram", "diagram_names", "default_color",
           "resolve_fill", "draw_diagram", "one_legend"]

#: the fills of :func:`draw_diagram`
FILLS = ("regions", "band", False)
#: the ``gid`` of every artist a diagram draws (how an Axes is known to hold one)
GID = "sizecontrol-diagram"
_REGIME_LABELS = {"collapse": "collapse", "size_control": "size control",
                  "unbounded": "unbounded growth"}
_HATCHES = ("//", "\\\\", "xx", "..")
#: the label prefix of a lone diagram's lines: named by the title, not the legend, until a
#: second diagram is drawn over it
_HIDDEN = "_diagram:"
#: line colours of the diagrams drawn over the first (which is black)
OVERLAY_COLORS = ("#5b2a86", "#1b7837", "#b35806", "#2166ac")


def has_diagram(ax) -> bool:
    """Whether a diagram has been drawn on ``ax`` already."""
    return any(a.get_gid() == GID for a in ax.get_children())


def diagram_names(ax) -> list[str]:
    """The names (legend labels) of the diagrams on ``ax``, in the order drawn."""
    names = []
    for line in ax.get_lines():
        text = line.get_label()
        if line.get_gid() == GID and (text.startswith(_HIDDEN) or not text.startswith("_")):
            names.append(text[len(_HIDDEN):] if text.startswith(_HIDDEN) else text)
    return names


def default_color(ax) -> str:
    """Black for the first diagram on ``ax``, then :data:`OVERLAY_COLORS` in turn."""
    count = len(diagram_names(ax))
    return "k" if count == 0 else OVERLAY_COLORS[(count - 1) % len(OVERLAY_COLORS)]


def resolve_fill(ax, fill):
    """``fill`` checked (:data:`FILLS`); ``None`` is ``"regions"`` on an Axes without a diagram
    and ``"band"`` over one."""
    from symbolic.errors import ParameterError

    if fill is None:
        return "band" if has_diagram(ax) else "regions"
    if fill is True:
        return "regions"
    if fill not in FILLS:
        raise ParameterError(f"`fill` must be one of 'regions', 'band' or False, got {fill!r}")
    return fill


def draw_diagram(ax, chi, lower, upper, mu_range, *, fill, color, label, regime_colors,
                 marker=""):
    """The regimes between the lines ``mu = lower(chi)`` and ``mu = upper(chi)`` on ``ax``
    (``mu*`` horizontal, ``chi`` vertical), filled as ``fill`` says (:func:`resolve_fill`; the
    regimes in ``regime_colors``, :data:`analysis.reduced.regions.REGIME_COLORS`), the lines
    in ``color`` with the legend entry ``label``."""
    fill = resolve_fill(ax, fill)
    first = not has_diagram(ax)
    if not first:  # the diagrams before this one get their legend entries now
        for line in ax.get_lines():
            if line.get_gid() == GID and line.get_label().startswith(_HIDDEN):
                line.set_label(line.get_label()[len(_HIDDEN):])
    lo, hi = mu_range
    lw, up = np.clip(lower, lo, hi), np.clip(upper, lo, hi)
    overlays = sum(1 for a in ax.get_children() if a.get_gid() == GID + "-band")
    if fill == "regions":
        alpha = 1.0 if not has_diagram(ax) else 0.35  # over a diagram: the first shows through
        for lo_edge, hi_edge, regime in ((lo, lw, "collapse"), (lw, up, "size_control"),
                                         (up, hi, "unbounded")):
            ax.fill_betweenx(chi, lo_edge, hi_edge, color=regime_colors[regime], lw=0,
                             alpha=alpha, label=_REGIME_LABELS[regime], gid=GID, zorder=0)
    elif fill == "band":
        ax.fill_betweenx(chi, lw, up, facecolor=color, alpha=0.18, edgecolor=color,
                         hatch=_HATCHES[overlays % len(_HATCHES)], lw=0, gid=GID + "-band",
                         zorder=1)
    ax.plot(lower, chi, "-", marker=marker, color=color, lw=1.0, ms=3,
            label=_HIDDEN + label if first else label, gid=GID, zorder=3)
    ax.plot(upper, chi, "-", marker=marker, color=color, lw=1.0, ms=3, gid=GID, zorder=3)


def one_legend(ax, **kwargs):
    """One legend for ``ax`` with every label once (the first handle of each), in the order
    drawn; labels starting with ``_`` are left out, as matplotlib does. Returns the Legend."""
    handles, labels = [], []
    for handle, text in zip(*ax.get_legend_handles_labels()):
        if text not in labels:
            handles.append(handle)
            labels.append(text)
    kwargs.setdefault("fontsize", 7)
    kwargs.setdefault("framealpha", 0.9)
    return ax.legend(handles, labels, **kwargs)
