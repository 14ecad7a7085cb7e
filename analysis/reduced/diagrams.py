"""Analytic region diagrams of the three reduced models at the paper's parameters.

No mechanics (Fig. 2's model), the bar with ``kappa = 1, F_ext = -1`` (Fig. 4A) and the
homogeneous sphere with ``kappa = 1, p_ext = -1`` (Fig. 7A), each for ``chi`` in ``[0, 10]``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import regions
from symbolic.files import save_figure, write_text

__all__ = ["PAPER_REDUCED_MODELS", "draw_reduced_diagrams"]

#: the reduced models at the parameters of the paper's figures
PAPER_REDUCED_MODELS = (
    ReducedModel("none"),
    ReducedModel("bar", kappa=1.0, load=-1.0),
    ReducedModel("sphere", kappa=1.0, load=-1.0),
)
_TABLE_CHI = (0.0, 1.0, 2.0, 5.0, 10.0)


def draw_reduced_diagrams(out, *, quiet: bool = False) -> list[Path]:
    """Draw the three diagrams into ``out`` as PNG, write their tables as Markdown; return paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
    tables = []
    for model, ax in zip(PAPER_REDUCED_MODELS, axes):
        regions(model, np.linspace(0.0, 10.0, 201)).plot(ax, legend=model.model == "none")
        rows = regions(model, _TABLE_CHI).rows()
        lines = [f"### {model.describe()}, c_hat = {model.c_hat:.10g}", "",
                 "| chi | mu_collapse | mu_unbounded |", "|---:|---:|---:|"]
        lines += [f"| {r['chi']:g} | {r['mu_collapse']:.10g} | {r['mu_unbounded']:.10g} |"
                  for r in rows]
        tables.append("\n".join(lines))
    path = out / "reduced_region_diagrams.png"
    from spheroid.results.provenance import figure_metadata

    try:  # atomically: a failed write keeps the previous file
        save_figure(fig, path, dpi=150,
                    metadata=figure_metadata("reduced region diagrams", fmt="png"))
    finally:
        plt.close(fig)
    written.append(path)
    table_path = out / "reduced_region_tables.md"
    write_text(table_path, "\n\n".join(tables) + "\n")
    written.append(table_path)
    if not quiet:
        print("\n\n".join(tables))
    return written
