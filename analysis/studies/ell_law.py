"""The collapse line of the well-posed model as a law of its length ``ell``.

    python -m analysis.studies.ell_law [--out docs/numerics.md] [--tol 5e-4] [--save FILE]
    python -m analysis.studies.ell_law --rows FILE [--out docs/numerics.md]
    python -m analysis.studies.ell_law --closure SIGMA CHI CLOSED_ELL OPEN_ELL
    python -m analysis.studies.ell_law --closure-sigma ELL CHI CLOSED_SIGMA OPEN_SIGMA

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
from dataclasses import dataclass, replace

import numpy as np

from analysis.phase.boundary import BoundaryProblem, find_boundary
from spheroid.integrate.options import RunOptions
from spheroid.model.parameters import SpheroidParameters
from symbolic.ell_law import CentreLaw, law_slope

__all__ = ["POINTS", "ELLS", "OUTER_RADII", "grid_for", "law_side", "centre_state", "add_centre",
           "ell_lines", "LawFit",
           "fit_laws", "measured_exponents", "ell_trend", "band_closure", "table", "main"]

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


def law_side(sigma: float) -> str:
    """The line the law describes, where the intact state is lost: ``collapse`` for
    ``sigma* > 0`` (the front from the centre crosses the whole body, so it is also the survival
    line), ``survival`` for ``sigma* <= 0`` (the front from the edge may stop short of the
    centre, leaving a small living core above the complete-collapse line)."""
    return "collapse" if sigma > 0 else "survival"


#: the initial radii between which the outer solution's exponents are measured
OUTER_RADII = (0.15, 0.25)


def centre_state(params: SpheroidParameters, n: int) -> dict:
    """``|A|`` and ``|G|`` of the central cell at the end of one run of ``params`` on ``n``
    cells (the fold state when ``mu*`` is the upper end of the law's bracket), and the outer
    solution's exponents ``d ln|A| / d ln R`` and ``d ln|G| / d ln R`` between the radii
    :data:`OUTER_RADII`."""
    from spheroid.solver import simulate_to_outcome

    run = simulate_to_outcome(params, RunOptions(n=n))
    if run.outcome != "size_control":
        return {"outcome": run.outcome, "J": None, "G": None, "outer_J_slope": None,
                "outer_G_slope": None}
    profile = run.profiles()
    inner, outer = OUTER_RADII
    span = math.log(outer / inner)

    def slope(values):
        a, b = (float(np.interp(radius, profile.R, values)) for radius in OUTER_RADII)
        return math.log(b / a) / span

    return {"outcome": run.outcome, "J": float(profile.det_a[0]), "G": float(profile.det_g[0]),
            "outer_J_slope": slope(profile.det_a), "outer_G_slope": slope(profile.det_g)}


def add_centre(row: dict) -> dict:
    """``row`` (a line of the law's side, ``sigma* > 0``) with its fold state
    (:func:`centre_state` at the bracket's upper end) in ``centre_J``, ``centre_G``,
    ``outer_J_slope`` and ``outer_G_slope``."""
    params = SpheroidParameters(sigma=row["sigma"], chi=row["chi"], mu=row["bracket"][1])
    state = centre_state(params.well_posed(row["ell"]), row["n"])
    return {**row, "centre_J": state["J"], "centre_G": state["G"],
            "outer_J_slope": state["outer_J_slope"], "outer_G_slope": state["outer_G_slope"]}


def _row(params, ell, side, tol, cache, with_centre) -> dict:
    n = grid_for(ell)
    problem = BoundaryProblem(params.well_posed(ell), RunOptions(n=n))
    point = find_boundary(problem, side, tol=tol, cache=cache)
    row = {"sigma": params.sigma, "chi": params.chi, "ell": ell, "n": n, "side": side,
           "status": point.status, "mu": point.mu, "bracket": list(point.bracket),
           "runs": point.runs, "seconds": point.seconds}
    if with_centre and point.mu is not None:
        row = add_centre(row)
    return row


def ell_lines(sigma: float, chi: float, ells=ELLS, *, tol: float = 5e-4, cache=None,
              kappa: float = 1.0, load: float = -1.0) -> list[dict]:
    """At each length: the law's line (:func:`law_side`, a verified bracket of width ``tol``)
    with, for ``sigma* > 0``, the fold state's centre (:func:`centre_state` at the bracket's
    upper end), and for ``sigma* <= 0`` also the complete-collapse line."""
    params = SpheroidParameters(chi=chi, sigma=sigma, kappa=kappa, load=load)
    sides = (law_side(sigma),) if sigma > 0 else ("survival", "collapse")
    return [_row(params, ell, side, tol, cache, sigma > 0 and side == law_side(sigma))
            for ell in ells for side in sides]


@dataclass(frozen=True)
class LawFit:
    """One law ``mu*_c(ell)`` at a point, held against the computed lines with
    ``ell <= FIT_ELL_MAX`` (``residuals``: line minus law).

    ``name``: ``centre`` (:class:`symbolic.ell_law.CentreLaw`: ``K`` the mean of
    ``-(mu_c + phi(J_c))`` over the fold states, ``ln ell_ref`` from their ``J_c``),
    ``centre_one_state`` (the same from the state at the longest length only: the other lines
    are predicted), ``asymptote`` (``A + B ln(1/ell)``, ``B`` of
    :func:`symbolic.ell_law.law_slope`, ``A`` fitted), ``straight`` (``A`` and ``B`` fitted),
    ``surface`` (``A + C ell``, both fitted: ``sigma* <= 0``). ``from_lines`` says what was
    taken from the lines."""

    name: str
    law: object
    constants: dict
    from_lines: str
    residuals: tuple
    #: how many constants were taken from the lines (a test needs more lines than that)
    constants_from_lines: int = 1

    def __call__(self, ell) -> float:
        return float(self.law(float(ell)))

    @property
    def max_residual(self) -> float:
        return float(np.max(np.abs(self.residuals))) if self.residuals else math.nan


def _held(name, law, constants, taken, ells, mus, count=1) -> LawFit:
    residuals = tuple(float(m - law(float(e))) for e, m in zip(ells, mus))
    return LawFit(name, law, constants, taken, residuals, count)


def fit_laws(sigma: float, rows: list[dict], *, kappa: float = 1.0) -> dict[str, LawFit]:
    """Every law that applies at ``sigma*`` (:class:`LawFit`), from the decided rows of the
    law's side with ``ell <= FIT_ELL_MAX``; empty with fewer than two such lines."""
    side = law_side(sigma)
    done = sorted((r for r in rows if r.get("side", "collapse") == side and r["mu"] is not None
                   and r["ell"] <= FIT_ELL_MAX + 1e-12), key=lambda r: -r["ell"])
    if len(done) < 2:
        return {}
    ells = np.array([r["ell"] for r in done])
    mus = np.array([r["mu"] for r in done])
    x = np.log(1.0 / ells)
    laws = {}
    slope, offset = (float(c) for c in np.polyfit(x, mus, 1))
    laws["straight"] = _held("straight", lambda e: offset + slope * math.log(1 / e),
                             {"A": offset, "B": slope}, "A and B fitted", ells, mus, 2)
    if sigma <= 0:
        c, a = (float(v) for v in np.polyfit(ells, mus, 1))
        laws["surface"] = _held("surface", lambda e: a + c * e, {"A": a, "C": c},
                                "A and C fitted", ells, mus, 2)
        return laws
    b = law_slope(sigma)
    a = float(np.mean(mus - b * x))
    laws["asymptote"] = _held("asymptote", lambda e: a + b * math.log(1 / e),
                              {"A": a, "B": b}, "A fitted", ells, mus)
    states = [(r["ell"], r["bracket"][1], r["centre_J"]) for r in done
              if r.get("centre_J") is not None]
    if states:
        base = CentreLaw(sigma, kappa)
        for name, used, taken in (
                ("centre", states, f"K from the {len(states)} lines and their centres"),
                ("centre_one_state", states[:1],
                 f"K from the line at ell = {states[0][0]:g} and its centre")):
            law = base.constants_from(used)
            laws[name] = _held(name, law, {"K": law.K, "log_ell_ref": law.log_ell_ref},
                               taken, ells, mus)
    return laws


def measured_exponents(rows: list[dict]) -> list[tuple[float, float, float]]:
    """``(ell, d ln J_c / d ln ell, b(J_c))`` between neighbouring lengths with fold states:
    the measured exponent of the centre against :func:`symbolic.ell_law.length_exponent` at the
    geometric mean of the two ``J_c``."""
    have = sorted((r for r in rows if r.get("centre_J")), key=lambda r: -r["ell"])
    out = []
    for a, b in zip(have, have[1:]):
        law = CentreLaw(a["sigma"])
        slope = math.log(b["centre_J"] / a["centre_J"]) / math.log(b["ell"] / a["ell"])
        out.append((b["ell"], slope, law.exponent(math.sqrt(a["centre_J"] * b["centre_J"]))))
    return out


def ell_trend(params, lengths, *, tol: float = 1e-3, cache=None) -> dict:
    """The law's line of ``params`` (all but ``mu*`` and the well-posed length;
    :func:`law_side`) at each length of ``lengths`` on ``grid_for(ell)`` cells, with its fold
    states and every law of :func:`fit_laws`: the JSON of ``sizecontrol convergence
    --lengths``."""
    from symbolic.errors import ParameterError, check_real

    ells = sorted({check_real("lengths", e, lower=0.0, lower_open=True, upper=1.0)
                   for e in lengths}, reverse=True)
    if len(ells) < 2:
        raise ParameterError(f"`lengths` must hold at least two lengths, got {list(lengths)}")
    side = law_side(params.sigma)
    rows = [_row(params, ell, side, tol, cache, params.sigma > 0) for ell in ells]
    laws = {name: {"constants": fit.constants, "residuals": list(fit.residuals),
                   "max_residual": fit.max_residual, "lines_held": len(fit.residuals),
                   "from_lines": fit.from_lines,
                   "constants_from_lines": fit.constants_from_lines}
            for name, fit in fit_laws(params.sigma, rows, kappa=params.kappa).items()}
    return {"sigma": params.sigma, "chi": params.chi, "kappa": params.kappa,
            "load": params.load, "tol": tol, "side": side, "fit_ell_max": FIT_ELL_MAX,
            "lines": rows, "law": laws}


def band_closure(params, parameter: str, closed: float, open_: float, *,
                 resolution: float | None = None, tol: float = 1e-3) -> dict:
    """Where the size-control band of ``params`` (all but ``mu*``; the well-posed length too
    when ``parameter`` is ``"sigma"``) closes, by bisection in ``parameter`` between a value
    where it is ``closed`` and one where it is open (``open_``): ``"ell"`` in ``log ell`` at the
    point's ``sigma*`` until the two lengths differ by a factor ``1 + resolution`` (default
    0.02), ``"sigma"`` at the point's length until they differ by ``resolution`` (default
    0.01). Each step runs both lines on ``grid_for(ell)`` cells (bracket width ``tol``) and
    :func:`analysis.phase.sweep.band_closed`. Returns the bracket and every step."""
    from analysis.phase.sweep import boundary_sweep
    from symbolic.errors import ParameterError

    if parameter not in ("ell", "sigma"):
        raise ParameterError(f"`parameter` must be 'ell' or 'sigma', got {parameter!r}")
    if parameter == "sigma" and not params.is_well_posed:
        raise ParameterError("`params`: the band's closing sigma* is sought at a fixed "
                             "well-posed length (growth_gradient > 0)")
    geometric = parameter == "ell"
    resolution = (0.02 if geometric else 0.01) if resolution is None else resolution
    steps = []

    def is_closed(value):
        point = (params.well_posed(value) if geometric
                 else replace(params, sigma=value))
        problem = BoundaryProblem(point, RunOptions(n=grid_for(point.growth_gradient)))
        row = boundary_sweep(problem, [params.chi], tol=tol, strategy="secant").rows()[0]
        steps.append({parameter: value, "n": problem.n, "band": row["band"],
                      "mu_collapse": row["mu_collapse"], "mu_unbounded": row["mu_unbounded"]})
        return row["band"] == "closed"

    lo, hi = sorted((closed, open_))
    if is_closed(lo) == is_closed(hi):
        return {"parameter": parameter, "closed": None, "open": None, "steps": steps,
                "reason": "the band is the same at both ends"}
    shut_low = steps[0]["band"] == "closed"

    def apart():
        return hi / lo > 1.0 + resolution if geometric else hi - lo > resolution

    while apart():
        mid = math.sqrt(lo * hi) if geometric else 0.5 * (lo + hi)
        if is_closed(mid) == shut_low:
            lo = mid
        else:
            hi = mid
    return {"parameter": parameter, "closed": lo if shut_low else hi,
            "open": hi if shut_low else lo, "steps": steps}


def _bracket(row) -> str:
    if row is None or row["mu"] is None:
        return "undecided"
    lo, hi = row["bracket"]
    return f"{row['mu']:.5f} ({lo:.5f} .. {hi:.5f})"


def _vs(fit: LawFit | None, row) -> str:
    if fit is None or row is None or row["mu"] is None:
        return " | "
    law = fit(row["ell"])
    mark = "" if row["ell"] <= FIT_ELL_MAX + 1e-12 else " (not held)"
    return f"{law:.4f} | {row['mu'] - law:+.4f}{mark}"


def table(rows: list[dict]) -> str:
    """Markdown: the lines and the laws per point and length (one table for ``sigma* > 0``,
    one for ``sigma* <= 0``), the centre's exponent against ``b(J_c)``, and per point and law
    its constants and largest residual on ``ell <= FIT_ELL_MAX``."""
    front = ["| sigma*, chi | ell | N | collapse line (bracket) | centre J_c, \\|G\\|_c "
             "| -(mu_c + phi(J_c)) | law (centre) | residual | asymptote B | residual "
             "| straight line | residual |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    edge = ["| sigma*, chi | ell | N | survival line (bracket) | complete-collapse line "
            "| law A + C ell | residual | straight line | residual |",
            "|---|---|---|---|---|---|---|---|---|"]
    exponents = ["| sigma*, chi | ell | d ln J_c / d ln ell (from the longer length) "
                 "| b(J_c) | S(J_c) | d mu_c / d ln(1/ell) | outer d ln J / d ln R "
                 "| outer d ln\\|G\\| / d ln R |", "|---|---|---|---|---|---|---|---|"]
    summary = ["| sigma*, chi | law | constants | taken from the lines "
               "| largest residual (ell <= 0.1) |", "|---|---|---|---|---|"]
    for sigma, chi in POINTS:
        mine = [r for r in rows if (r["sigma"], r["chi"]) == (sigma, chi)]
        side = law_side(sigma)
        lines = [r for r in mine if r.get("side", "collapse") == side]
        laws = fit_laws(sigma, mine)
        for row in lines:
            head = f"| {sigma:g}, {chi:g} | {row['ell']:g} | {row['n']} | {_bracket(row)} | "
            if sigma > 0:
                centre = " | "
                if row.get("centre_J") is not None:
                    k = -(row["bracket"][1] + CentreLaw(sigma).potential(row["centre_J"]))
                    centre = f"{row['centre_J']:.4f}, {row['centre_G']:.4f} | {k:.4f}"
                front.append(head + centre + " | " + " | ".join(
                    _vs(laws.get(n), row) for n in ("centre", "asymptote", "straight")) + " |")
            else:
                other = next((r for r in mine if r.get("side") == "collapse"
                              and r["ell"] == row["ell"]), None)
                edge.append(head + _bracket(other) + " | " + " | ".join(
                    _vs(laws.get(n), row) for n in ("surface", "straight")) + " |")
        if sigma > 0:
            by_ell = {r["ell"]: r for r in lines}
            for ell, measured, b in measured_exponents(lines):
                row = by_ell[ell]
                longer = min(e for e in by_ell if e > ell)
                rise = (row["mu"] - by_ell[longer]["mu"]) / math.log(longer / ell)
                slope = CentreLaw(sigma).slope(row["centre_J"])
                outer = " | ".join("" if row.get(k) is None else f"{row[k]:.4f}"
                                   for k in ("outer_J_slope", "outer_G_slope"))
                exponents.append(f"| {sigma:g}, {chi:g} | {ell:g} | {measured:.4f} | {b:.4f} "
                                 f"| {slope:.4f} | {rise:.4f} | {outer} |")
        for name, fit in laws.items():
            constants = ", ".join(f"{k} = {v:.4g}" for k, v in fit.constants.items())
            summary.append(f"| {sigma:g}, {chi:g} | {name} | {constants} | "
                           f"{fit.from_lines} | {fit.max_residual:.4f} |")
    return "\n".join(front + [""] + edge + [""] + exponents + [""] + summary)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.studies.ell_law",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="write the table into this file between the markers")
    parser.add_argument("--tol", type=float, default=5e-4, help="bracket width (default 5e-4)")
    parser.add_argument("--save", help="also write the computed lines here (JSON lines)")
    parser.add_argument("--rows", help="make the table from lines saved by --save instead of "
                        "computing them")
    parser.add_argument("--centres", action="store_true", help="with --rows: run the fold "
                        "states of the saved lines again (a minute; --save writes them)")
    parser.add_argument("--closure", nargs=4, type=float, default=None,
                        metavar=("SIGMA", "CHI", "CLOSED", "OPEN"),
                        help="instead: the length at which the band closes at (SIGMA, CHI), by "
                        "bisection between a closed and an open length (JSON)")
    parser.add_argument("--closure-sigma", nargs=4, type=float, default=None,
                        metavar=("ELL", "CHI", "CLOSED", "OPEN"),
                        help="instead: the sigma* at which the band closes at length ELL and "
                        "CHI, by bisection between a closed and an open sigma* (JSON)")
    args = parser.parse_args(argv)
    if args.closure:
        sigma, chi, closed, open_ = args.closure
        print(json.dumps(band_closure(SpheroidParameters(sigma=sigma, chi=chi), "ell", closed,
                                      open_)))
        return 0
    if args.closure_sigma:
        ell, chi, closed, open_ = args.closure_sigma
        print(json.dumps(band_closure(SpheroidParameters(chi=chi).well_posed(ell), "sigma",
                                      closed, open_)))
        return 0
    if args.rows:
        with open(args.rows) as handle:
            rows = [json.loads(line) for line in handle if line.strip()]
        if args.centres:
            rows = [add_centre(r) if r["sigma"] > 0 and r["mu"] is not None
                    and r.get("side", "collapse") == law_side(r["sigma"]) else r for r in rows]
            if args.save:
                with open(args.save, "w") as handle:
                    handle.writelines(json.dumps(row) + "\n" for row in rows)
    else:
        rows = []
        for sigma, chi in POINTS:
            rows += ell_lines(sigma, chi, tol=args.tol)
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
