"""Build the paper's figures: ``compute(quality)`` then ``plot(data, out / name)`` for each.

:data:`FIGURES` lists the figure modules in the paper's order; adding a figure is one line
(its name in :data:`FIGURE_NAMES`). Every module has ``compute(quality) -> data`` and
``plot(data, path_stem) -> list[Path]``, and may declare

* ``OUTPUTS``: the suffixes of the files ``plot`` writes (default :data:`DEFAULT_OUTPUTS`,
  ``(".png", ".pdf")``; Table 1 writes ``(".md",)``). :func:`build` checks that ``plot``
  returned exactly ``out/name + suffix`` for each and that they exist;
* ``REQUIRES``: names of figures whose data ``compute`` accepts as keyword arguments of the same
  names (Table 1 reuses the Fig. 6 and Fig. 8 runs). When such a figure was built earlier in the
  same :func:`build` its data are passed; otherwise ``compute`` computes them itself.

Examples
--------
>>> records = build("figures", only=["fig2"], progress=None)   # doctest: +SKIP
>>> print(summary(records))                                    # doctest: +SKIP
"""

from __future__ import annotations

import importlib
import inspect
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from symbolic.errors import check_instance, check_int

from ._common import ParameterError, check_quality

__all__ = ["DEFAULT_OUTPUTS", "FIGURES", "FIGURE_NAMES", "BuildRecord", "build", "outputs",
           "print_to_stderr", "summary"]

#: the figures in the paper's order; each name is a module of this package. Adding a figure is
#: adding its name here.
FIGURE_NAMES = (
    "fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "table1", "fig9",
)

#: suffixes of the files a figure module writes unless it declares ``OUTPUTS``
DEFAULT_OUTPUTS = (".png", ".pdf")

#: figure name -> module with ``compute`` and ``plot``, in the paper's order
FIGURES: dict[str, ModuleType] = {
    name: importlib.import_module(f"{__package__}.{name}") for name in FIGURE_NAMES
}


@dataclass(frozen=True)
class BuildRecord:
    """One built figure: its name, the files written and the wall time of compute + plot."""

    name: str
    files: tuple[Path, ...]
    seconds: float


def outputs(name: str, out: str | Path) -> tuple[Path, ...]:
    """The files figure ``name`` writes into ``out`` (its ``OUTPUTS``, default png and pdf)."""
    module = FIGURES[name]
    return tuple(Path(out) / f"{name}{suffix}"
                 for suffix in getattr(module, "OUTPUTS", DEFAULT_OUTPUTS))


def print_to_stderr(line: str) -> None:
    """The default progress sink: one line on stderr, flushed."""
    print(line, file=sys.stderr, flush=True)


def _selection(only) -> list[str]:
    if only is None:
        return list(FIGURES)
    names = [only] if isinstance(only, str) else list(only)
    unknown = [name for name in names if name not in FIGURES]
    if unknown or not names:
        what = f"unknown figure(s) {', '.join(map(repr, unknown))}" if unknown else "no figure"
        raise ParameterError(f"`only` names {what}; valid names: {', '.join(FIGURES)}")
    return [name for name in FIGURES if name in names]  # the paper's order, once each


def build(out: str | Path = "figures", quality: str = "draft",
          only: Sequence[str] | None = None, *,
          progress: Callable[[str], None] | None = print_to_stderr,
          jobs: int | None = None, cache=None) -> list[BuildRecord]:
    """Compute and draw the selected figures into ``out`` (created if needed).

    Parameters
    ----------
    out : output directory; figure ``name`` goes to ``out/name.png`` and ``out/name.pdf`` (or the
        suffixes the module declares in ``OUTPUTS``, see :func:`outputs`).
    quality : ``"draft"`` or ``"paper"`` (finer sampling), passed to every ``compute``.
    only : names from :data:`FIGURES` to build (default: all), built in the paper's order.
    progress : called with one line per figure (``[2/6] fig2 ... 0.4 s -> a.png, a.pdf``);
        ``None`` for silence.
    jobs : worker processes of the figures that run sweeps (passed to every ``compute`` that
        takes ``jobs``; default: each figure's own setting).
    cache : an :class:`analysis.runtime.cache.ResultCache` for the figures that keep results
        (passed to every ``compute`` that takes ``cache``; default: each figure's default, the
        cache at :func:`analysis.runtime.cache.default_cache_dir`).

    Returns
    -------
    list of :class:`BuildRecord`, one per figure built.

    Raises
    ------
    ParameterError
        for an unknown ``quality`` or a name in ``only`` that is not a figure (the message
        lists the valid names), before anything is computed.
    RuntimeError
        if a module's ``plot`` returns other files than it declares, or does not write them.
    """
    check_quality(quality)
    names = _selection(only)
    if jobs is not None:
        jobs = check_int("jobs", jobs, lower=1)
    if cache is not None:
        from analysis.runtime.cache import ResultCache

        check_instance("cache", cache, ResultCache)
    options = {key: value for key, value in (("jobs", jobs), ("cache", cache))
               if value is not None}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    records = []
    computed = {}  # data of the figures built so far, for the modules that reuse them
    for k, name in enumerate(names, start=1):
        module = FIGURES[name]
        start = time.perf_counter()
        reuse = {dep: computed[dep] for dep in getattr(module, "REQUIRES", ()) if dep in computed}
        accepted = inspect.signature(module.compute).parameters
        data = module.compute(quality, **reuse,
                              **{k: v for k, v in options.items() if k in accepted})
        computed[name] = data
        files = tuple(Path(f) for f in module.plot(data, out / name))
        expected = outputs(name, out)
        if files != expected or not all(f.is_file() for f in files):
            raise RuntimeError(f"figure {name!r} wrote {', '.join(map(str, files)) or 'nothing'}; "
                               f"it declares {', '.join(map(str, expected))}")
        seconds = time.perf_counter() - start
        records.append(BuildRecord(name, files, seconds))
        if progress is not None:
            progress(f"[{k}/{len(names)}] {name} ... {seconds:.1f} s -> "
                     + ", ".join(str(f) for f in files))
    return records


def summary(records: Sequence[BuildRecord]) -> str:
    """A few lines: where each figure's files went and the total time."""
    if not records:
        return "no figures built"
    width = max(len(r.name) for r in records)
    lines = [f"{r.name:<{width}}  {r.seconds:6.2f} s  " + ", ".join(str(f) for f in r.files)
             for r in records]
    total = sum(r.seconds for r in records)
    lines.append(f"{len(records)} figure(s), {sum(len(r.files) for r in records)} files, "
                 f"{total:.2f} s in total")
    return "\n".join(lines)
