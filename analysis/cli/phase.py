"""``boundary``, ``fold-curve`` and ``stability-map``: phase boundaries of the spheroid and
its behaviour at the extremes of the parameters (:mod:`analysis.phase`)."""

from __future__ import annotations

import dataclasses

from analysis.phase import STRATEGIES
from spheroid.integrate.options import RunOptions
from spheroid.integrate.presets import PRESETS
from spheroid.model.parameters import SpheroidParameters

from ._common import (
    FIGURE_EXTENSIONS,
    CommandLineError,
    add_accuracy,
    add_cache,
    add_csv,
    add_json,
    add_workers,
    emit,
    flag_lines,
    fmt,
    output_file,
    positive,
    save_figure,
    workers,
    write_csv,
)
from .fields import add_fields, field_values

__all__ = ["register"]

#: the physical parameters that ``boundary`` takes as flags besides ``--chi`` (a list); ``mu``
#: is the one varied
PHYSICS_FLAGS = tuple(f.name for f in dataclasses.fields(SpheroidParameters)
                      if f.name not in ("mu", "chi"))
#: the physical parameters of ``fold-curve`` besides ``--chi`` and ``--growth-gradient``
FOLD_CURVE_PHYSICS = tuple(name for name in PHYSICS_FLAGS if name != "growth_gradient")
#: its run options (``--method`` is the boundary search's; the integrator is the default one)
RUN_FLAGS = ("n", "accuracy", "rtol", "atol", "t_end", "max_t_end")


def _boundary(args) -> None:
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.sweep import PDE_MODEL, REDUCED_MODEL, boundary_sweep
    from analysis.runtime.cache import ResultCache
    from spheroid.integrate.presets import preset

    if args.observe_at is None and args.resorbed_share is not None:
        raise CommandLineError("sizecontrol boundary: argument --resorbed-share: needs "
                               "--observe-at (the finite-horizon boundary)")
    if args.observe_at is not None:
        ignored = [flag for flag, value in (("--survival", args.survival), ("--plot", args.plot),
                                            ("--method continuation",
                                             args.method == "continuation")) if value]
        if ignored:
            raise CommandLineError(f"sizecontrol boundary: argument {ignored[0]}: not used with "
                                   "--observe-at (the finite-horizon boundary)")
    if args.method is None:  # the exact reduced model where it answers, else the PDE
        exact = args.sigma == 0.0 and args.observe_at is None
        args.method = "reduced" if exact else STRATEGIES[0]
    if args.method == "reduced" and (args.sigma != 0.0 or args.observe_at is not None):
        raise CommandLineError("sizecontrol boundary: argument --method reduced: the reduced "
                               "model answers only at --sigma 0 without --observe-at")
    if args.method == "continuation":
        ignored = [flag for flag, value in (("--survival", args.survival), ("--plot", args.plot),
                                            ("--tol", args.tol)) if value]
        if ignored:
            raise CommandLineError(f"sizecontrol boundary: argument {ignored[0]}: not used by --method "
                                   "continuation (only by the bracket searches on outcomes)")
    physics = field_values(SpheroidParameters, args, PHYSICS_FLAGS)
    physics["chi"] = args.chi[0]
    options = RunOptions(**field_values(RunOptions, args, RUN_FLAGS)).resolved()
    args.n = options.n
    args.tol = preset(options.accuracy).boundary_tol if args.tol is None else args.tol
    problem = BoundaryProblem(SpheroidParameters(**physics), options)
    cache = ResultCache(args.cache_dir, enabled=not args.no_cache)
    if args.observe_at is not None:
        return _horizon_boundary(args, problem, cache)
    with workers(args) as (jobs, executor):
        if args.method == "continuation":
            from analysis.phase.continuation import continuation_rows

            rows = continuation_rows(problem, args.chi, cache=cache, jobs=jobs,
                                     executor=executor, progress=not args.json)
            records = rows.to_records()
            model_name = PDE_MODEL
        else:
            sweep = boundary_sweep(problem, args.chi, tol=args.tol, cache=cache, jobs=jobs,
                                   executor=executor, progress=not args.json,
                                   survival=args.survival, strategy=args.method)
            rows, records = sweep.rows(), sweep.to_records()
            model_name = sweep.model
        if args.plot:
            save_figure(sweep.plot().figure, args.plot, bbox_inches="tight",
                        title=f"sizecontrol boundary: {sweep.label()}", params=problem)
    sides = ("collapse",) if args.method == "continuation" else (
        ("collapse", "survival", "unbounded") if args.survival else ("collapse", "unbounded"))
    exact = model_name == REDUCED_MODEL
    payload = {"sigma": args.sigma, "kappa": args.kappa, "load": args.load,
               "n": None if exact else args.n, "tol": 0.0 if exact else args.tol,
               "method": args.method, "model": model_name, "rows": rows,
               "not_grid_converged": {} if exact else _line_flags(problem, sides)}
    if args.csv:
        payload["csv"] = write_csv(args.csv, records)

    def cell(value):  # None: not determined (undecided, or not offered by the method)
        return "n/a" if value is None else fmt(value)

    def table(p):
        grid = "" if p["n"] is None else f" n={p['n']}"
        how = "exact" if p["n"] is None else f"{p['method']}, tol {p['tol']:g}"
        lines = [f"sigma*={p['sigma']:g} kappa={p['kappa']:g} p_ext={p['load']:g}{grid} "
                 f"({how}); model: {p['model']}",
                 f"{'chi':>8} {'mu_collapse':>14} {'mu_unbounded':>14} {'runs':>6} {'seconds':>9}"]
        for r in p["rows"]:
            lines.append(f"{r['chi']:>8g} {cell(r['mu_collapse']):>14} "
                         f"{cell(r['mu_unbounded']):>14} {r['runs']:>6} {r['seconds']:>9.3g}")
            if "mu_survival" in r:
                lines.append(f"{'':>8} survival (half alive): {cell(r['mu_survival'])}")
            if "note" in r:
                lines.append(f"{'':>8} {r['note']}")
            if r.get("status") and not isinstance(r["status"], list) and r["status"] != "fold":
                lines.append(f"{'':>8} {r['status']}: {r['message']}")
        lines += [f"csv: {p['csv']}"] if "csv" in p else []
        return "\n".join(lines + flag_lines(p["not_grid_converged"]))

    emit(payload, args.json, table, params=problem)


