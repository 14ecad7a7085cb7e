"""The study of docs/wellposed_study.md: models of the resorbed centre compared on grids.

    python -m analysis.studies.wellposed grids MODEL SCENARIO [--n 50 100 200 400] [--steady-rate 1e-10]
    python -m analysis.studies.wellposed boundary MODEL SIGMA CHI [--n ...] [--tol 1e-5] [--sides ...]
        [--steady-rate 1e-6] [--unbounded-volume 1e4]
    python -m analysis.studies.wellposed band MODEL SIGMA CHI LO HI [--n ...] [--count 12]
    python -m analysis.studies.wellposed table FILE.jsonl [FILE.jsonl ...]

MODEL is a name of ``MODELS`` (``SpheroidParameters`` keywords), SCENARIO one of ``SCENARIOS``.
``grids`` and ``boundary`` print one JSON object per line; ``table`` turns such lines into the
markdown rows of the study (differences, their ratios per doubling, observed order and the
verdict of ``sizecontrol convergence``, :func:`analysis.studies.convergence.verdict`).

Smooth measures of a resorbed region (``grids``): ``front_smooth`` is the initial radius where
``log|G|``, linear between cell midpoints, crosses ``log(g_floor)/2`` (the middle of the way
from ``|G| = 1`` to the floor), next to the resorbed core (or shell, for a living core);
``fraction_smooth`` is the initial volume inside (outside) it, ``fraction_share`` the sum of
``V0_k min(1, log|G|_k / log g_floor)`` over cells with ``|G|_k < 1`` (a crushed cell counted
by the share of the way to the floor it has gone).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from analysis.phase.boundary import BoundaryProblem, find_boundary
from analysis.studies.convergence import verdict
from analysis.studies.tradeoff.numerics import observed_order
from spheroid.model.discretization import Discretization, resorbed_size_for
from spheroid.integrate.outcome import OutcomeOptions
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate

def _well_posed(length: float) -> dict:
    """The model fields of the well-posed model of gradient length ``length``."""
    return SpheroidParameters().well_posed(length).model_variants()


SCENARIOS = {"fig6": dict(sigma=0.15, mu=2.0, chi=6.5), "mu1": dict(sigma=0.15, mu=1.0, chi=6.5),
             "neg": dict(sigma=-0.4, mu=1.0, chi=4.0)}
MODELS = {
    "paper": {},
    "floor0.1": dict(necrotic_floor=0.1),
    "floor0.3": dict(necrotic_floor=0.3),
    "current0.1": dict(anisotropy="current", ell=0.1),
    "current0.1+floor0.1": dict(anisotropy="current", ell=0.1, necrotic_floor=0.1),
    "current0.1+floor0.3": dict(anisotropy="current", ell=0.1, necrotic_floor=0.3),
    "current0.2+floor0.1": dict(anisotropy="current", ell=0.2, necrotic_floor=0.1),
    "current0.2+floor0.3": dict(anisotropy="current", ell=0.2, necrotic_floor=0.3),
    **{f"gradient{e}": _well_posed(e) for e in (0.1, 0.05, 0.02, 0.01, 0.005)},
    "gradient0.05+floor0.1": {**_well_posed(0.05), "necrotic_floor": 0.1},
}


def smooth_measures(run) -> dict:
    n, y = run.n, run.y[-1]
    log_g = y[:n] + 2.0 * y[n:]
    disc = Discretization(run.grid, run.params)
    threshold = 0.5 * disc.log_floor
    mid = 0.5 * (run.grid.nodes[:-1] + run.grid.nodes[1:])
    share = np.clip(log_g / disc.log_floor, 0.0, 1.0)
    out = {"fraction_share": float(np.sum(3.0 * run.grid.volumes * share))}
    dead = log_g < threshold
    if not dead.any():
        return {**out, "front_smooth": 0.0, "fraction_smooth": 0.0}
    if dead.all():
        return {**out, "front_smooth": 1.0, "fraction_smooth": 1.0}
    if dead[0]:  # a resorbed core: its outer edge
        b = int(np.argmax(~dead))
        a = b - 1
    else:  # a living core inside a resorbed shell: its outer edge
        a = n - 1 - int(np.argmax(~dead[::-1]))
        b = a + 1
    w = (threshold - log_g[a]) / (log_g[b] - log_g[a])
    front = float(mid[a] + w * (mid[b] - mid[a]))
    return {**out, "front_smooth": front,
            "fraction_smooth": front**3 if dead[0] else 1.0 - front**3}


def grids(args) -> None:
    params = SpheroidParameters(**SCENARIOS[args.scenario], **MODELS[args.model])
    for n in args.n:
        start = time.perf_counter()
        outcome = None
        if args.steady_rate is not None:  # below the default 1e-6, which leaves V/V0 ~1e-6 off
            resorbed = resorbed_size_for(params.necrotic_floor)
            outcome = OutcomeOptions(steady_rate=args.steady_rate, resorbed_size=resorbed)
        run = simulate(params, n=n, t_end=args.t_end, max_records=8, outcome=outcome,
                       rtol=args.rtol)
        prof = run.profiles()
        row = dict(model=args.model, scenario=args.scenario, n=n, outcome=run.outcome,
                   reason=run.reason, t_final=run.t_final,
                   volume_ratio=float(run.volume_ratio[-1]),
                   resorbed_fraction=prof.resorbed_fraction,
                   front_radius=prof.resorbed_core_radius,
                   resorbed_region=prof.resorbed_region,
                   hoop_stress_edge=prof.hoop_stress_edge,
                   seconds=time.perf_counter() - start, **smooth_measures(run))
        print(json.dumps(row), flush=True)


def boundary(args) -> None:
    for n in args.n:
        params = SpheroidParameters(**MODELS[args.model])
        outcome = OutcomeOptions(steady_rate=args.steady_rate,
                                 unbounded_volume=args.unbounded_volume,
                                 resorbed_size=resorbed_size_for(params.necrotic_floor))
        problem = BoundaryProblem.of(chi=args.chi, sigma=args.sigma, n=n, outcome=outcome,
                           **MODELS[args.model])
        for side in args.sides:
            point = find_boundary(problem, side, tol=args.tol)
            print(json.dumps(dict(model=args.model, sigma=args.sigma, chi=args.chi, n=n,
                                  side=side, status=point.status, mu=point.mu,
                                  bracket=list(point.bracket), runs=point.runs,
                                  upper_resorbed_fraction=point.upper_resorbed_fraction,
                                  seconds=point.seconds)), flush=True)


def band(args) -> None:
    """Runs at ``count`` values of ``mu*`` strictly inside ``(lo, hi)``: every one should end
    ``size_control`` with at most half of the body resorbed."""
    for n in args.n:
        for mu in np.linspace(args.lo, args.hi, args.count + 2)[1:-1]:
            params = SpheroidParameters(mu=float(mu), chi=args.chi, sigma=args.sigma,
                                        **MODELS[args.model])
            run = simulate(params, n=n, t_end=args.t_end, max_records=4)
            prof = run.profiles()
            print(json.dumps(dict(model=args.model, sigma=args.sigma, chi=args.chi, n=n,
                                  mu=float(mu), outcome=run.outcome, t_final=run.t_final,
                                  volume_ratio=float(run.volume_ratio[-1]),
                                  resorbed_fraction=prof.resorbed_fraction)), flush=True)


def _row(n, values) -> str:
    v = [float(x) for x in values]
    d = np.diff(v)
    ratios = [abs(d[i] / d[i + 1]) if d[i + 1] != 0 else math.inf for i in range(len(d) - 1)]
    order = observed_order(n[-3:], v[-3:]) if len(v) >= 3 else None
    return (" / ".join(f"{x:.8g}" for x in v) + " | "
            + ", ".join("inf" if math.isinf(r) else f"{r:.2f}" for r in ratios) + " | "
            + ("-" if order is None else f"{order:.2f}") + " | "
            + ("converged" if verdict(n, v) else "not_converged"))


def table(args) -> None:
    rows = [json.loads(line) for f in args.files for line in open(f) if line.strip()]
    if rows and "side" in rows[0]:
        keys = sorted({(r["model"], r["sigma"], r["chi"], r["side"]) for r in rows},
                      key=lambda k: (k[0], -k[1], k[3]))
        for key in keys:
            sel = sorted((r for r in rows if (r["model"], r["sigma"], r["chi"], r["side"]) == key),
                         key=lambda r: r["n"])
            n = [r["n"] for r in sel]
            mus = [math.nan if r["mu"] is None else r["mu"] for r in sel]
            print(f"| {key[0]} | {key[1]:g}, {key[2]:g} | {key[3]} | {_row(n, mus)} |")
        return
    keys = sorted({(r["model"], r["scenario"]) for r in rows}, key=lambda k: (k[1], k[0]))
    for model, scenario in keys:
        sel = sorted((r for r in rows if (r["model"], r["scenario"]) == (model, scenario)),
                     key=lambda r: r["n"])
        n = [r["n"] for r in sel]
        outcomes = "/".join(r["outcome"][:4] for r in sel)
        for q in ("volume_ratio", "resorbed_fraction", "fraction_smooth", "fraction_share",
                  "front_radius",
                  "front_smooth", "hoop_stress_edge"):
            print(f"| {model} | {scenario} | {q} | {_row(n, [r[q] for r in sel])} | {outcomes} |")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("grids")
    p.add_argument("model", choices=MODELS)
    p.add_argument("scenario", choices=SCENARIOS)
    p.add_argument("--n", type=int, nargs="+", default=[50, 100, 200, 400])
    p.add_argument("--t-end", type=float, default=2000.0)
    p.add_argument("--steady-rate", type=float, default=None)
    p.add_argument("--rtol", type=float, default=None)
    p.set_defaults(run=grids)
    for name, fun in (("boundary", boundary), ("band", band)):
        p = sub.add_parser(name)
        p.add_argument("model", choices=MODELS)
        p.add_argument("sigma", type=float)
        p.add_argument("chi", type=float)
        if name == "band":
            p.add_argument("lo", type=float)
            p.add_argument("hi", type=float)
            p.add_argument("--count", type=int, default=12)
            p.add_argument("--t-end", type=float, default=2000.0)
        else:
            p.add_argument("--tol", type=float, default=1e-5)
            p.add_argument("--sides", nargs="+", default=["collapse", "survival", "unbounded"],
                           choices=["collapse", "survival", "unbounded"])
            # the outcome test's resolution: a run within ~steady_rate of a transition, or
            # whose steady volume exceeds unbounded_volume, is taken for the other side
            p.add_argument("--steady-rate", type=float, default=1e-6)
            p.add_argument("--unbounded-volume", type=float, default=1e4)
        p.add_argument("--n", type=int, nargs="+", default=[50, 100, 200, 400])
        p.set_defaults(run=fun)
    p = sub.add_parser("table")
    p.add_argument("files", nargs="+")
    p.set_defaults(run=table)
    args = parser.parse_args(argv)
    args.run(args)


if __name__ == "__main__":
    sys.exit(main())
