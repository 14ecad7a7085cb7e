"""Runs per boundary point of the bracket strategies of :mod:`analysis.phase.boundary`, measured
side by side in one process.

Three ways of computing the same sweep (both boundaries at every ``chi``, the same ``tol``, no
cache) are compared: plain bisection with every point started cold from the analytic
``sigma* = 0`` line (the previous implementation), the secant strategy started cold, and the
secant strategy with warm starts along chains of neighbouring ``chi`` (opt-in in
:func:`analysis.phase.sweep.boundary_sweep`). Each point's bracket is verified by both of
its end runs whatever the method, so the comparison is in runs at equal guarantee; the table
also gives the largest distance between a method's boundary and bisection's, and at
``sigma* = 0`` the largest distance from the analytic line.

Run ``python -m analysis.studies.boundary_runs`` for the table of ``docs/boundaries.md``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from analysis.phase.boundary import SIDES, BoundaryProblem
from analysis.phase.sweep import boundary_sweep

__all__ = ["METHODS", "bench_boundary_runs", "markdown_table"]

#: label -> (strategy, chain) of :func:`boundary_sweep`
METHODS = {"bisection": ("bisection", 1), "secant": ("secant", 1),
           "secant + warm start": ("secant", 6)}


def bench_boundary_runs(sigmas=(0.15, 0.0), chi=(0.0, 2.0, 4.0, 6.5, 8.0, 10.0), *, n: int = 16,
                        tol: float = 1e-3, methods=tuple(METHODS)) -> dict:
    """Runs per boundary point and seconds of each method in ``methods`` on the same sweep.

    Parameters
    ----------
    sigmas : values of ``sigma*``; one sweep per value and method.
    chi : the sweep's ``chi`` values (in this order along the warm-start chains).
    n, tol : grid cells and bracket width.
    methods : labels of :data:`METHODS`.

    Returns
    -------
    dict
        ``rows``: one per ``(sigma, method)`` with ``runs_per_point``, ``runs`` per point
        (``chi``-major, collapse then unbounded), ``seconds``, ``converged`` points,
        ``max_diff_from_bisection`` (None if bisection was not run) and, at ``sigma* = 0``,
        ``max_error_analytic`` (largest ``|mu - mu_analytic|``) and ``analytic_in_bracket``
        (points whose bracket contains the analytic value).
    """
    chi = tuple(float(c) for c in chi)
    rows = []
    for sigma in sigmas:
        problem = BoundaryProblem.of(chi=0.0, sigma=float(sigma), n=n)
        reference = None
        for label in methods:
            strategy, chain = METHODS[label]
            start = time.perf_counter()
            sweep = boundary_sweep(problem, chi, tol=tol, strategy=strategy, chain=chain)
            seconds = time.perf_counter() - start
            points = [sweep.points[(c, side)] for c in chi for side in SIDES]
            mus = np.array([np.nan if p.mu is None else p.mu for p in points])
            row = {"sigma": float(sigma), "method": label, "n": n, "tol": tol,
                   "runs_per_point": float(np.mean([p.runs for p in points])),
                   "runs": [p.runs for p in points], "seconds": seconds,
                   "converged": int(sum(p.status == "converged" for p in points)),
                   "points": len(points), "mu": mus.tolist(),
                   "max_diff_from_bisection": None}
            if label == "bisection":
                reference = mus
            if reference is not None:
                row["max_diff_from_bisection"] = float(np.nanmax(np.abs(mus - reference)))
            if sigma == 0.0:
                exact = np.array([problem.varied(chi=c).analytic()[i]
                                  for c in chi for i in range(len(SIDES))])
                row["max_error_analytic"] = float(np.nanmax(np.abs(mus - exact)))
                row["analytic_in_bracket"] = int(sum(
                    p.bracket[0] is not None and bool(p.bracket[0] <= e <= p.bracket[1])
                    for p, e in zip(points, exact)))
            rows.append(row)
    return {"chi": list(chi), "n": n, "tol": tol, "rows": rows}


def markdown_table(result: dict) -> str:
    """The measured rows of :func:`bench_boundary_runs` as a Markdown table."""
    lines = ["| sigma* | method | runs / point | seconds | converged | max diff from bisection "
             "| max error vs analytic (sigma* = 0) | analytic value in bracket |",
             "|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        diff = "-" if r["max_diff_from_bisection"] is None else f"{r['max_diff_from_bisection']:.2g}"
        error = f"{r['max_error_analytic']:.2g}" if "max_error_analytic" in r else "-"
        inside = (f"{r['analytic_in_bracket']}/{r['points']}" if "analytic_in_bracket" in r
                  else "-")
        lines.append(f"| {r['sigma']:g} | {r['method']} | {r['runs_per_point']:.2f} | "
                     f"{r['seconds']:.1f} | {r['converged']}/{r['points']} | {diff} | {error} | "
                     f"{inside} |")
    return "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sigma", type=float, nargs="+", default=[0.15, 0.0])
    parser.add_argument("--chi", type=float, nargs="+", default=[0.0, 2.0, 4.0, 6.5, 8.0, 10.0])
    parser.add_argument("--n", type=int, default=16)
    parser.add_argument("--tol", type=float, default=1e-3)
    parser.add_argument("--json", action="store_true", help="also print the full result as JSON")
    args = parser.parse_args(argv)
    result = bench_boundary_runs(args.sigma, args.chi, n=args.n, tol=args.tol)
    print(markdown_table(result))
    if args.json:
        print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
