"""``bench`` and ``tradeoff``: studies of the software itself (:mod:`analysis.studies`)."""

from __future__ import annotations

import json
import os

from ._common import (FIGURE_EXTENSIONS, add_json, count, emit, output_file, positive, save_figure,
                      stderr_line)

__all__ = ["register"]

#: the benchmarks of ``sizecontrol bench``, by name: the function of :mod:`analysis.studies.bench`
BENCHMARKS = ("reduced", "simulate", "boundary", "presets", "continuation")


def _bench(args) -> None:
    from analysis.studies import bench

    runner = getattr(bench, f"bench_{args.which}")
    result = runner() if args.repeat is None else runner(repeat=args.repeat)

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

    emit(result, args.json, table)


def _write(path, text, flag):
    from symbolic.errors import ParameterError

    try:
        with open(path, "w", encoding="utf-8") as handle:
            handle.write(text)
    except OSError as exc:
        raise ParameterError(f"`{flag}`: cannot write {path} ({exc})") from None


#: the fields of a row of a trade-off checkpoint, and of a saved payload, that are read back
_ROW_FIELDS = ("workload", "side", "n", "method", "rtol", "status")
_PAYLOAD_FIELDS = ("grid", "rows", "references", "fronts", "notes", "presets", "timing", "memory")


def _no_constants(name):
    raise ValueError(f"{name} is not a number of strict JSON")


def _read_rows(path: str, flag: str) -> list[dict]:
    """The rows of a JSON-lines checkpoint, each checked to be an object with the fields of a
    row (no NaN or infinity); a missing file has none."""
    from symbolic.errors import ParameterError

    if not os.path.exists(path):
        return []
    rows = []
    try:
        with open(path, encoding="utf-8") as handle:
            for number, line in enumerate(handle, 1):
                if not line.strip():
                    continue
                row = json.loads(line, parse_constant=_no_constants)
                missing = ([f for f in _ROW_FIELDS if f not in row] if isinstance(row, dict)
                           else ["an object"])
                if missing:
                    raise ValueError(f"line {number} is not a trade-off row (needs "
                                     f"{', '.join(missing)})")
                rows.append(row)
    except (OSError, ValueError) as exc:  # UnicodeDecodeError and JSONDecodeError included
        raise ParameterError(f"`{flag}`: cannot read {path} ({exc})") from None
    return rows


def _read_payload(path: str, grid: str) -> dict:
    """A saved payload (.json) or a checkpoint's rows (.jsonl), checked before rendering."""
    from analysis.studies import tradeoff
    from symbolic.errors import ParameterError

    if path.endswith(".jsonl"):
        rows = _read_rows(path, "from_json")
        if not os.path.exists(path):
            raise ParameterError(f"`from_json`: {path} does not exist")
        try:
            return tradeoff.from_rows(rows, grid)
        except (KeyError, TypeError, ValueError) as exc:
            raise ParameterError(f"`from_json`: {path} holds rows that are not trade-off rows "
                                 f"({type(exc).__name__}: {exc})") from None
    try:
        with open(path, encoding="utf-8") as handle:
            payload = json.loads(handle.read(), parse_constant=_no_constants)
    except (OSError, ValueError) as exc:
        raise ParameterError(f"`from_json`: cannot read {path} ({exc})") from None
    missing = ([f for f in _PAYLOAD_FIELDS if f not in payload] if isinstance(payload, dict)
               else ["a JSON object"])
    if missing:
        raise ParameterError(f"`from_json`: {path} is not a trade-off payload (needs "
                             f"{', '.join(missing)})")
    try:
        tradeoff.to_markdown(payload)  # the fields inside must render, too
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as exc:
        raise ParameterError(f"`from_json`: {path} is not a trade-off payload "
                             f"({type(exc).__name__}: {exc})") from None
    return payload


def _tradeoff(args) -> None:
    from analysis.studies import tradeoff

    grid = "quick" if args.quick else "full"
    if args.checkpoint:
        _read_rows(args.checkpoint, "checkpoint")  # a garbage checkpoint is refused before work
    if args.from_json:  # re-render a saved payload (.json) or a checkpoint's rows (.jsonl)
        payload = _read_payload(args.from_json, grid)
    else:
        payload = tradeoff.tradeoff(grid, jobs=args.jobs, repeat=args.repeat,
                                    timeout=args.timeout, workloads=args.workloads,
                                    checkpoint=args.checkpoint,
                                    progress=None if args.json else stderr_line)
    if args.out:
        _write(args.out, tradeoff.to_markdown(payload), "out")
        payload["out"] = args.out
    if args.plot:
        save_figure(tradeoff.plot(payload)[0].figure, args.plot)
        payload["plot"] = args.plot
    if args.save:
        _write(args.save, json.dumps(payload, allow_nan=False), "save")
    emit(payload, args.json, tradeoff.to_markdown)


def register(sub) -> None:
    """Add ``bench`` and ``tradeoff`` to the ``sizecontrol`` subparsers ``sub``."""
    from analysis.studies.tradeoff import WORKLOADS

    p = sub.add_parser("bench", help="benchmarks (medians of repeated runs)")
    p.add_argument("which", choices=BENCHMARKS,
                   help="what to benchmark (boundary: the full Fig. 7B sweep, the longest; "
                   "presets and continuation: minutes)")
    p.add_argument("--repeat", type=count(1), default=None, help="repetitions (default: 7 reduced, 3 "
                   "simulate and presets, 1 boundary and continuation)")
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
