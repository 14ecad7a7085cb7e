"""``bench`` and ``tradeoff``: studies of the software itself (:mod:`analysis.studies`)."""

from __future__ import annotations

import json
import os

from ._common import (
    FIGURE_EXTENSIONS,
    add_json,
    count,
    emit,
    output_file,
    positive,
    save_figure,
    stderr_line,
)

__all__ = ["register"]

#: the benchmarks of ``sizecontrol bench``, by name: the function of :mod:`analysis.studies.bench`
BENCHMARKS = ("reduced", "simulate", "boundary", "presets", "continuation", "fold", "speed",
              "end-to-end")


def _bench(args) -> None:
    from analysis.studies import bench
    from symbolic.errors import ParameterError

    runner = getattr(bench, f"bench_{args.which.replace('-', '_')}")
    kwargs = {} if args.repeat is None else {"repeat": args.repeat}
    speed = {"baseline": args.baseline, "out": args.out, "ida": args.ida or None}
    if args.which == "speed":
        kwargs.update({k: v for k, v in speed.items() if v is not None})
    elif args.which == "presets":
        if args.baseline is not None or args.ida or args.paper:
            raise ParameterError("`bench presets` takes only --repeat and --out")
        if args.out is not None:
            kwargs["out"] = args.out
    elif args.which == "end-to-end":
        if args.ida:
            raise ParameterError("`ida` applies to `bench speed` only")
        if args.baseline is None:
            raise ParameterError("`baseline`: `bench end-to-end` needs a checkout to compare with")
        kwargs.update({k: v for k, v in speed.items() if v is not None and k != "ida"})
        kwargs["paper"] = args.paper
    else:
        if args.paper:
            raise ParameterError("`paper` applies to `bench end-to-end` only")
        given = [f"--{k}" for k, v in speed.items() if v is not None]
        if given:
            raise ParameterError(f"`{given[0][2:]}` applies to `bench speed` only")
    result = runner(**kwargs)

    def table(p):
        if p.get("benchmark") in ("speed", "end-to-end", "presets", "fold"):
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
    from symbolic.errors import OutputError
    from symbolic.files import write_text

    try:
        write_text(path, text)  # atomically: a failed write keeps the previous file
    except OutputError as exc:
        raise OutputError(f"`{flag}`: {exc}") from None


def _no_constants(name):
    raise ValueError(f"{name} is not a number of strict JSON")


#: what a file that is not the expected JSON raises while it is read back
_NOT_OURS = (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError,
             RecursionError)


def _check_checkpoint(path: str) -> None:
    """Refuse, before any work, a checkpoint whose lines are not rows of the trade-off."""
    from analysis.studies.tradeoff.records import Measurement
    from symbolic.errors import ParameterError
    from symbolic.files import read_regular

    if not os.path.exists(path):
        return
    try:
        # a regular file only (a FIFO would block); decoding errors are ValueErrors
        for number, line in enumerate(read_regular(path).decode("utf-8").splitlines(), 1):
            if line.strip():
                try:
                    Measurement.from_dict(json.loads(line, parse_constant=_no_constants))
                except _NOT_OURS as exc:
                    raise ValueError(f"line {number}: {type(exc).__name__}: {exc}") from None
    except _NOT_OURS as exc:
        raise ParameterError(f"`checkpoint`: {path} is not a trade-off checkpoint ({exc})") \
            from None


def _read_payload(path: str, grid: str):
    """A saved payload (.json) or a checkpoint's rows (.jsonl), checked before rendering."""
    from analysis.studies import tradeoff
    from symbolic.errors import ParameterError
    from symbolic.files import read_regular

    try:
        text = read_regular(path).decode("utf-8")
        if path.endswith(".jsonl"):
            rows = [json.loads(line, parse_constant=_no_constants)
                    for line in text.splitlines() if line.strip()]
            payload = tradeoff.from_rows(rows, grid)
        else:
            data = json.loads(text, parse_constant=_no_constants)
            if not isinstance(data, dict):
                raise TypeError(f"a JSON object is needed, not {type(data).__name__}")
            payload = tradeoff.Payload.from_dict(data)
        tradeoff.to_markdown(payload)  # the fields inside must render, too
    except _NOT_OURS as exc:
        raise ParameterError(f"`from_json`: cannot read a trade-off payload from {path} "
                             f"({type(exc).__name__}: {exc})") from None
    return payload


