"""The ``sizecontrol`` command line.

Every subcommand accepts ``--json`` and then prints exactly one JSON object on stdout. Parameter
flags are spelled the same everywhere (``--mu --chi --sigma --kappa --load --n --t-end --g0
--seed``); they carry the names of the Python arguments, so an error message that names an argument
in backticks names the flag. Bad input exits with status 2 and one line on stderr; a numerical
failure exits with status 1 and one line; neither prints a traceback (set ``SIZECONTROL_DEBUG=1``
to see one). Heavy modules are imported inside the subcommand that needs them, so that the
analytic commands start fast. ``figures`` is the one place where :mod:`analysis` reaches up to
:mod:`paper_figs` (lazily, inside the subcommand): the command line is the package's top.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from spheroid.presets import PRESETS

__all__ = ["main", "build_parser"]


class CommandLineError(Exception):
    """Bad usage detected by the parser; carries one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of usage + message
        raise CommandLineError(f"{self.prog}: {message}")


def _emit(payload: dict, as_json: bool, table) -> None:
    if as_json:
        # allow_nan=False: a NaN or infinity must never reach the output silently
        print(json.dumps(payload, allow_nan=False))
    else:
        print(table(payload))


def _fmt(value) -> str:
    if value is None:
        return "inf"
    if isinstance(value, float):
        return f"{value:.10g}"
    return str(value)


def _model(args):
    from .reduced import ReducedModel

    kwargs = {}
    if args.kappa is not None:
        kwargs["kappa"] = args.kappa
    if args.load is not None:
        kwargs["load"] = args.load
    return ReducedModel(args.model, **kwargs)


# ----------------------------------------------------------------------------- regions
def _regions(args) -> None:
    from .regions import regions

    model = _model(args)
    diagram = regions(model, args.chi)
    payload = {"model": model.model, "c_hat": model.c_hat, "rows": diagram.rows()}

    def table(p):
        lines = [f"{model.describe()}: c_hat = {_fmt(p['c_hat'])}",
                 f"{'chi':>12} {'mu_collapse':>18} {'mu_unbounded':>18}"]
        lines += [f"{_fmt(r['chi']):>12} {_fmt(r['mu_collapse']):>18} "
                  f"{_fmt(r['mu_unbounded']):>18}" for r in p["rows"]]
        return "\n".join(lines)

    _emit(payload, args.json, table)


# ----------------------------------------------------------------------------- fixed points
def _fixed_points(args) -> None:
    from .fixed_points import fixed_points

    model = _model(args)
    result = fixed_points(model, args.chi, args.mu)
    payload = result.as_dict()

    def table(p):
        lines = [f"{model.describe()}, chi = {_fmt(args.chi)}, mu = {_fmt(args.mu)}",
                 f"regime: {p['regime']}", f"final size |G|: {_fmt(p['final_size'])}",
                 f"{'|G|':>22} {'stability':>10}"]
        lines += [f"{_fmt(fp['g']):>22} {'stable' if fp['stable'] else 'unstable':>10}"
                  for fp in p["fixed_points"]]
        if p["regime"] == "size_control":
            lines.append(f"initial sizes below {_fmt(result.collapse_threshold)} collapse")
        return "\n".join(lines)

    _emit(payload, args.json, table)


# ----------------------------------------------------------------------------- simulate
def _simulate(args) -> None:
    from spheroid.discretization import SpheroidParameters
    from spheroid.solver import simulate

    params = SpheroidParameters(mu=args.mu, chi=args.chi, sigma=args.sigma, kappa=args.kappa,
                                load=args.load, core_radius=args.core_radius)
    run = simulate(params, n=args.n, t_end=args.t_end, g0=args.g0, noise=args.noise,
                   seed=args.seed, method=args.method, rtol=args.rtol, atol=args.atol,
                   accuracy=args.accuracy, progress=not args.json)
    payload = run.as_dict()
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        axes = run.plot()
        axes[0].figure.savefig(args.plot, dpi=150)
        plt.close(axes[0].figure)
        payload["plot"] = args.plot

    def table(p):
        lines = [f"spheroid: mu={args.mu:g} chi={args.chi:g} sigma={args.sigma:g} "
                 f"kappa={args.kappa:g} p_ext={args.load:g}, n={p['n']}, {args.method}",
                 f"outcome: {p['outcome']} at t = {p['t_final']:.6g} ({p['reason']})",
                 f"volume ratio V/V0: {p['volume_ratio']:.10g}",
                 f"hoop stress at the edge: {p['hoop_stress_edge']:.6g}",
                 f"radial stress at the centre (innermost living cell): "
                 f"{p['radial_stress_centre']:.6g}",
                 f"unloaded hoop stress: edge {p['unloaded']['hoop_stress_edge']:.6g}, "
                 f"centre {p['unloaded']['hoop_stress_centre']:.6g}",
                 f"necrotic core, largest radius: {p['necrotic_core_max_radius']:.6g}",
                 f"resorbed core: {p['resorbed_cells']} cells, initial radius "
                 f"{p['resorbed_core_radius']:.4g}",
                 f"wall time: {p['seconds']:.3g} s"]
        if "plot" in p:
            lines.append(f"plot: {p['plot']}")
        return "\n".join(lines)

    _emit(payload, args.json, table)


