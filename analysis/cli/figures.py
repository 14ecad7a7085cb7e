"""``figures``: every figure of the paper and Table 1 (:mod:`paper_figs`).

The one place where the command line reaches up to :mod:`paper_figs`: the command line is the
package's top and may import every layer (``tests/test_imports.py`` spells this out).
"""

from __future__ import annotations

from ._common import add_cache, add_json, count, emit, output_folder, stderr_line

__all__ = ["register"]


def _figures(args) -> None:
    from analysis.runtime.cache import ResultCache
    from paper_figs.build import build, summary

    cache = ResultCache(args.cache_dir, enabled=not args.no_cache)
    records = build(args.out, args.quality, args.only,
                    progress=None if args.json else stderr_line, jobs=args.jobs, cache=cache)
    payload = {"out": str(args.out), "quality": args.quality,
               "figures": [{"name": r.name, "files": [str(f) for f in r.files],
                            "seconds": r.seconds} for r in records]}
    emit(payload, args.json, lambda p: summary(records))


def register(sub) -> None:
    """Add ``figures`` to the ``sizecontrol`` subparsers ``sub``."""
    from paper_figs import QUALITIES

    p = sub.add_parser("figures", help="reproduce the paper's figures (PNG and PDF) and Table 1")
    p.add_argument("--out", type=output_folder, default="figures",
                   help="output folder (default: figures)")
    p.add_argument("--quality", choices=QUALITIES, default=QUALITIES[0],
                   help=f"{QUALITIES[0]} (default; coarse grids) or "
                   f"{QUALITIES[1]} (finer grids and tolerances; build times in docs/figures.md); "
                   "a repeated build reads the cache")
    p.add_argument("--only", nargs="+", default=None, metavar="NAME",
                   help="build only these figures (fig1 ... fig9, table1)")
    p.add_argument("--jobs", type=count(1), default=None,
                   help="worker processes of the boundary sweeps of fig7 (default: its "
                   "setting, 2)")
    add_cache(p)
    add_json(p)
    p.set_defaults(handler=_figures)