def _horizon_boundary(args, problem, cache) -> None:
    """``boundary --observe-at T``: the finite-horizon line (:mod:`analysis.phase.horizon`)."""
    from analysis.phase.horizon import horizon_sweep
    from symbolic.errors import check_real

    share = 0.5 if args.resorbed_share is None else check_real(
        "resorbed_share", args.resorbed_share, lower=0.0, upper=1.0, lower_open=True,
        upper_open=True)
    with workers(args) as (jobs, executor):
        rows = horizon_sweep(problem, args.chi, args.observe_at, share=share, tol=args.tol,
                             cache=cache, jobs=jobs, executor=executor, progress=not args.json)
    payload = {"sigma": args.sigma, "kappa": args.kappa, "load": args.load, "n": args.n,
               "tol": args.tol, "observe_at": args.observe_at, "resorbed_share": share,
               "rows": rows, "not_grid_converged": _line_flags(problem, ("horizon",))}
    if args.csv:
        from spheroid.results.provenance import provenance

        origin = provenance(problem)
        flat = [{**{k: v for k, v in row.items() if k not in ("bracket", "fractions",
                                                                "history")},
                 "bracket_lo": row["bracket"][0], "bracket_hi": row["bracket"][1],
                 "kappa": problem.kappa, "load": problem.load, **origin} for row in rows]
        payload["csv"] = write_csv(args.csv, flat)

    def table(p):
        lines = [f"sigma*={p['sigma']:g} kappa={p['kappa']:g} p_ext={p['load']:g} n={p['n']}: "
                 f"resorbed share {p['resorbed_share']:g} at T = {p['observe_at']:g} "
                 f"(tol {p['tol']:g})",
                 f"{'chi':>8} {'mu_resorbed':>14} {'interpolated':>14} {'runs':>6} "
                 f"{'seconds':>9}"]
        for r in p["rows"]:
            mu = "n/a" if r["mu"] is None else fmt(r["mu"])
            root = "n/a" if r["mu_interpolated"] is None else fmt(r["mu_interpolated"])
            lines.append(f"{r['chi']:>8g} {mu:>14} {root:>14} {r['runs']:>6} "
                         f"{r['seconds']:>9.3g}")
            if r["status"] != "converged":
                lines.append(f"{'':>8} {r['status']}: {r['reason']}")
        lines += [f"csv: {p['csv']}"] if "csv" in p else []
        return "\n".join(lines + flag_lines(p["not_grid_converged"]))

    emit(payload, args.json, table, params=problem)


