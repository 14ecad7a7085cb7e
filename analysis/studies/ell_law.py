"""The collapse line of the well-posed model as a law of its length ``ell``.

    python -m analysis.studies.ell_law [--out docs/numerics.md] [--tol 5e-4] [--save FILE]
    python -m analysis.studies.ell_law --rows FILE [--out docs/numerics.md]
    python -m analysis.studies.ell_law --closure SIGMA CHI CLOSED_ELL OPEN_ELL

computes the collapse line at the points :data:`POINTS` for the lengths :data:`ELLS` on the
grid ``N = max(50, 10/ell)`` (at least ten cells per length), holds it against the law of
:mod:`symbolic.ell_law` (slope ``B`` derived in closed form, offset ``A`` fitted per point on
``ell <= 0.1``) and prints the markdown table, or, with ``--out``, writes it into that file
between the markers :data:`BEGIN` and :data:`END`.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass

import numpy as np

from analysis.phase.boundary import BoundaryProblem, find_boundary
from spheroid.integrate.options import RunOptions
from spheroid.model.parameters import SpheroidParameters
from symbolic.ell_law import law_slope

__all__ = ["POINTS", "ELLS", "grid_for", "LawFit", "fit_law", "collapse_lines", "table",
           "ell_trend", "closure_length", "main"]

#: ``(sigma*, chi)`` at kappa = 1, p_ext = -1: two with the front from the centre, one from the edge
POINTS = ((0.15, 6.5), (0.1, 6.5), (-0.4, 4.0))
#: the lengths, halving from 0.4
ELLS = (0.4, 0.2, 0.1, 0.05, 0.025, 0.0125, 0.00625)
#: cells per length at least, and the largest length the law is fitted and held against
CELLS_PER_LENGTH, FIT_ELL_MAX = 10, 0.1
BEGIN, END = "<!-- ell-law table: begin -->", "<!-- ell-law table: end -->"


def grid_for(ell: float) -> int:
    """``N = max(50, ceil(10 / ell))``: at least ten cells per length."""
    return max(50, math.ceil(CELLS_PER_LENGTH / ell - 1e-9))


@dataclass(frozen=True)
class LawFit:
    """``mu*_c(ell) = A + B ln(1/ell)`` at one point: ``B`` the closed form of
    :func:`symbolic.ell_law.law_slope` (``fitted = False``, only ``A`` by least squares) or
    fitted too, on the lines with ``ell <= FIT_ELL_MAX``; ``residuals`` there."""

    sigma: float
    chi: float
    slope: float
    offset: float
    fitted: bool
    residuals: tuple[float, ...]

    def __call__(self, ell):
        return self.offset + self.slope * np.log(1.0 / np.asarray(ell, dtype=float))

    @property
    def max_residual(self) -> float:
        return float(np.max(np.abs(self.residuals))) if self.residuals else math.nan


def fit_law(sigma: float, chi: float, ells, lines, *, fitted: bool = False) -> LawFit:
    """The law at ``(sigma*, chi)`` against the computed ``lines`` at ``ells`` (module
    docstring): ``A`` (and ``B`` if ``fitted``) by least squares on ``ell <= FIT_ELL_MAX``."""
    ells, lines = np.asarray(ells, float), np.asarray(lines, float)
    use = ells <= FIT_ELL_MAX + 1e-12
    x = np.log(1.0 / ells[use])
    if fitted:
        slope, offset = (float(c) for c in np.polyfit(x, lines[use], 1))
    else:
        slope = float(law_slope(sigma))
        offset = float(np.mean(lines[use] - slope * x))
    fit = LawFit(sigma, chi, slope, offset, fitted, ())
    return LawFit(sigma, chi, slope, offset, fitted,
                  tuple(float(v) for v in lines[use] - fit(ells[use])))


def collapse_lines(sigma: float, chi: float, ells=ELLS, *, tol: float = 5e-4) -> list[dict]:
    """The collapse line at each length (a verified bracket of width ``tol``)."""
    rows = []
    for ell in ells:
        n = grid_for(ell)
        problem = BoundaryProblem(SpheroidParameters(chi=chi, sigma=sigma).well_posed(ell),
                                  RunOptions(n=n))
        point = find_boundary(problem, "collapse", tol=tol)
        rows.append({"sigma": sigma, "chi": chi, "ell": ell, "n": n, "status": point.status,
                     "mu": point.mu, "bracket": list(point.bracket), "runs": point.runs,
                     "seconds": point.seconds})
    return rows


def ell_trend(params, lengths, *, tol: float = 1e-3, cache=None) -> dict:
    """The collapse line of ``params`` (all but ``mu*`` and the well-posed length) at each length
    of ``lengths`` on ``grid_for(ell)`` cells, with both laws (:func:`fit_law`) fitted to the
    lines with ``ell <= FIT_ELL_MAX``: the JSON of ``sizecontrol convergence --lengths``."""
    from symbolic.errors import ParameterError, check_real

    ells = sorted({check_real("lengths", e, lower=0.0, lower_open=True, upper=1.0)
                   for e in lengths}, reverse=True)
    if len(ells) < 2:
        raise ParameterError(f"`lengths` must hold at least two lengths, got {list(lengths)}")
    rows = []
    for ell in ells:
        n = grid_for(ell)
        problem = BoundaryProblem(params.well_posed(ell), RunOptions(n=n))
        point = find_boundary(problem, "collapse", tol=tol, cache=cache)
        rows.append({"ell": ell, "n": n, "status": point.status, "mu": point.mu,
                     "bracket": list(point.bracket), "runs": point.runs})
    done = [r for r in rows if r["mu"] is not None]
    laws = {}
    if sum(r["ell"] <= FIT_ELL_MAX + 1e-12 for r in done) >= 2:
        for name, fitted in (("closed_form", False), ("fitted", True)):
            fit = fit_law(params.sigma, params.chi, [r["ell"] for r in done],
                          [r["mu"] for r in done], fitted=fitted)
            laws[name] = {"B": fit.slope, "A": fit.offset, "residuals": list(fit.residuals),
                          "max_residual": fit.max_residual, "lines_fitted": len(fit.residuals),
                          "constants_fitted": 2 if fitted else 1}
    return {"sigma": params.sigma, "chi": params.chi, "kappa": params.kappa,
            "load": params.load, "tol": tol, "fit_ell_max": FIT_ELL_MAX, "lines": rows,
            "law": laws}


def closure_length(params, closed: float, open_: float, *, rel_tol: float = 0.02,
                   tol: float = 1e-3) -> dict:
    """The length ``ell`` at which the size-control band of ``params`` (all but ``mu*`` and the
    well-posed length) closes, by bisection in ``log ell`` between a length where it is
    ``closed`` and one where it is open (``open_``), on ``grid_for(ell)`` cells, each step both
    lines and :func:`analysis.phase.sweep.band_closed`; stops when the two lengths differ by a
    factor ``1 + rel_tol``. Returns the bracket and every step."""
    from analysis.phase.sweep import boundary_sweep

    steps = []

    def is_closed(ell):
        problem = BoundaryProblem(params.well_posed(ell), RunOptions(n=grid_for(ell)))
        sweep = boundary_sweep(problem, [params.chi], tol=tol, strategy="secant")
        row = sweep.rows()[0]
        steps.append({"ell": ell, "n": problem.n, "band": row["band"],
                      "mu_collapse": row["mu_collapse"], "mu_unbounded": row["mu_unbounded"]})
        return row["band"] == "closed"

    lo, hi = sorted((closed, open_))
    if is_closed(lo) == is_closed(hi):
        return {"closed_below": None, "open_above": None, "steps": steps,
                "reason": "the band is the same at both ends"}
    shut_low = steps[0]["band"] == "closed"
    while hi / lo > 1.0 + rel_tol:
        mid = math.sqrt(lo * hi)
        if is_closed(mid) == shut_low:
            lo = mid
        else:
            hi = mid
    return {"closed_below" if shut_low else "closed_above": lo if shut_low else hi,
            "open_above" if shut_low else "open_below": hi if shut_low else lo,
            "steps": steps}


def table(rows: list[dict]) -> str:
    """Markdown: per point and length the computed line and both laws with their residuals,
    then per point the laws' constants and largest residuals on ``ell <= FIT_ELL_MAX``."""
    out = ["| sigma*, chi | ell | N | collapse line (bracket) | law, closed-form B | residual "
           "| law, fitted B | residual |", "|---|---|---|---|---|---|---|---|"]
    summary = ["| sigma*, chi | closed-form B = 3 sigma*/(1 - sigma*) (0 for sigma* < 0) "
               "| its A | largest residual | fitted B | its A | largest residual |",
               "|---|---|---|---|---|---|---|"]
    for sigma, chi in POINTS:
        mine = [r for r in rows if (r["sigma"], r["chi"]) == (sigma, chi)]
        done = [r for r in mine if r["mu"] is not None]
        if not done:
            continue
        ells, mus = [r["ell"] for r in done], [r["mu"] for r in done]
        closed = fit_law(sigma, chi, ells, mus)
        free = fit_law(sigma, chi, ells, mus, fitted=True)
        for row in mine:
            if row["mu"] is None:
                out.append(f"| {sigma:g}, {chi:g} | {row['ell']:g} | {row['n']} | undecided "
                           "| | | | |")
                continue
            lo, hi = row["bracket"]
            inside = row["ell"] <= FIT_ELL_MAX + 1e-12
            cells = []
            for fit in (closed, free):
                law = float(fit(row["ell"]))
                mark = "" if inside else " (not fitted)"
                cells.append(f"{law:.4f} | {row['mu'] - law:+.4f}{mark}")
            out.append(f"| {sigma:g}, {chi:g} | {row['ell']:g} | {row['n']} | {row['mu']:.5f} "
                       f"({lo:.5f} .. {hi:.5f}) | " + " | ".join(cells) + " |")
        summary.append(f"| {sigma:g}, {chi:g} | {closed.slope:.4f} | {closed.offset:.4f} | "
                       f"{closed.max_residual:.4f} | {free.slope:.4f} | {free.offset:.4f} | "
                       f"{free.max_residual:.4f} |")
    return "\n".join(out + [""] + summary)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.studies.ell_law",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="write the table into this file between the markers")
    parser.add_argument("--tol", type=float, default=5e-4, help="bracket width (default 5e-4)")
    parser.add_argument("--save", help="also write the computed lines here (JSON lines)")
    parser.add_argument("--rows", help="make the table from lines saved by --save instead of "
                        "computing them")
    parser.add_argument("--closure", nargs=4, type=float, default=None,
                        metavar=("SIGMA", "CHI", "CLOSED", "OPEN"),
                        help="instead: the length at which the band closes at (SIGMA, CHI), by "
                        "bisection between a closed and an open length (JSON)")
    args = parser.parse_args(argv)
    if args.closure:
        from spheroid.model.parameters import SpheroidParameters

        sigma, chi, closed, open_ = args.closure
        print(json.dumps(closure_length(SpheroidParameters(sigma=sigma, chi=chi), closed,
                                        open_)))
        return 0
    if args.rows:
        with open(args.rows) as handle:
            rows = [json.loads(line) for line in handle if line.strip()]
    else:
        rows = []
        for sigma, chi in POINTS:
            rows += collapse_lines(sigma, chi, tol=args.tol)
            print(f"sigma* = {sigma:g}, chi = {chi:g} done", file=sys.stderr)
        if args.save:
            with open(args.save, "w") as handle:
                handle.writelines(json.dumps(row) + "\n" for row in rows)
    text = table(rows)
    if args.out is None:
        print(text)
        return 0
    with open(args.out) as handle:
        page = handle.read()
    if BEGIN not in page or END not in page:
        raise SystemExit(f"{args.out}: no markers {BEGIN!r} ... {END!r}")
    head, rest = page.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    with open(args.out, "w") as handle:
        handle.write(head + BEGIN + "\n" + text + "\n" + END + tail)
    return 0


if __name__ == "__main__":
    sys.exit(main())
