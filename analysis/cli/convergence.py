"""``convergence``: one parameter point on several grids (:mod:`analysis.studies.convergence`)."""

from __future__ import annotations

import dataclasses

from spheroid.integrate.options import RunOptions
from symbolic.errors import N_MAX

from ._common import (
    CommandLineError,
    add_cache,
    add_csv,
    add_json,
    count,
    emit,
    positive,
    write_csv,
)
from .fields import add_fields, field_values

__all__ = ["register"]


def _convergence(args) -> None:
    from analysis.studies.convergence import convergence
    from spheroid.model.parameters import SpheroidParameters

    params = SpheroidParameters(**field_values(SpheroidParameters, args))
    if args.lengths:
        return _ell_trend(args, params)
    if args.observe_at is None:
        extra = [flag for flag, given in (("--boundary", args.boundary),
                                          ("--tol", args.tol is not None),
                                          ("--resorbed-share", args.resorbed_share is not None))
                 if given]
        if extra:
            raise CommandLineError(f"sizecontrol convergence: argument {extra[0]}: needs "
                                   "--observe-at (the finite-horizon boundary)")
    else:
        if args.t_end is not None:
            raise CommandLineError("sizecontrol convergence: argument --t-end: not with "
                                   "--observe-at (every run ends at the observation time)")
        if args.lines:
            raise CommandLineError("sizecontrol convergence: argument --lines: long-time lines; "
                                   "with --observe-at use --boundary")
    boundary = None
    if args.boundary:
        from analysis.runtime.cache import ResultCache
        from symbolic.errors import check_real

        share = 0.5 if args.resorbed_share is None else check_real(
            "resorbed_share", args.resorbed_share, lower=0.0, upper=1.0, lower_open=True,
            upper_open=True)
        boundary = {"tol": 1e-3 if args.tol is None else args.tol, "share": share,
                    "cache": ResultCache(args.cache_dir, enabled=not args.no_cache)}
    cache = None
    if args.lines:
        from analysis.runtime.cache import ResultCache

        cache = ResultCache(args.cache_dir, enabled=not args.no_cache)
    result = convergence(params, n=args.n, t_end=args.t_end, observe_at=args.observe_at,
                         boundary=boundary, lines=tuple(args.lines), line_tol=args.line_tol,
                         steady_rate=args.steady_rate, unbounded_volume=args.unbounded_volume,
                         solver_rtol=args.rtol, cache=cache, noise=args.noise, seed=args.seed)
    payload = result.as_dict()
    if args.observe_at is not None:
        horizon = f"observe_at = {args.observe_at:g}"
    elif result.t_end is not None:
        horizon = f"t_end = {result.t_end:g}"
    else:
        horizon = "long-time (t_end {:g}, x4 up to {:g} while undecided)".format(
            RunOptions.t_end, RunOptions.max_t_end)

    def table(p):
        lines = [f"convergence: mu={args.mu:g} chi={args.chi:g} sigma={args.sigma:g} "
                 f"kappa={args.kappa:g} p_ext={args.load:g}"
                 + "".join(f" {k}={v:g}" if isinstance(v, float) else f" {k}={v}"
                           for k, v in params.model_variants().items())
                 + (f" noise={args.noise:g} seed={args.seed}" if args.noise else "")
                 + f", n = {p['n']}, {horizon}, outcomes {p['outcomes']}"]
        for name, q in p["quantities"].items():
            order = "-" if q["observed_order"] is None else f"{q['observed_order']:.3g}"
            rich = "-" if q["richardson"] is None else f"{q['richardson']:.8g}"
            values = " / ".join("undecided" if v is None else f"{v:.8g}" for v in q["values"])
            verdict = q["verdict"]
            lines.append(f"{name}: {values}; order {order}; Richardson {rich}; {verdict}")
        for point in p.get("boundaries", []):
            lo, hi = point["bracket"]
            if "side" in point:  # a long-time line
                where = ("undecided" if point["mu"] is None else
                         f"{point['mu']:.8g} (bracket {lo:.8g} .. {hi:.8g})")
                lines.append(f"{point['side']} n={point['n']}: mu* = {where}, "
                             f"{point['runs']} runs; {point['reason']}")
                continue
            where = ("undecided" if point["mu"] is None else
                     f"{point['mu']:.6g} (bracket {lo:.6g} .. {hi:.6g})")
            lines.append(f"boundary n={point['n']}: resorbed share {point['share']:g} at "
                         f"T = {point['observe_at']:g}: mu* = {where}, {point['runs']} runs; "
                         f"{point['reason']}")
        lines += [f"csv: {p['csv']}"] if "csv" in p else []
        return "\n".join(lines)

    if args.csv:
        payload["csv"] = write_csv(args.csv, result.to_records())

    emit(payload, args.json, table, params=params)