# ----------------------------------------------------------------------------- boundary
def _boundary(args) -> None:
    from .boundary import BoundaryProblem, boundary_sweep
    from .cache import ResultCache

    from spheroid.presets import preset

    settings = preset(args.accuracy)
    args.n = settings.n if args.n is None else args.n
    args.tol = settings.boundary_tol if args.tol is None else args.tol
    from spheroid.outcome import OutcomeOptions

    problem = BoundaryProblem(chi=args.chi[0], sigma=args.sigma, kappa=args.kappa,
                              load=args.load, n=args.n, core_radius=args.core_radius,
                              rtol=settings.rtol, atol=settings.atol,
                              outcome=OutcomeOptions(steady_rate=settings.steady_rate))
    cache = ResultCache(args.cache_dir, enabled=not args.no_cache)
    if args.method == "continuation":
        from .continuation import continuation_rows

        rows = continuation_rows(problem, args.chi, cache=cache, jobs=args.jobs,
                                 progress=not args.json)
    else:
        sweep = boundary_sweep(problem, args.chi, tol=args.tol, cache=cache, jobs=args.jobs,
                               progress=not args.json, survival=args.survival)
        rows = sweep.rows()
        if args.plot:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt

            ax = sweep.plot()
            ax.figure.savefig(args.plot, dpi=150, bbox_inches="tight")
            plt.close(ax.figure)
    payload = {"sigma": args.sigma, "kappa": args.kappa, "load": args.load, "n": args.n,
               "tol": args.tol, "method": args.method, "rows": rows}

    def table(p):
        lines = [f"sigma*={p['sigma']:g} kappa={p['kappa']:g} p_ext={p['load']:g} n={p['n']} "
                 f"({p['method']}, tol {p['tol']:g})",
                 f"{'chi':>8} {'mu_collapse':>14} {'mu_unbounded':>14} {'runs':>6} {'seconds':>9}"]
        def cell(value):  # None: not determined (undecided, or not offered by the method)
            return "n/a" if value is None else _fmt(value)

        for r in p["rows"]:
            lines.append(f"{r['chi']:>8g} {cell(r['mu_collapse']):>14} "
                         f"{cell(r['mu_unbounded']):>14} {r['runs']:>6} {r['seconds']:>9.3g}")
            if "mu_survival" in r:
                lines.append(f"{'':>8} survival (half alive): {cell(r['mu_survival'])}")
            if r.get("status") and not isinstance(r["status"], list) and r["status"] != "fold":
                lines.append(f"{'':>8} {r['status']}: {r['message']}")
        return "\n".join(lines)

    _emit(payload, args.json, table)


# ----------------------------------------------------------------------------- figures
def _figures(args) -> None:
    from paper_figs.build import build, summary

    records = build(args.out, args.quality, args.only,
                    progress=None if args.json else _stderr_line)
    payload = {"out": str(args.out), "quality": args.quality,
               "figures": [{"name": r.name, "files": [str(f) for f in r.files],
                            "seconds": r.seconds} for r in records]}
    _emit(payload, args.json, lambda p: summary(records))


