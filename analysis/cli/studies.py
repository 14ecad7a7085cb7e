"""``bench`` and ``tradeoff``: studies of the software itself (:mod:`analysis.studies`)."""

from __future__ import annotations

import json
import os

from ._common import add_json, emit, save_figure, stderr_line

__all__ = ["register"]

#: the benchmarks of ``sizecontrol bench``, by name: the function of :mod:`analysis.studies.bench`
BENCHMARKS = ("reduced", "simulate", "boundary", "presets", "continuation", "speed")


def _bench(args) -> None:
    from analysis.studies import bench

    from symbolic.errors import ParameterError

    runner = getattr(bench, f"bench_{args.which}")
    kwargs = {} if args.repeat is None else {"repeat": args.repeat}
    speed = {"baseline": args.baseline, "out": args.out, "ida": args.ida or None}
    if args.which == "speed":
        kwargs.update({k: v for k, v in speed.items() if v is not None})
    else:
        given = [f"--{k}" for k, v in speed.items() if v is not None]
        if given:
            raise ParameterError(f"`{given[0][2:]}` applies to `bench speed` only")
    result = runner(**kwargs)

    def table(p):
        if p.get("benchmark") == "speed":
            return p["markdown"]
        lines = []
        for key, value in p.items():
            if key == "rows":
                lines.append("rows:")
                lines += ["  " + ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                           for k, v in row.items()) for row in value]
            else:
                lines.append(f"{key}: {value}")
        return "\n".join(lines)

    emit(result, args.json, table)


def _write(path, text, flag):
    from symbolic.errors import ParameterError

    try:
        with open(path, "w", encoding="utf-8") as handle:
            handle.write(text)
    except OSError as exc:
        raise ParameterError(f"`{flag}`: cannot write {path} ({exc})") from None


def _tradeoff(args) -> None:
    from analysis.studies import tradeoff
    from symbolic.errors import ParameterError

    grid = "quick" if args.quick else "full"
    if args.from_json:  # re-render a saved payload (.json) or a checkpoint's rows (.jsonl)
        try:
            with open(args.from_json, encoding="utf-8") as handle:
                text = handle.read()
            if args.from_json.endswith(".jsonl"):
                rows = [json.loads(line) for line in text.splitlines() if line.strip()]
                payload = tradeoff.from_rows(rows, grid)
            else:
                payload = tradeoff.Payload.from_dict(json.loads(text))
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ParameterError(f"`from_json`: cannot read {args.from_json} ({exc})") from None
    else:
        payload = tradeoff.tradeoff(grid, jobs=args.jobs, repeat=args.repeat,
                                    timeout=args.timeout, workloads=args.workloads,
                                    checkpoint=args.checkpoint,
                                    progress=None if args.json else stderr_line)
    data = payload.to_dict()  # the JSON form, with the files written
    if args.out:
        _write(args.out, tradeoff.to_markdown(payload), "out")
        data["out"] = args.out
    if args.plot:
        save_figure(tradeoff.plot(payload)[0].figure, args.plot)
        data["plot"] = args.plot
    if args.save:
        _write(args.save, json.dumps(data, allow_nan=False), "save")
    emit(data, args.json, lambda _: tradeoff.to_markdown(payload))


def register(sub) -> None:
    """Add ``bench`` and ``tradeoff`` to the ``sizecontrol`` subparsers ``sub``."""
    from analysis.studies.tradeoff import WORKLOADS

    p = sub.add_parser("bench", help="benchmarks (medians of repeated runs)")
    p.add_argument("which", choices=BENCHMARKS,
                   help="what to benchmark (boundary: the full Fig. 7B sweep, the longest; "
                   "presets and continuation: minutes; speed: before/after the compiled "
                   "kernels, minutes)")
    p.add_argument("--repeat", type=int, default=None, help="repetitions (default: 7 reduced, 3 "
                   "simulate, presets and speed, 1 boundary and continuation)")
    p.add_argument("--baseline", default=None, help="speed: also time this checkout of an "
                   "earlier commit (a directory)")
    p.add_argument("--out", default=None, help="speed: write the generated docs/speed.md here")
    p.add_argument("--ida", action="store_true", help="speed: include method IDA")
    add_json(p)
    p.set_defaults(handler=_bench)

    p = sub.add_parser("tradeoff", help="accuracy against cost: grid size, tolerance and "
                       "integrator on the workloads (table, Pareto front)")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="the small grid (minutes with 2 jobs)")
    size.add_argument("--full", action="store_true", help="the full grid, the default (N "
                      "12-400, rtol 1e-3-1e-10, every integrator: hours; use --checkpoint)")
    p.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                   help="worker processes (default: 2, or 1 on one CPU)")
    p.add_argument("--repeat", type=int, default=None, help="timed runs of a cheap setting "
                   "(default: 3 quick, 5 full; fewer for expensive settings)")
    p.add_argument("--timeout", type=float, default=None, help="time limit per setting in "
                   "seconds (default: per workload, see analysis.studies.tradeoff.GRIDS)")
    p.add_argument("--workloads", nargs="+", default=None, choices=WORKLOADS,
                   help="only these workloads")
    p.add_argument("--checkpoint", default=None, help="JSON-lines file: finished settings are "
                   "appended, and reused when the command is run again")
    p.add_argument("--from-json", default=None, help="render a saved payload (.json, from "
                   "--save or --json) or a checkpoint (.jsonl) instead of running")
    p.add_argument("--out", default=None, help="write the Markdown table to this file")
    p.add_argument("--plot", default=None, help="draw error against time with the Pareto "
                   "front into this PNG")
    p.add_argument("--save", default=None, help="also write the JSON payload to this file")
    add_json(p)
    p.set_defaults(handler=_tradeoff)
