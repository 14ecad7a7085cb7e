"""The ell-law drawn: the collapse line of the well-posed model against its length.

    python -m analysis.studies.ell_law_figure [--rows docs/data/ell_law_lines.jsonl]
                                              [--out docs/figures/ell_law.png] [--per-halving 4]

For each point of :data:`analysis.studies.ell_law.POINTS`: the fold of the intact branch
followed in ``ell`` (:func:`analysis.phase.fold_curve.fold_curve`, one curve per halving of
``ell``, on ``grid_for`` of its shortest length: at least ten cells per length everywhere), the
secant lines of the saved study (points with their brackets), and the laws of
:func:`analysis.studies.ell_law.fit_laws`: for ``sigma* > 0`` the derived centre law and its
straight asymptote ``B = 3 sigma*/(1 - sigma*)``, for ``sigma* < 0`` ``A + C ell``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from analysis.phase.boundary import BoundaryProblem
from analysis.phase.fold_curve import fold_curve
from analysis.studies.ell_law import ELLS, POINTS, fit_laws, grid_for, law_side
from spheroid.integrate.options import RunOptions
from spheroid.model.parameters import SpheroidParameters

__all__ = ["fold_lengths", "draw", "main"]


def fold_lengths(sigma: float, chi: float, ells=ELLS, *, per_halving: int = 4) -> list[dict]:
    """The fold of the intact branch at ``per_halving`` lengths per halving between the
    neighbouring ``ells`` (a fold curve per halving, on ``grid_for`` of its shorter end), each
    point witnessed: ``ell``, ``n``, ``mu_fold``, ``mu_collapse`` (None where the witness does
    not collapse completely), ``status``."""
    rows = []
    params = SpheroidParameters(sigma=sigma, chi=chi)
    for long, short in zip(ells, ells[1:]):
        values = np.geomspace(long, short, per_halving + 1)
        problem = BoundaryProblem(params.well_posed(float(values[0])),
                                  RunOptions(n=grid_for(short)))
        curve = fold_curve(problem, "growth_gradient", [float(v) for v in values])
        for record in curve.to_records():
            if rows and math.isclose(record["value"], rows[-1]["ell"]):
                continue  # the segment's first length ends the previous one
            rows.append({"ell": record["value"], "n": problem.n, "mu_fold": record["mu_fold"],
                         "mu_collapse": record["mu_collapse"], "status": record["status"]})
    return rows


def draw(rows: list[dict], curves: dict, path: str) -> None:
    """One panel per point: the fold curve, the secant lines with their brackets and the
    laws, over ``ln(1/ell)``; written atomically with the toolkit's figure metadata."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from spheroid.results.provenance import figure_metadata
    from symbolic.files import save_figure

    fig = Figure(figsize=(4.2 * len(POINTS), 3.8))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(POINTS))
    for ax, (sigma, chi) in zip(np.atleast_1d(axes), POINTS):
        side = law_side(sigma)
        mine = [r for r in rows if (r["sigma"], r["chi"]) == (sigma, chi)]
        lines = [r for r in mine if r.get("side", "collapse") == side and r["mu"] is not None]
        curve = [c for c in curves.get((sigma, chi), []) if c["mu_fold"] is not None]
        x = [math.log(1 / c["ell"]) for c in curve]
        ax.plot(x, [c["mu_fold"] for c in curve], "-", color="#5b2a86", lw=1.6,
                label="fold of the intact branch (continued in ell)")
        lo = [r["mu"] - r["bracket"][0] for r in lines]
        hi = [r["bracket"][1] - r["mu"] for r in lines]
        ax.errorbar([math.log(1 / r["ell"]) for r in lines], [r["mu"] for r in lines],
                    yerr=[lo, hi], fmt="o", ms=4, color="k", capsize=2,
                    label=f"{side} line, secant search")
        grid = np.geomspace(0.1, min(ELLS), 60)
        laws = fit_laws(sigma, mine)
        styles = {"centre": ("--", "derived law (centre)"),
                  "asymptote": (":", r"asymptote $B = 3\sigma^*/(1-\sigma^*)$"),
                  "surface": ("--", r"$A + C\ell$")}
        for name, (style, label) in styles.items():
            if name in laws:
                ax.plot(np.log(1 / grid), [laws[name](e) for e in grid], style, color="0.3",
                        lw=1.1, label=f"{label}, largest residual "
                        f"{laws[name].max_residual:.3f}")
        ax.axvline(math.log(10.0), color="0.7", lw=0.8)
        ax.text(math.log(10.0) + 0.05, 0.02, r"laws held on $\ell \leq 0.1$", color="0.45",
                fontsize=7, transform=ax.get_xaxis_transform())
        ax.set_title(rf"$\sigma^*$ = {sigma:g}, $\chi$ = {chi:g}", fontsize=10)
        ax.set_xlabel(r"$\ln(1/\ell)$ ($\ell$: the well-posed length / initial radius)")
        ax.set_ylabel(r"$\mu^*$ where the intact state is lost")
        ax.legend(fontsize=7, loc="upper left", frameon=False)
    fig.tight_layout()
    save_figure(fig, path, dpi=150, metadata=figure_metadata(
        "ell_law", SpheroidParameters().well_posed(0.1), path.rsplit(".", 1)[-1]))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.studies.ell_law_figure",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--rows", default="docs/data/ell_law_lines.jsonl",
                        help="the study's saved lines (python -m analysis.studies.ell_law "
                        "--save)")
    parser.add_argument("--out", default="docs/figures/ell_law.png", help="the figure (PNG)")
    parser.add_argument("--per-halving", type=int, default=4,
                        help="fold points per halving of ell (default 4)")
    args = parser.parse_args(argv)
    if args.per_halving < 1:
        parser.error(f"argument --per-halving: must be >= 1, got {args.per_halving}")
    with open(args.rows) as handle:
        rows = [json.loads(line) for line in handle if line.strip()]
    curves = {}
    for sigma, chi in POINTS:
        clock = time.perf_counter()
        curves[(sigma, chi)] = fold_lengths(sigma, chi, per_halving=args.per_halving)
        print(f"sigma* = {sigma:g}, chi = {chi:g}: {len(curves[(sigma, chi)])} folds in "
              f"{time.perf_counter() - clock:.1f} s", file=sys.stderr)
    draw(rows, curves, args.out)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