def _stderr_line(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


# ----------------------------------------------------------------------------- diagrams
def _diagrams(args) -> None:
    from .diagrams import draw_reduced_diagrams

    written = draw_reduced_diagrams(args.out, quiet=args.json)
    _emit({"files": [str(p) for p in written]}, args.json,
          lambda p: "\n".join(f"wrote {f}" for f in p["files"]))


# ----------------------------------------------------------------------------- bench
def _bench(args) -> None:
    from . import bench

    runners = {"reduced": bench.bench_reduced, "simulate": bench.bench_simulate,
               "boundary": bench.bench_boundary, "presets": bench.bench_presets,
               "continuation": bench.bench_continuation}
    result = runners[args.which]() if args.repeat is None else runners[args.which](
        repeat=args.repeat)

    def table(p):
        lines = []
        for key, value in p.items():
            if key == "rows":
                lines.append("rows:")
                lines += ["  " + ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                           for k, v in row.items()) for row in value]
            else:
                lines.append(f"{key}: {value}")
        return "\n".join(lines)

    _emit(result, args.json, table)


# ----------------------------------------------------------------------------- stability map
def _stability_map(args) -> None:
    from dataclasses import replace

    from spheroid.errors import ParameterError, SolverError

    from .cache import ResultCache
    from .stability_map import full_map, quick_map, stability_map

    cache = ResultCache(args.cache_dir, enabled=not args.no_cache)
    cells = full_map() if args.full else quick_map()
    if args.accuracy is not None:
        cells = [replace(cell, accuracy=args.accuracy) for cell in cells]
    result = stability_map(cells, jobs=args.jobs, cache=cache, progress=not args.json)
    payload = {"map": "full" if args.full else "quick", **result.as_dict()}
    if args.out:
        try:
            with open(args.out, "w", encoding="utf-8") as handle:
                handle.write(result.to_markdown())
        except OSError as exc:
            raise ParameterError(f"`out`: cannot write {args.out} ({exc})") from None
        payload["out"] = args.out
    _emit(payload, args.json, lambda p: result.to_markdown(cells=False)
          + (f"\nreport: {p['out']}" if "out" in p else ""))
    summary = payload["summary"]
    if summary["non_finite"] or summary["unexpected"]:  # printed above; the exit status says it
        raise SolverError(f"stability map: {len(summary['non_finite'])} cell(s) with non-finite "
                          f"numbers, {len(summary['unexpected'])} cell(s) missed their expected "
                          "outcome")


# ----------------------------------------------------------------------------- tradeoff
def _tradeoff(args) -> None:
    from spheroid.errors import ParameterError

    from . import tradeoff

    grid = "quick" if args.quick else "full"

    def write(path, text, flag):
        try:
            with open(path, "w", encoding="utf-8") as handle:
                handle.write(text)
        except OSError as exc:
            raise ParameterError(f"`{flag}`: cannot write {path} ({exc})") from None

    if args.from_json:  # re-render a saved payload (.json) or a checkpoint's rows (.jsonl)
        try:
            with open(args.from_json, encoding="utf-8") as handle:
                text = handle.read()
            if args.from_json.endswith(".jsonl"):
                rows = [json.loads(line) for line in text.splitlines() if line.strip()]
                payload = tradeoff.from_rows(rows, grid)
            else:
                payload = json.loads(text)
        except (OSError, ValueError, KeyError) as exc:
            raise ParameterError(f"`from_json`: cannot read {args.from_json} ({exc})") from None
    else:
        payload = tradeoff.tradeoff(grid, jobs=args.jobs, repeat=args.repeat,
                                    timeout=args.timeout, workloads=args.workloads,
                                    checkpoint=args.checkpoint,
                                    progress=None if args.json else _stderr_line)
    if args.out:
        write(args.out, tradeoff.to_markdown(payload), "out")
        payload["out"] = args.out
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        axes = tradeoff.plot(payload)
        axes[0].figure.savefig(args.plot, dpi=150)
        plt.close(axes[0].figure)
        payload["plot"] = args.plot
    if args.save:
        write(args.save, json.dumps(payload, allow_nan=False), "save")
    _emit(payload, args.json, tradeoff.to_markdown)


# ----------------------------------------------------------------------------- parser
def _add_reduced_flags(p, *, many_chi: bool) -> None:
    p.add_argument("--model", choices=("none", "bar", "sphere"), default="sphere",
                   help="reduced model (default: sphere)")
    p.add_argument("--kappa", type=float, default=None, help="bulk/shear modulus (default 1)")
    p.add_argument("--load", type=float, default=None,
                   help="F_ext for the bar, p_ext for the sphere; < 0 compresses (default 0)")
    if many_chi:
        p.add_argument("--chi", type=float, nargs="+", required=True, help="growth penalties")
    else:
        p.add_argument("--chi", type=float, required=True, help="growth penalty")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _add_accuracy(p: argparse.ArgumentParser, help_text: str) -> None:
    """``--accuracy``, its choices the presets of :mod:`spheroid.presets`."""
    p.add_argument("--accuracy", choices=tuple(PRESETS), default=None, help=help_text)