def _tradeoff(args) -> None:
    from analysis.studies import tradeoff

    grid = "quick" if args.quick else "full"
    if args.checkpoint:
        _check_checkpoint(args.checkpoint)  # a garbage checkpoint is refused before work
    if args.from_json:  # re-render a saved payload (.json) or a checkpoint's rows (.jsonl)
        payload = _read_payload(args.from_json, grid)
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
        from spheroid.results.provenance import provenance

        data.setdefault("provenance", provenance(None))  # the version that measured it
        _write(args.save, json.dumps(data, allow_nan=False), "save")
    emit(data, args.json, lambda _: tradeoff.to_markdown(payload))


def register(sub) -> None:
    """Add ``bench`` and ``tradeoff`` to the ``sizecontrol`` subparsers ``sub``."""
    from analysis.studies import WORKLOADS

    p = sub.add_parser("bench", help="benchmarks (medians of repeated runs)")
    p.add_argument("which", choices=BENCHMARKS,
                   help="what to benchmark (boundary: the full Fig. 7B sweep, the longest; "
                   "presets and continuation: minutes; fold: the well-posed model's collapse "
                   "line by fold continuation against the secant, a minute; speed: "
                   "before/after the compiled kernels, minutes; end-to-end: the Fig. 7B sweep and the figure builds "
                   "against --baseline)")
    p.add_argument("--repeat", type=count(1), default=None, help="repetitions (default: 7 reduced, 3 "
                   "simulate, presets and speed, 1 boundary and continuation)")
    p.add_argument("--baseline", default=None, help="speed, end-to-end: also time this checkout "
                   "of an earlier commit (a directory)")
    p.add_argument("--out", type=output_file(".md"), default=None,
                   help="speed, end-to-end: write the generated document (docs/speed.md, "
                   "docs/speed_end_to_end.md) here")
    p.add_argument("--paper", action="store_true", help="end-to-end: also the paper-quality "
                   "figure builds (long)")
    p.add_argument("--ida", action="store_true", help="speed: include method IDA")
    add_json(p)
    p.set_defaults(handler=_bench)

    p = sub.add_parser("tradeoff", help="accuracy against cost: grid size, tolerance and "
                       "integrator on the workloads (table, Pareto front)")
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="the small grid (minutes with 2 jobs)")
    size.add_argument("--full", action="store_true", help="the full grid, the default (N "
                      "12-400, rtol 1e-3-1e-10, every integrator: hours; use --checkpoint)")
    p.add_argument("--jobs", type=count(1), default=min(2, os.cpu_count() or 1),
                   help="worker processes (default: 2, or 1 on one CPU)")
    p.add_argument("--repeat", type=count(1), default=None, help="timed runs of a cheap setting "
                   "(default: 3 quick, 5 full; fewer for expensive settings)")
    p.add_argument("--timeout", type=positive, default=None, help="time limit per setting in "
                   "seconds (default: per workload, see analysis.studies.tradeoff.GRIDS)")
    p.add_argument("--workloads", nargs="+", default=None, choices=WORKLOADS,
                   help="only these workloads")
    p.add_argument("--checkpoint", type=output_file(".jsonl"), default=None,
                   help="JSON-lines file (.jsonl): finished settings are "
                   "appended, and reused when the command is run again")
    p.add_argument("--from-json", default=None, help="render a saved payload (.json, from "
                   "--save or --json) or a checkpoint (.jsonl) instead of running")
    p.add_argument("--out", type=output_file(".md", ".markdown", ".txt"), default=None,
                   help="write the Markdown table to this file (.md)")
    p.add_argument("--plot", type=output_file(*FIGURE_EXTENSIONS), default=None,
                   help="draw error against time with the Pareto front into this file (PNG, ...)")
    p.add_argument("--save", type=output_file(".json"), default=None,
                   help="also write the JSON payload to this file (.json)")
    add_json(p)
    p.set_defaults(handler=_tradeoff)