def _fold_curve(args) -> None:
    """``fold-curve``: the collapse fold followed in chi or in growth_gradient
    (:func:`analysis.phase.fold_curve.fold_curve`)."""
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.fold_curve import fold_curve

    several = [name for name in ("chi", "growth_gradient") if len(getattr(args, name)) > 1]
    if len(several) > 1:
        raise CommandLineError("sizecontrol fold-curve: argument --growth-gradient: give "
                               "several values of --chi or of --growth-gradient, not of both")
    parameter = several[0] if several else "chi"
    if min(args.growth_gradient) <= 0.0:
        raise CommandLineError("sizecontrol fold-curve: argument --growth-gradient: must be "
                               "> 0 (the fold is the collapse line of the well-posed model)")
    physics = field_values(SpheroidParameters, args, FOLD_CURVE_PHYSICS)
    physics["chi"], physics["growth_gradient"] = args.chi[0], args.growth_gradient[0]
    options = RunOptions(**field_values(RunOptions, args, RUN_FLAGS)).resolved()
    problem = BoundaryProblem(SpheroidParameters(**physics), options)
    with workers(args) as (jobs, executor):
        curve = fold_curve(problem, parameter, getattr(args, parameter),
                           witnessed=not args.no_witness, witness_offset=args.witness_offset,
                           jobs=jobs, executor=executor, progress=not args.json)
    records = curve.to_records()
    payload = {"parameter": parameter, "sigma": problem.sigma, "kappa": problem.kappa,
               "load": problem.load, "n": problem.n, "chi": None if parameter == "chi"
               else problem.chi, "growth_gradient": None if parameter == "growth_gradient"
               else problem.growth_gradient, "witnessed": not args.no_witness,
               "points": [{k: r[k] for k in curve.COLUMNS} for r in records]}
    if args.csv:
        payload["csv"] = write_csv(args.csv, records)
    if args.plot:
        save_figure(curve.plot().figure, args.plot, bbox_inches="tight",
                    title="sizecontrol fold-curve", params=problem)
        payload["plot"] = args.plot

    def table(p):
        fixed = (f"chi={p['chi']:g}" if p["parameter"] == "growth_gradient"
                 else f"growth_gradient={p['growth_gradient']:g}")
        lines = [f"fold curve in ({p['parameter']}, mu*): sigma*={p['sigma']:g} "
                 f"kappa={p['kappa']:g} p_ext={p['load']:g} {fixed} n={p['n']}",
                 f"{p['parameter']:>16} {'mu_fold':>14} {'mu_collapse':>14} {'status':>17} "
                 f"{'start':>8} {'seconds':>9}"]
        def cell(value):
            return "n/a" if value is None else fmt(value)

        for r in p["points"]:
            lines.append(f"{r['value']:>16g} {cell(r['mu_fold']):>14} "
                         f"{cell(r['mu_collapse']):>14} {r['status']:>17} {r['start']:>8} "
                         f"{r['seconds']:>9.3g}")
            if r["status"] not in ("fold", "fold_collapse"):
                lines.append(f"{'':>16} {r['message']}")
        lines += [f"{k}: {p[k]}" for k in ("csv", "plot") if k in p]
        return "\n".join(lines)

    # on a curve in growth_gradient the model changes along it: no single model label
    emit(payload, args.json, table, params=problem if parameter == "chi" else None)


def _line_flags(problem, sides) -> dict:
    """``{"mu_SIDE": reason}`` for the lines of ``problem`` that are not grid-converged
    (:func:`spheroid.results.grid_dependence.line_grid_dependence`)."""
    from spheroid.results.grid_dependence import line_grid_dependence

    params = problem.params_at(0.0)
    flags = {}
    for side in sides:
        reason = line_grid_dependence(params, side, n=problem.n)
        if reason is not None:
            flags["mu_resorbed" if side == "horizon" else f"mu_{side}"] = reason
    return flags


def _stability_map(args) -> None:
    from dataclasses import replace

    from analysis.phase.stability_map import full_map, quick_map, stability_map
    from analysis.runtime.cache import ResultCache
    from symbolic.errors import SolverError

    cache = ResultCache(args.cache_dir, enabled=not args.no_cache)
    cells = full_map() if args.full else quick_map()
    if args.accuracy is not None:
        cells = [replace(cell, accuracy=args.accuracy) for cell in cells]
    with workers(args) as (jobs, executor):
        result = stability_map(cells, jobs=jobs, executor=executor, cache=cache,
                               progress=not args.json)
    payload = {"map": "full" if args.full else "quick", **result.as_dict()}
    if args.csv:
        payload["csv"] = write_csv(args.csv, result.to_records())
    if args.out:
        from symbolic.errors import OutputError
        from symbolic.files import write_text

        try:
            write_text(args.out, result.to_markdown())
        except OutputError as exc:
            raise OutputError(f"`out`: {exc}") from None
        payload["out"] = args.out
    emit(payload, args.json, lambda p: result.to_markdown(cells=False)
         + (f"\nreport: {p['out']}" if "out" in p else "")
         + (f"\ncsv: {p['csv']}" if "csv" in p else ""))
    summary = payload["summary"]
    if summary["non_finite"] or summary["unexpected"]:  # printed above; the exit status says it
        raise SolverError(f"stability map: {len(summary['non_finite'])} cell(s) with non-finite "
                          f"numbers, {len(summary['unexpected'])} cell(s) missed their expected "
                          "outcome")


