"""Stability map at the extremes of the parameters: does every run end classified, finite, in time?

A *map* is a list of :class:`~analysis.phase.stability_cells.MapCell` (parameters, grid size ``n``
and end time ``t_end``; the cells and the two maps are defined in
:mod:`analysis.phase.stability_cells`, whose names this module re-exports). Each cell is run once
by :func:`run_cell`, which returns plain data: the outcome of :func:`spheroid.solver.simulate`
(``collapse``, ``size_control``, ``unbounded`` or ``undecided``), whether it was decided, why the
run ended, the final time, wall seconds, steps, volume ratio, resorbed fraction and region, and
whether every reported number (and every recorded state) is finite. A failure that the project
raises on purpose (a :class:`~symbolic.errors.SizeControlError`, such as a load without elastic
equilibrium or a :class:`~symbolic.errors.SolverError` out of :func:`simulate`) is reported as a
cell with outcome ``"error"`` and the error's message; any other exception is a bug and
propagates. A non-finite number is a failure: it is recorded as None, its name listed in
``nonfinite`` and the cell marked ``finite: False``.

Cache
-----
Results are stored in a :class:`analysis.runtime.cache.ResultCache` under the kind ``"stability-cell"``,
keyed by the physical parameters, ``n``, ``t_end``, ``max_steps`` and
:func:`analysis.runtime.fingerprint.code_fingerprint` of this module (so a changed solver never
returns stale cells). The descriptive fields of a cell (``group``, ``label``, ``expect``) are not
part of the key.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass, fields

import numpy as np

from analysis.phase.stability_cells import (
    BASE,
    BASE_N,
    CACHE_KIND,
    FAR,
    KAPPA_NO_TENSION_LIMIT,
    NEAR,
    POSITIONS,
    STATUSES,
    STEP_BUDGET,
    STEPS_PER_CELL,
    TENSION,
    MapCell,
    analytic_boundaries,
    full_map,
    make_cell,
    place_mu,
    quick_map,
    step_budget,
    tension_limit,
    wellposed_n,
)
from analysis.runtime.cache import ResultCache
from analysis.runtime.parallel import parallel_map, resolve_workers
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic.errors import ParameterError, SizeControlError

__all__ = [
    "BASE",
    "BASE_N",
    "CACHE_KIND",
    "FAR",
    "KAPPA_NO_TENSION_LIMIT",
    "NEAR",
    "POSITIONS",
    "STATUSES",
    "STEPS_PER_CELL",
    "STEP_BUDGET",
    "TENSION",
    "UNDECIDED_REASONS",
    "MapCell",
    "StabilityMap",
    "analytic_boundaries",
    "full_map",
    "make_cell",
    "place_mu",
    "quick_map",
    "reason_kind",
    "run_cell",
    "stability_map",
    "step_budget",
    "tension_limit",
    "wellposed_n",
]

#: the documented reasons for a run to end undecided (:func:`spheroid.solver.simulate`): it
#: reached its end time, its step limit, or the observation time of a finite-horizon run, or
#: under tension its equilibrium left the physical branch
#: (:class:`spheroid.model.elastic.TensionLimitPassed`)
UNDECIDED_REASONS = ("end time", "step limit", "observation time", "tension limit passed")

_NUMBERS = ("t_final", "volume_ratio", "resorbed_fraction", "resorbed_core_radius",
            "hoop_stress_edge", "radial_stress_centre", "min_det_g", "max_det_g")


# ----------------------------------------------------------------------------- running a cell
def _finite(value) -> bool:
    return value is None or (isinstance(value, (int, float)) and math.isfinite(value))


def _compute(cell: MapCell) -> dict:
    """Run one cell: the plain-data result that the cache stores (see :func:`run_cell`)."""
    start = time.perf_counter()
    numbers = dict.fromkeys(_NUMBERS)
    out = {"status": None, "reason": "", "error": None, "error_type": None, "steps": None,
           "fallback_at": None, "resorbed_region": None}
    try:
        run = simulate(cell.params, n=cell.n, t_end=cell.t_end, max_steps=cell.max_steps,
                       accuracy=cell.accuracy)
        final = run.profiles()
    except SizeControlError as exc:  # only the project's own errors; anything else is a bug
        out.update(status="error", reason=str(exc), error=str(exc),
                   error_type=type(exc).__name__)
        run = final = None
    if run is not None:
        numbers.update(
            t_final=run.t_final, volume_ratio=float(run.volume_ratio[-1]),
            resorbed_fraction=final.resorbed_fraction,
            resorbed_core_radius=final.resorbed_core_radius,
            hoop_stress_edge=final.hoop_stress_edge,
            radial_stress_centre=final.radial_stress_centre,
            min_det_g=float(np.min(final.det_g)), max_det_g=float(np.max(final.det_g)))
        out.update(status=run.outcome, reason=run.reason, steps=int(run.stats.steps),
                   resorbed_region=final.resorbed_region,
                   fallback_at=(None if run.stats.fallback_at is None
                                else float(run.stats.fallback_at)))
    numbers["seconds"] = time.perf_counter() - start
    nonfinite = [name for name, value in numbers.items() if not _finite(value)]
    if out["fallback_at"] is not None and not math.isfinite(out["fallback_at"]):
        nonfinite.append("fallback_at")
        out["fallback_at"] = None
    if run is not None:
        for name, array in (("t", run.t), ("y", run.y), ("z", run.z),
                            ("volume_ratio(t)", run.volume_ratio)):
            if not np.all(np.isfinite(array)):
                nonfinite.append(name)
    # a non-finite number is recorded as null (the cache and JSON hold finite numbers only)
    numbers = {name: (value if _finite(value) else None) for name, value in numbers.items()}
    return {**out, **numbers, "finite": not nonfinite, "nonfinite": nonfinite}


def _finish(cell: MapCell, value: dict, cached: bool) -> dict:
    status = value["status"]
    return {"cell": cell.as_dict(), **value, "outcome": status,
            "decided": status in ("collapse", "size_control", "unbounded"),
            "expected": (status in cell.expect) if cell.expect else None,
            "max_steps": cell.max_steps, "cached": cached}


def run_cell(cell: MapCell) -> dict:
    """Run one cell safely and return plain data.

    Returns
    -------
    dict
        ``cell`` (its fields), ``outcome`` (an outcome of :data:`spheroid.integrate.outcome.OUTCOMES`, or
        ``"error"`` for a :class:`~symbolic.errors.SizeControlError`, whose message is in
        ``reason`` and ``error``, its class in ``error_type``), ``decided`` (outcome is
        ``collapse``, ``size_control`` or ``unbounded``), ``reason``, ``t_final``, ``seconds``
        (wall time of the cell), ``steps``, ``max_steps``, ``volume_ratio``,
        ``resorbed_fraction``, ``resorbed_region``, ``resorbed_core_radius``,
        ``hoop_stress_edge``, ``radial_stress_centre``, ``min_det_g``, ``max_det_g``,
        ``fallback_at`` (time of the first fold stepped over on the nested formulation),
        ``finite`` (every number and every recorded state is finite; the names of those that
        are not are in ``nonfinite``, their values are None), ``expected`` (None without an
        expectation) and ``cached``. The numbers of an error cell are None.

    Raises
    ------
    Exception
        any exception that is not a :class:`~symbolic.errors.SizeControlError` (a bug).
    """
    if not isinstance(cell, MapCell):
        raise ParameterError(f"`cell` must be a MapCell, got {type(cell).__name__}")
    return _finish(cell, _compute(cell), cached=False)


def _compute_task(task) -> dict:
    """Module-level worker for :func:`parallel_map` (picklable): one cell, stored in the cache
    as soon as it is done (an interrupted map resumes)."""
    cell, root, enabled = task
    cache = ResultCache(root, enabled=enabled)
    return cache.get_or_compute(CACHE_KIND, cell.key(), lambda: _compute(cell))


# ----------------------------------------------------------------------------- the map
@dataclass(frozen=True)
class StabilityMap:
    """The results of a map, in the order of its cells.

    Attributes
    ----------
    cells : the :class:`MapCell` list; ``results`` the :func:`run_cell` dicts.
    seconds : wall time of the whole map; ``jobs`` worker processes used.
    """

    cells: tuple
    results: tuple
    seconds: float
    jobs: int

    def summary(self) -> dict:
        """Counts: cells, decided, outcomes, undecided by reason, errors, non-finite, cells that
        missed their expectation, and wall times (sum, largest, cached cells)."""
        results = self.results
        outcomes = Counter(r["outcome"] for r in results)
        undecided = Counter(reason_kind(r["reason"]) for r in results
                            if r["outcome"] == "undecided")
        computed = [r for r in results if not r["cached"]]
        slowest = max(results, key=lambda r: r["seconds"] or 0.0, default=None)
        return {
            "cells": len(results),
            "decided": sum(r["decided"] for r in results),
            "outcomes": {s: outcomes.get(s, 0) for s in STATUSES},
            "undecided_by_reason": dict(sorted(undecided.items())),
            "errors": [{"label": _name(r), "error_type": r["error_type"], "message": r["error"]}
                       for r in results if r["outcome"] == "error"],
            "non_finite": [{"label": _name(r), "names": r["nonfinite"]}
                           for r in results if not r["finite"]],
            "unexpected": [{"label": _name(r), "expect": r["cell"]["expect"],
                            "outcome": r["outcome"], "reason": r["reason"]}
                           for r in results if r["expected"] is False],
            "cell_seconds_total": float(sum(r["seconds"] or 0.0 for r in results)),
            "cell_seconds_max": float(slowest["seconds"]) if slowest else 0.0,
            "slowest_cell": _name(slowest) if slowest else None,
            "max_steps_used": max((r["steps"] or 0 for r in results), default=0),
            "cached_cells": len(results) - len(computed),
            "wall_seconds": self.seconds,
            "jobs": self.jobs,
        }

    @property
    def ok(self) -> bool:
        """No non-finite number and no missed expectation."""
        s = self.summary()
        return not s["non_finite"] and not s["unexpected"]

    #: the columns of :meth:`to_records` and :meth:`table`: the cell's fields, then its result
    COLUMNS = ("group", "label", *(f.name for f in fields(SpheroidParameters)), "n", "t_end",
               "max_steps", "accuracy", "expect", "outcome", "decided", "expected", "reason",
               "error_type") + _NUMBERS + ("resorbed_region", "steps", "fallback_at",
                                           "seconds", "finite", "nonfinite", "cached",
                                           "version", "model")

    def to_records(self) -> list[dict]:
        """One flat dict per cell, in the order of the map, with the keys :data:`COLUMNS`:
        scalars only, ready for ``pandas.DataFrame(records)`` or a CSV writer.

        The cell's fields come first (``expect`` joined by ``"/"``, ``""`` for none), then its
        result as :func:`run_cell` reports it (``None`` where a number is missing: an
        ``"error"`` cell, or a non-finite number, whose names ``nonfinite`` joins by ``","``),
        last the provenance: the package ``version`` and the cell's ``model``
        (:func:`spheroid.results.provenance.model_label`).
        """
        from spheroid.results.provenance import model_label, package_version

        out = []
        for result in self.results:
            cell = result["cell"]
            split = self.COLUMNS.index("expect")
            record = {name: cell[name] for name in self.COLUMNS[:split]}
            record["expect"] = "/".join(cell["expect"])
            record.update({name: result[name] for name in self.COLUMNS[split + 1:-2]})
            record["nonfinite"] = ",".join(result["nonfinite"])
            record["version"] = package_version()
            record["model"] = model_label(SpheroidParameters(
                **{f.name: cell[f.name] for f in fields(SpheroidParameters)}))
            out.append(record)
        return out

    def table(self) -> dict[str, list]:
        """:meth:`to_records` as a dict of columns (``{"group": [...], "mu": [...], ...}``)."""
        records = self.to_records()
        return {name: [r[name] for r in records] for name in self.COLUMNS}

    def as_dict(self) -> dict:
        return {"summary": self.summary(),
                "step_budget": {"min_steps": STEP_BUDGET, "steps_per_cell": STEPS_PER_CELL},
                "cells": list(self.results)}

    def to_markdown(self, *, cells: bool = True) -> str:
        """The summary and (if ``cells``) one table row per cell, grouped as the map is."""
        s = self.summary()
        wall = (f"- wall time {s['wall_seconds']:.1f} s with {s['jobs']} job(s); cell time "
                f"{s['cell_seconds_total']:.1f} s in total ({s['cached_cells']} cells from the "
                f"cache), slowest cell {s['cell_seconds_max']:.2f} s ({s['slowest_cell']}); "
                f"most steps {s['max_steps_used']} (limit max({STEP_BUDGET}, "
                f"{STEPS_PER_CELL} N))")
        undecided = ", ".join(f"{k}: {v}" for k, v in s["undecided_by_reason"].items())
        lines = ["## Summary", "",
                 f"- cells: {s['cells']}, decided: {s['decided']}, "
                 + ", ".join(f"{k}: {v}" for k, v in s["outcomes"].items()),
                 f"- undecided by reason: {undecided or 'none'}",
                 f"- project errors: {len(s['errors'])}"]
        lines += [f"  - {e['label']}: {e['error_type']}: {e['message']}" for e in s["errors"]]
        lines.append(f"- non-finite numbers: {len(s['non_finite'])}")
        lines += [f"  - {e['label']}: {', '.join(e['names'])}" for e in s["non_finite"]]
        lines.append(f"- missed expectations: {len(s['unexpected'])}")
        lines += [f"  - {e['label']}: expected {'/'.join(e['expect'])}, got {e['outcome']} "
                  f"({e['reason']})" for e in s["unexpected"]]
        lines += [wall, ""]
        if not cells:
            return "\n".join(lines)
        group = None
        header = ("| cell | mu* | chi | sigma* | kappa | p_ext | N | t_end | outcome | t_final | "
                  "V/V0 | resorbed | steps | s | reason |")
        rule = "|" + "---|" * 15
        for r in self.results:
            c = r["cell"]
            if c["group"] != group:
                group = c["group"]
                lines += ["", f"### {group or 'cells'}", "", header, rule]
            flag = "" if r["expected"] is not False else " **(unexpected)**"
            if not r["finite"]:
                flag += " **(non-finite)**"
            resorbed = ("" if r["resorbed_fraction"] is None else
                        f"{r['resorbed_fraction']:.3g} {r['resorbed_region']}")
            lines.append(
                f"| {c['label']} | {c['mu']:.4g} | {c['chi']:g} | {c['sigma']:g} | "
                f"{c['kappa']:g} | {c['load']:.4g} | {c['n']} | {c['t_end']:g} | "
                f"{r['outcome']}{flag} | {_num(r['t_final'])} | {_num(r['volume_ratio'])} | "
                f"{resorbed} | {r['steps'] if r['steps'] is not None else ''} | "
                f"{r['seconds']:.2f} | {_short(r['reason'])} |")
        return "\n".join(lines) + "\n"


def _num(value) -> str:
    return "" if value is None else f"{value:.4g}"


def _short(reason: str, width: int = 90) -> str:
    reason = reason if len(reason) <= width else reason[: width - 3] + "..."
    return reason.replace("|", "\\|")  # a literal bar inside a Markdown table cell


def _name(result: dict) -> str:
    c = result["cell"]
    return f"{c['group']}: {c['label']} (N = {c['n']})"


def reason_kind(reason: str) -> str:
    """The kind of an undecided run's reason: one of :data:`UNDECIDED_REASONS` (the documented
    ones), ``"solver failure"``, or the reason itself."""
    for prefix in UNDECIDED_REASONS + ("solver failure",):
        if reason.startswith(prefix):
            return prefix
    return reason


def stability_map(cells=None, *, jobs: int = 1, cache: ResultCache | None = None,
                  progress: bool = False, executor=None) -> StabilityMap:
    """Run every cell (default :func:`quick_map`) and collect the results in order.

    Cells found in ``cache`` are not run again; the others go through
    :func:`analysis.runtime.parallel.parallel_map` (``jobs`` worker processes, or ``executor``:
    a :class:`concurrent.futures.Executor` or a ``dask.distributed`` ``Client``) and are stored.

    Raises
    ------
    ParameterError
        if ``cells`` holds something other than :class:`MapCell`, or ``jobs`` is not an integer
        ``>= 1``.
    """
    cells = quick_map() if cells is None else list(cells)
    for cell in cells:
        if not isinstance(cell, MapCell):
            raise ParameterError(f"`cells` must hold MapCell objects, got "
                                 f"{type(cell).__name__}")
    jobs, executor = resolve_workers(jobs, executor)
    cache = ResultCache(enabled=False) if cache is None else cache
    start = time.perf_counter()
    values: list[tuple[dict, bool] | None] = []
    missing = []
    for i, cell in enumerate(cells):
        value = cache.get(CACHE_KIND, cell.key())
        values.append(None if value is None else (value, True))
        if value is None:
            missing.append(i)
    tasks = [(cells[i], str(cache.root), cache.enabled) for i in missing]
    computed = parallel_map(_compute_task, tasks, jobs=jobs, executor=executor,
                            progress=progress, label="cells")
    for i, value in zip(missing, computed):
        values[i] = (value, False)
    results = tuple(_finish(cell, value, cached) for cell, (value, cached) in zip(cells, values))
    return StabilityMap(tuple(cells), results, time.perf_counter() - start, jobs)