def _add_cache(p: argparse.ArgumentParser) -> None:
    """``--no-cache`` and ``--cache-dir`` of the commands that use the result cache."""
    p.add_argument("--no-cache", action="store_true", help="neither read nor write the cache")
    p.add_argument("--cache-dir", default=None, help="cache location (default $SIZECONTROL_CACHE "
                   "or ~/.cache/sizecontrol)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="sizecontrol", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("regions", help="analytic phase boundaries of a reduced model")
    _add_reduced_flags(p, many_chi=True)
    p.set_defaults(handler=_regions)

    p = sub.add_parser("fixed-points", help="fixed points, stability and final size")
    _add_reduced_flags(p, many_chi=False)
    p.add_argument("--mu", type=float, required=True, help="chemical potential mu*")
    p.set_defaults(handler=_fixed_points)

    p = sub.add_parser("simulate", help="simulate the growing spheroid (full model)")
    p.add_argument("--mu", type=float, default=2.0, help="chemical potential mu* (default 2)")
    p.add_argument("--chi", type=float, default=6.5, help="growth penalty (default 6.5)")
    p.add_argument("--sigma", type=float, default=0.15, help="deviatoric homeostatic stress "
                   "sigma* (default 0.15)")
    p.add_argument("--kappa", type=float, default=1.0, help="bulk/shear modulus (default 1)")
    p.add_argument("--load", type=float, default=-1.0, help="external pressure p_ext, < 0 "
                   "compresses (default -1)")
    p.add_argument("--n", type=int, default=None, help="grid cells (>= 8; default from "
                   "--accuracy: 25 / 50 / 200)")
    _add_accuracy(p, "preset of grid and tolerances (default: default)")
    p.add_argument("--t-end", type=float, default=500.0, help="end time (default 500; the run "
                   "stops earlier at a decided outcome)")
    p.add_argument("--g0", type=float, default=1.0, help="initial |G| (default 1)")
    p.add_argument("--noise", type=float, default=0.0, help="amplitude of smooth initial noise "
                   "in log gamma (default 0)")
    p.add_argument("--seed", type=int, default=None, help="seed of the noise (required with "
                   "--noise)")
    p.add_argument("--method", default="BDF-DAE",
                   choices=("BDF-DAE", "BDF", "Radau", "LSODA", "RK45", "DOP853", "RK23"),
                   help="integrator (default BDF-DAE: growth and equilibrium solved together)")
    p.add_argument("--rtol", type=float, default=None, help="relative tolerance (default from "
                   "--accuracy)")
    p.add_argument("--atol", type=float, default=None, help="absolute tolerance (default from "
                   "--accuracy)")
    p.add_argument("--core-radius", type=float, default=0.0, help="regularisation: switch sigma* "
                   "off inside this initial radius (default 0, the paper's model)")
    p.add_argument("--plot", default=None, help="also draw the four panels into this PNG file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=_simulate)

    p = sub.add_parser("boundary", help="phase boundaries of the spheroid (bisection on outcomes)")
    p.add_argument("--sigma", type=float, required=True, help="deviatoric homeostatic stress")
    p.add_argument("--chi", type=float, nargs="+", required=True, help="growth penalties")
    p.add_argument("--kappa", type=float, default=1.0, help="bulk/shear modulus (default 1)")
    p.add_argument("--load", type=float, default=-1.0, help="external pressure p_ext (default -1)")
    p.add_argument("--n", type=int, default=None, help="grid cells (default from --accuracy)")
    p.add_argument("--tol", type=float, default=None, help="bracket width in mu* (default from "
                   "--accuracy: 1e-2 / 1e-3 / 1e-4)")
    _add_accuracy(p, "preset of grid, tolerances and bracket width (default: default)")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--method", choices=("bisection", "continuation"), default="bisection",
                   help="bisection on long-time outcomes (default), or steady-state continuation")
    p.add_argument("--survival", action="store_true", help="also the survival boundary (at least "
                   "half of the body alive; grid-robust for sigma* != 0)")
    p.add_argument("--core-radius", type=float, default=0.0, help="regularisation of the centre")
    _add_cache(p)
    p.add_argument("--plot", default=None, help="also draw the region diagram into this PNG")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=_boundary)

    p = sub.add_parser("figures", help="reproduce the paper's figures (PNG and PDF) and Table 1")
    p.add_argument("--out", default="figures", help="output folder (default: figures)")
    p.add_argument("--quality", choices=("draft", "paper"), default="draft",
                   help="draft (default; about 70 s from an empty cache) or paper (finer grids and "
                   "tolerances; about 15 min); a repeated build reads the cache")
    p.add_argument("--only", nargs="+", default=None, metavar="NAME",
                   help="build only these figures (fig1 ... fig9, table1)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=_figures)

    p = sub.add_parser("diagrams", help="draw the analytic diagrams of the three reduced models")
    p.add_argument("--out", default="figures", help="output folder (default: figures)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=_diagrams)

    p = sub.add_parser("bench", help="benchmarks (medians of repeated runs)")
    p.add_argument("which", choices=("reduced", "simulate", "boundary", "presets",
                                     "continuation"),
                   help="what to benchmark (boundary: the full Fig. 7B sweep, about 15 min; "
                   "presets: about 2 min; continuation: about 30 s)")
    p.add_argument("--repeat", type=int, default=None, help="repetitions (default: 7 reduced, 3 simulate "
                   "and presets, 1 boundary and continuation)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=_bench)

    p = sub.add_parser("stability-map", help="run the spheroid at the extremes of the parameters "
                       "and check that every run ends classified and finite")
    p.add_argument("--full", action="store_true", help="the full map (N up to 400, more cells; "
                   "long) instead of the quick one")
    p.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    _add_accuracy(p, "tolerance preset of every cell (rtol, atol, steady-state threshold; "
                  "each cell keeps its own N)")
    _add_cache(p)
    p.add_argument("--out", default=None, help="also write the Markdown report to this file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=_stability_map)

    p = sub.add_parser("tradeoff", help="accuracy against cost: grid size, tolerance and "
                       "integrator on four workloads (table, Pareto front)")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="the small grid (about 2-3 min with "
                      "2 jobs on 2 cores)")
    size.add_argument("--full", action="store_true", help="the full grid, the default (N "
                      "12-400, rtol 1e-3-1e-10, every integrator: several hours; use "
                      "--checkpoint)")
    p.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                   help="worker processes (default: 2, or 1 on one CPU)")
    p.add_argument("--repeat", type=int, default=None, help="timed runs of a cheap setting "
                   "(default: 3 quick, 5 full; fewer for expensive settings)")
    p.add_argument("--timeout", type=float, default=None, help="time limit per setting in "
                   "seconds (default: per workload, see analysis.tradeoff.GRIDS)")
    p.add_argument("--workloads", nargs="+", default=None,
                   choices=("fig6", "fig6-core", "boundary", "continuation",
                            "continuation-sigma"), help="only these workloads")
    p.add_argument("--checkpoint", default=None, help="JSON-lines file: finished settings are "
                   "appended, and reused when the command is run again")
    p.add_argument("--from-json", default=None, help="render a saved payload (.json, from "
                   "--save or --json) or a checkpoint (.jsonl) instead of running")
    p.add_argument("--out", default=None, help="write the Markdown table to this file")
    p.add_argument("--plot", default=None, help="draw error against time with the Pareto "
                   "front into this PNG")
    p.add_argument("--save", default=None, help="also write the JSON payload to this file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=_tradeoff)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``sizecontrol`` console script; returns the exit status."""
    from spheroid.errors import ParameterError, SizeControlError

    debug = bool(os.environ.get("SIZECONTROL_DEBUG"))
    try:
        args = build_parser().parse_args(argv)
        args.handler(args)
    except CommandLineError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ParameterError as exc:
        if debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SizeControlError as exc:
        if debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of stdout went away (``| head``): not an error of ours; silence the flush
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except Exception as exc:  # a bug: still one line, with the type, unless debugging
        if debug:
            raise
        print(f"error: internal error ({type(exc).__name__}: {exc}); "
              "rerun with SIZECONTROL_DEBUG=1 for a traceback", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