def register(sub) -> None:
    """Add ``boundary``, ``fold-curve`` and ``stability-map`` to the ``sizecontrol`` subparsers ``sub``."""
    p = sub.add_parser("boundary", help="phase boundaries of the spheroid "
                       "(verified brackets of long-time outcomes)")
    add_fields(p, SpheroidParameters, ("chi",) + PHYSICS_FLAGS, required=("sigma", "chi"),
               many=("chi",), help={"chi": "growth penalties chi (one line point each)"})
    add_fields(p, RunOptions, RUN_FLAGS, help={"accuracy": "preset of grid, tolerances and "
                                               "bracket width"})
    p.add_argument("--tol", type=float, default=None, help="bracket width in mu* (default from "
                   "--accuracy: " + " / ".join(f"{s.boundary_tol:g}" for s in PRESETS.values())
                   + ")")
    add_workers(p)
    p.add_argument("--method", choices=("reduced",) + STRATEGIES + ("continuation",),
                   default=None,
                   help="reduced: the exact reduced model of the homogeneous sphere (the "
                   "default at --sigma 0); a verified bracket of long-time outcomes of the "
                   f"spheroid, searched by {STRATEGIES[0]} steps on a per-run indicator (the "
                   "default otherwise) or by bisection; or steady-state continuation to the "
                   "collapse fold")
    p.add_argument("--survival", action="store_true", help="also the survival boundary (at least "
                   "half of the body alive; which lines converge with the grid: the "
                   "not_grid_converged field and docs/numerics.md)")
    p.add_argument("--observe-at", type=positive, default=None, metavar="T",
                   help="the finite-horizon boundary instead: the mu* at which the resorbed "
                   "share of the body at time T crosses --resorbed-share")
    p.add_argument("--resorbed-share", type=float, default=None,
                   help="with --observe-at: the resorbed share of the initial volume "
                   "(default 0.5)")
    add_cache(p)
    p.add_argument("--plot", type=output_file(*FIGURE_EXTENSIONS), default=None,
                   help="also draw the region diagram into this file (PNG, PDF, SVG, ...)")
    add_csv(p)
    add_json(p)
    p.set_defaults(handler=_boundary)

    p = sub.add_parser("fold-curve", help="the collapse line of the well-posed model as the "
                       "fold of the steady branch, followed in chi or in growth_gradient, each "
                       "point witnessed by one run")
    add_fields(p, SpheroidParameters, ("chi", "growth_gradient") + FOLD_CURVE_PHYSICS,
               required=("sigma", "chi", "growth_gradient"), many=("chi", "growth_gradient"),
               help={"chi": "growth penalties chi (several: the curve in chi)",
                     "growth_gradient": "lengths ell > 0 of the well-posed model (several: the "
                     "curve in ell)"})
    add_fields(p, RunOptions, RUN_FLAGS, help={"accuracy": "preset of grid and tolerances"})
    p.add_argument("--witness-offset", type=positive, default=None, help="how far below each "
                   "fold the witness run is made (default 2e-4)")
    p.add_argument("--no-witness", action="store_true", help="the folds only, no witness runs "
                   "(then no point is reported as a collapse line)")
    add_workers(p)
    p.add_argument("--plot", type=output_file(*FIGURE_EXTENSIONS), default=None,
                   help="also draw the curve into this file (PNG, PDF, SVG, ...)")
    add_csv(p)
    add_json(p)
    p.set_defaults(handler=_fold_curve)

    p = sub.add_parser("stability-map", help="run the spheroid at the extremes of the parameters "
                       "and check that every run ends classified and finite")
    p.add_argument("--full", action="store_true", help="the full map (N up to 400, more cells; "
                   "long) instead of the quick one")
    add_workers(p)
    add_accuracy(p, "tolerance preset of every cell (rtol, atol, steady-state threshold; "
                 "each cell keeps its own N)")
    add_cache(p)
    p.add_argument("--out", type=output_file(".md", ".markdown", ".txt"), default=None,
                   help="also write the Markdown report to this file (.md)")
    add_csv(p)
    add_json(p)
    p.set_defaults(handler=_stability_map)