def _ell_trend(args, params) -> None:
    """``convergence --lengths``: the line where the intact state is lost, over the lengths of
    the well-posed model, with its laws (:func:`analysis.studies.ell_law.ell_trend`)."""
    from analysis.runtime.cache import ResultCache
    from analysis.studies.ell_law import ell_trend

    if args.observe_at is not None or args.boundary:
        raise CommandLineError("sizecontrol convergence: argument --lengths: the long-time "
                               "collapse line only (not with --observe-at or --boundary)")
    payload = ell_trend(params, args.lengths, tol=args.line_tol,
                        cache=ResultCache(args.cache_dir, enabled=not args.no_cache))

    def table(p):
        lines = [f"{p['side']} line over the well-posed length ell: chi={p['chi']:g} "
                 f"sigma={p['sigma']:g} kappa={p['kappa']:g} p_ext={p['load']:g}, "
                 f"N = max(50, 10/ell), tol {p['tol']:g}",
                 f"{'ell':>9} {'N':>6} {'mu_' + p['side']:>14}"
                 + (f" {'centre J_c':>11}" if p["sigma"] > 0 else "")]
        for r in p["lines"]:
            mu = "undecided" if r["mu"] is None else f"{r['mu']:.8g}"
            centre = "" if r.get("centre_J") is None else f"{r['centre_J']:.5g}"
            lines.append(f"{r['ell']:>9g} {r['n']:>6} {mu:>14}"
                         + (f" {centre:>11}" if p["sigma"] > 0 else ""))
        for name, law in p["law"].items():
            constants = ", ".join(f"{k} = {v:.5g}" for k, v in law["constants"].items())
            lines.append(f"law {name} ({constants}; {law['from_lines']}): largest residual "
                         f"{law['max_residual']:.3g} on {law['lines_held']} lines with ell <= "
                         f"{p['fit_ell_max']:g}"
                         + (" (no more lines than constants taken from them: no test)"
                            if law["lines_held"] <= law["constants_from_lines"] else ""))
        if not p["law"]:
            lines.append(f"law: fewer than two decided lines with ell <= {p['fit_ell_max']:g}")
        return "\n".join(lines)

    emit(payload, args.json, table)


def register(sub) -> None:
    """Add ``convergence`` to the ``sizecontrol`` subparsers ``sub`` (defaults: Fig. 6)."""
    from spheroid.model.parameters import SpheroidParameters

    p = sub.add_parser("convergence", help="grid convergence of a run's outcomes (V/V0, stresses, "
                       "resorbed fraction, front) with observed order, Richardson estimate and "
                       "a verdict")
    add_fields(p, SpheroidParameters, [f.name for f in dataclasses.fields(SpheroidParameters)])
    p.add_argument("--n", type=count(8, N_MAX), nargs="+", default=[25, 50, 100],
                   help="grid sizes, increasing (default 25 50 100)")
    p.add_argument("--t-end", type=float, default=None, help="end time of every run (default: "
                   f"{RunOptions.t_end:g}, repeated with 4x the end time up to "
                   f"{RunOptions.max_t_end:g} while undecided); the long-time quantities are "
                   "read at the end")
    p.add_argument("--noise", type=float, default=0.0, help="amplitude of smooth initial noise "
                   "in log gamma, the same continuous field on every grid (default 0: uniform "
                   "start)")
    p.add_argument("--seed", type=int, default=None, help="seed of the noise (required with "
                   "--noise)")
    p.add_argument("--observe-at", type=positive, default=None, metavar="T",
                   help="a finite-horizon study: every run ends at T and the quantities are its "
                   "state there (interpolated resorbed fraction and front, V/V0)")
    p.add_argument("--boundary", action="store_true", help="with --observe-at: also the "
                   "finite-horizon boundary (mu* where the resorbed share at T is crossed) on "
                   "every grid")
    p.add_argument("--tol", type=positive, default=None,
                   help="bracket width of --boundary in mu* (default 1e-3)")
    p.add_argument("--resorbed-share", type=float, default=None,
                   help="resorbed share of --boundary (default 0.5)")
    p.add_argument("--lines", nargs="+", default=[], choices=("collapse", "survival",
                                                               "unbounded"),
                   help="also these long-time phase lines in mu* on every grid (bracket "
                   "width --line-tol)")
    p.add_argument("--line-tol", type=positive, default=1e-3,
                   help="bracket width of --lines in mu* (default 1e-3; choose it well below "
                   "the differences between grids)")
    p.add_argument("--lengths", type=positive, nargs="+", default=None, metavar="ELL",
                   help="instead: where the intact state is lost (the collapse line for "
                   "sigma* > 0, the survival line otherwise) in the well-posed model at each "
                   "of these lengths ell (N = max(50, 10/ell)), with the fold's centre, the "
                   "derived law and the residuals (docs/numerics.md, the law of ell)")
    p.add_argument("--steady-rate", type=positive, default=None,
                   help="steady-state threshold of the outcome test (default 1e-6; the fine "
                   "grids of a converging model need a lower one: docs/numerics.md)")
    p.add_argument("--unbounded-volume", type=positive, default=None,
                   help="volume cap of the outcome test in V0 (default 1e4)")
    p.add_argument("--rtol", type=positive, default=None,
                   help="relative tolerance of every run (default from simulate's preset)")
    add_cache(p)
    add_csv(p)
    add_json(p)
    p.set_defaults(handler=_convergence)
