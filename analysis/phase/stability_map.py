"""Stability map at the extremes of the parameters: does every run end classified, finite, in time?

A *map* is a list of :class:`MapCell` (parameters, grid size ``n`` and end time ``t_end``). Each
cell is run once by :func:`run_cell`, which returns plain data: the outcome of
:func:`spheroid.solver.simulate` (``collapse``, ``size_control``, ``unbounded`` or
``undecided``), whether it was decided, why the run ended, the final time, wall seconds, steps,
volume ratio, resorbed fraction and region, and whether every reported number (and every recorded
state) is finite. A failure that the project raises on purpose (a
:class:`~symbolic.errors.SizeControlError`, such as a load without elastic equilibrium or a
:class:`~symbolic.errors.SolverError` out of :func:`simulate`) is reported as a cell with outcome
``"error"`` and the error's message; any other exception is a bug and propagates. A non-finite
number is a failure: it is recorded as None, its name listed in ``nonfinite`` and the cell marked
``finite: False``.

Wall-clock guard
----------------
:func:`simulate` has no timer; a run is bounded by its step limit instead. Every cell runs with
``max_steps = step_budget(n) = max(STEP_BUDGET, STEPS_PER_CELL * n)`` (20 000 steps up to
``N = 200``, 40 000 at ``N = 400``) unless the cell says otherwise, and then reports
``undecided`` with the reason ``step limit max_steps = ... reached`` (what a step costs, and so
how long a cell that exhausts its budget runs, is measured in ``docs/stability_map.md``). The
budget grows with ``N`` because a collapse front that creeps outwards resorbs one cell after
another, at a roughly constant number of steps per cell.

Where ``mu*`` lies
------------------
Cells are placed in ``mu*`` relative to the analytic ``sigma* = 0`` boundaries of the
homogeneous sphere at the cell's ``(chi, kappa, p_ext)`` (:func:`analysis.reduced.regions.regions`):
``far_below`` is ``mu_collapse - FAR``, ``below`` ``mu_collapse - NEAR``, ``inside`` the middle of
the size-control interval, ``above`` ``mu_unbounded + NEAR`` and ``far_above``
``mu_unbounded + FAR``. The far cells must collapse (all cells resorbed) and grow without bound
whatever ``sigma*`` in ``[-0.5, 0.6]`` does to the boundaries; a cell may carry such an
expectation (:attr:`MapCell.expect`), and the summary counts the cells that miss it.

The tension limit
-----------------
For ``kappa >= 4/729`` the homogeneous sphere has an equilibrium under every tension; the maps
use ``p_ext = TENSION``. For ``kappa < 4/729`` a tension beyond the fold of the physical branch
(:func:`analysis.reduced.equilibria.sphere_branch_interval`) has none: the map runs ``kappa = 1e-3`` just
below and just above that limit, and the cell above it must end in a project error.

Cache
-----
Results are stored in a :class:`analysis.runtime.cache.ResultCache` under the kind ``"stability-cell"``,
keyed by the physical parameters, ``n``, ``t_end``, ``max_steps`` and
:func:`analysis.runtime.fingerprint.code_fingerprint` of this module (so a changed solver never returns stale cells).
The descriptive fields of a cell (``group``, ``label``, ``expect``) are not part of the key.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from analysis.reduced.equilibria import sphere_branch_interval
from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import regions
from analysis.runtime.cache import ResultCache
from analysis.runtime.fingerprint import code_fingerprint
from analysis.runtime.parallel import parallel_map, resolve_workers
from spheroid.model.discretization import Grid
from spheroid.integrate.outcome import OUTCOMES
from spheroid.model.parameters import SpheroidParameters
from spheroid.integrate.presets import preset
from spheroid.model.scenarios import FIG6
from spheroid.solver import simulate
from symbolic.errors import (
    KAPPA_MAX_REDUCED,
    N_MAX,
    ParameterError,
    SizeControlError,
    check_choice,
    check_int,
    check_real,
)

__all__ = [
    "BASE",
    "CACHE_KIND",
    "FAR",
    "KAPPA_NO_TENSION_LIMIT",
    "NEAR",
    "POSITIONS",
    "STATUSES",
    "STEPS_PER_CELL",
    "STEP_BUDGET",
    "TENSION",
    "MapCell",
    "StabilityMap",
    "analytic_boundaries",
    "full_map",
    "make_cell",
    "place_mu",
    "quick_map",
    "run_cell",
    "stability_map",
    "step_budget",
    "tension_limit",
]

#: kind of the cache entries
CACHE_KIND = "stability-cell"
#: layout of a cached cell result; bump it when :func:`_compute` reports something new
_FORMAT = 1
#: smallest step limit of a cell, the wall-clock guard (see the module docstring)
STEP_BUDGET = 20_000
#: steps allowed per grid cell, for the front that resorbs the cells one after another
STEPS_PER_CELL = 100
#: the base point: the paper's Fig. 6 scenario at N = 25
BASE = {name: getattr(FIG6.params, name) for name in ("mu", "chi", "sigma", "kappa", "load")}
BASE_N = 25
#: distance in mu* of the "far" and the "near" cells from the analytic sigma* = 0 boundaries
FAR = 5.0
NEAR = 0.25
#: the tension used where the homogeneous sphere has no tension limit
TENSION = 0.3
#: smallest kappa for which the homogeneous sphere has an equilibrium under every tension
KAPPA_NO_TENSION_LIMIT = 4.0 / 729.0
#: where a cell lies in mu*, relative to the analytic boundaries (see the module docstring)
POSITIONS = ("far_below", "below", "inside", "above", "far_above")
#: what a cell can end with: an outcome of the solver, or a project error
STATUSES = OUTCOMES + ("error",)

_NUMBERS = ("t_final", "volume_ratio", "resorbed_fraction", "resorbed_core_radius",
            "hoop_stress_edge", "radial_stress_centre", "min_det_g", "max_det_g")


@dataclass(frozen=True)
class MapCell:
    """One cell of a stability map: the parameters of a run, its grid and its end time.

    Parameters
    ----------
    mu, chi, sigma, kappa, load : physical parameters (``load`` is ``p_ext``), validated as in
        :class:`spheroid.model.parameters.SpheroidParameters`.
    n : grid cells (``>= 8``).
    t_end : end time of the run (it stops earlier at a decided outcome).
    max_steps : step limit, the wall-clock guard (default, or None: :func:`step_budget`).
    group, label : where the cell belongs in the map and what it varies (descriptive only).
    accuracy : the tolerance preset of the run (:mod:`spheroid.integrate.presets`: ``rtol``, ``atol`` and
        the steady-state threshold; the cell's ``n`` overrides the preset's grid).
    expect : the statuses (:data:`STATUSES`) the cell is expected to end with; empty: no
        expectation.
    """

    mu: float
    chi: float
    sigma: float
    kappa: float
    load: float
    n: int = BASE_N
    t_end: float = 1e4
    max_steps: int | None = None
    group: str = ""
    label: str = ""
    expect: tuple[str, ...] = field(default=())
    accuracy: str = "default"

    def __post_init__(self):
        params = SpheroidParameters(mu=self.mu, chi=self.chi, sigma=self.sigma, kappa=self.kappa,
                                    load=self.load)
        for name in ("mu", "chi", "sigma", "kappa", "load"):
            object.__setattr__(self, name, getattr(params, name))
        object.__setattr__(self, "n", Grid(self.n).n)
        object.__setattr__(self, "t_end", check_real("t_end", self.t_end, lower=0.0,
                                                     lower_open=True))
        max_steps = step_budget(self.n) if self.max_steps is None else self.max_steps
        object.__setattr__(self, "max_steps", check_int("max_steps", max_steps, lower=1))
        if not isinstance(self.group, str) or not isinstance(self.label, str):
            raise ParameterError("`group` and `label` must be strings")
        expect = (self.expect,) if isinstance(self.expect, str) else tuple(self.expect)
        unknown = [e for e in expect if e not in STATUSES]
        if unknown:
            raise ParameterError(f"`expect` must hold statuses among {', '.join(STATUSES)}, "
                                 f"got {unknown[0]!r}")
        object.__setattr__(self, "expect", expect)
        preset(self.accuracy)  # validates the name

    def params(self) -> SpheroidParameters:
        return SpheroidParameters(mu=self.mu, chi=self.chi, sigma=self.sigma, kappa=self.kappa,
                                  load=self.load)

    def key(self) -> dict:
        """The cache key: everything that determines the run, and the solver's fingerprint."""
        return {"mu": self.mu, "chi": self.chi, "sigma": self.sigma, "kappa": self.kappa,
                "load": self.load, "n": self.n, "t_end": self.t_end,
                "max_steps": self.max_steps, "method": "BDF-DAE", "accuracy": self.accuracy,
                "format": _FORMAT,
                "fingerprint": code_fingerprint(__name__)}

    def as_dict(self) -> dict:
        return {"group": self.group, "label": self.label, "mu": self.mu, "chi": self.chi,
                "sigma": self.sigma, "kappa": self.kappa, "load": self.load, "n": self.n,
                "t_end": self.t_end, "max_steps": self.max_steps, "expect": list(self.expect),
                "accuracy": self.accuracy}


def step_budget(n: int) -> int:
    """The default step limit of a cell on ``n`` grid cells: ``max(STEP_BUDGET,
    STEPS_PER_CELL * n)``."""
    return max(STEP_BUDGET, STEPS_PER_CELL * check_int("n", n, lower=Grid.MIN_CELLS,
                                                        upper=N_MAX))


# ----------------------------------------------------------------------------- placing cells
def analytic_boundaries(chi: float, kappa: float, load: float) -> tuple[float, float]:
    """``(mu_collapse, mu_unbounded)`` of the homogeneous sphere (``sigma* = 0``).

    Raises
    ------
    NoEquilibriumError
        if ``load`` is a tension beyond the limit of the homogeneous sphere.
    """
    d = regions(ReducedModel("sphere", kappa=kappa, load=load), [chi])
    return float(d.mu_collapse[0]), float(d.mu_unbounded[0])


def place_mu(position: str, chi: float, kappa: float, load: float) -> float:
    """``mu*`` at ``position`` (one of :data:`POSITIONS`) relative to the analytic boundaries."""
    check_choice("position", position, POSITIONS)
    lo, hi = analytic_boundaries(chi, kappa, load)
    return {"far_below": lo - FAR, "below": lo - NEAR, "inside": 0.5 * (lo + hi),
            "above": hi + NEAR, "far_above": hi + FAR}[position]


def tension_limit(kappa: float) -> float:
    """The largest tension ``p_ext`` with a homogeneous equilibrium (``inf`` for
    ``kappa >= 4/729``)."""
    from symbolic import _generated as gen

    kappa = check_real("kappa", kappa, lower=0.0, lower_open=True, upper=KAPPA_MAX_REDUCED)
    branch = sphere_branch_interval(kappa)
    if not branch.hi_is_fold:
        return math.inf
    return float(gen.sphere_pressure(branch.hi, kappa))


_EXPECT = {"far_below": ("collapse",), "far_above": ("unbounded",)}


def make_cell(group: str, label: str, *, position: str | None = None, expect=None,
              **changes) -> MapCell:
    """A cell at the base point with ``changes``; ``position`` places ``mu*`` (then the far
    positions set the expected outcome, unless ``expect`` is given)."""
    values = {**BASE, "n": BASE_N, **changes}
    if position is not None:
        values["mu"] = place_mu(position, values["chi"], values["kappa"], values["load"])
        label = f"{label}, mu {position}" if label else f"mu {position}"
        if expect is None:
            expect = _EXPECT.get(position, ())
    return MapCell(group=group, label=label, expect=() if expect is None else expect, **values)


def _one_at_a_time(n: int, *, full: bool) -> list[MapCell]:
    group = "one-at-a-time" if n == BASE_N else f"one-at-a-time, N = {n}"
    cells = [make_cell(group, "base (Fig. 6)", n=n)]
    kappas = (1e-2, 1e-1, 10.0, 1e3)
    chis = (0.0, 1.0, 20.0, 100.0)
    loads = (-10.0, -3.0, 0.0, TENSION)
    sigmas = (-0.5, -0.25, 0.0, 0.3, 0.6)
    if full:
        kappas = (1e-2, 3e-2, 1e-1, 0.3, 3.0, 10.0, 1e2, 1e3)
        chis = (0.0, 0.5, 1.0, 3.0, 10.0, 20.0, 50.0, 100.0)
        loads = (-10.0, -5.0, -3.0, -0.3, 0.0, 0.1, TENSION)
        sigmas = (-0.5, -0.4, -0.25, -0.1, 0.0, 0.05, 0.3, 0.45, 0.6)
    cells += [make_cell(group, f"kappa = {k:g}", kappa=k, n=n) for k in kappas]
    cells += [make_cell(group, f"chi = {c:g}", chi=c, n=n) for c in chis]
    cells += [make_cell(group, f"p_ext = {p:g}", load=p, n=n) for p in loads]
    cells += [make_cell(group, f"sigma = {s:g}", sigma=s, n=n) for s in sigmas]
    cells += [make_cell(group, "", position=p, n=n) for p in POSITIONS]
    cells.append(make_cell(group, "mu = 0.5 (collapse front, DESIGN point 6)", mu=0.5, n=n))
    return cells


def _corners(n: int) -> list[MapCell]:
    group = "corners" if n == BASE_N else f"corners, N = {n}"
    return [make_cell(group, f"kappa = {k:g}, sigma = {s:g}", position=p, kappa=k, sigma=s, n=n)
            for k in (1e-2, 1.0, 1e3) for s in (-0.5, 0.0, 0.6)
            for p in ("far_below", "inside", "far_above")]


def _load_chi_corners(n: int) -> list[MapCell]:
    group = "load x chi corners" if n == BASE_N else f"load x chi corners, N = {n}"
    return [make_cell(group, f"chi = {c:g}, p_ext = {p:g}, kappa = {k:g}, sigma = {s:g}",
                      position="inside", chi=c, load=p, kappa=k, sigma=s, n=n)
            for c in (0.0, 100.0) for p in (-10.0, TENSION) for k in (1e-2, 1e3)
            for s in (-0.5, 0.6)]


def _stiff_anisotropic(n: int) -> list[MapCell]:
    group = "stiff x anisotropic" if n == BASE_N else f"stiff x anisotropic, N = {n}"
    return [make_cell(group, f"kappa = {k:g}, sigma = {s:g}", kappa=k, sigma=s, n=n)
            for k in (10.0, 1e2, 1e3) for s in (-0.5, 0.3, 0.6)]


def _tension_edge() -> list[MapCell]:
    kappa = 1e-3
    limit = tension_limit(kappa)
    group = "tension limit"
    return [make_cell(group, f"kappa = 1e-3, p_ext = 0.9 x limit ({0.9 * limit:.4g})",
                      kappa=kappa, load=0.9 * limit, sigma=0.0),
            make_cell(group, "kappa = 1e-3, p_ext = 0.9 x limit, sigma = 0.15",
                      kappa=kappa, load=0.9 * limit),
            make_cell(group, f"kappa = 1e-3, p_ext = 1.1 x limit ({1.1 * limit:.4g})",
                      kappa=kappa, load=1.1 * limit, expect=("error",))]


def _grid_and_time(ns, t_ends) -> list[MapCell]:
    cells = [make_cell("grid", f"N = {n}", n=n) for n in ns]
    cells += [make_cell("end time", f"t_end = {t:g}", t_end=t,
                        expect=("undecided",) if t < 5 else None) for t in t_ends]
    return cells


def quick_map() -> list[MapCell]:
    """The default map (about 80 cells, mostly ``N = 25``)."""
    return (_one_at_a_time(BASE_N, full=False) + _corners(BASE_N) + _load_chi_corners(BASE_N)
            + _stiff_anisotropic(BASE_N) + _tension_edge()
            + _grid_and_time((8, 50, 100), (1.0, 100.0)))


def full_map() -> list[MapCell]:
    """The quick map, denser one-at-a-time variations, and the corners at ``N = 100`` and
    ``N = 400`` (long)."""
    cells = (_one_at_a_time(BASE_N, full=True) + _corners(BASE_N) + _load_chi_corners(BASE_N)
             + _stiff_anisotropic(BASE_N) + _tension_edge()
             + _grid_and_time((8, 16, 50, 100, 200, 400), (1.0, 100.0)))
    cells += _one_at_a_time(100, full=False) + _corners(100) + _stiff_anisotropic(100)
    cells += _one_at_a_time(400, full=False) + _corners(400)
    return cells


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
        run = simulate(cell.params(), n=cell.n, t_end=cell.t_end, max_steps=cell.max_steps,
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
        undecided = Counter(_reason_kind(r["reason"]) for r in results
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
    COLUMNS = ("group", "label", "mu", "chi", "sigma", "kappa", "load", "n", "t_end",
               "max_steps", "accuracy", "expect", "outcome", "decided", "expected", "reason",
               "error_type") + _NUMBERS + ("resorbed_region", "steps", "fallback_at",
                                           "seconds", "finite", "nonfinite", "cached")

    def to_records(self) -> list[dict]:
        """One flat dict per cell, in the order of the map, with the keys :data:`COLUMNS`:
        scalars only, ready for ``pandas.DataFrame(records)`` or a CSV writer.

        The cell's fields come first (``expect`` joined by ``"/"``, ``""`` for none), then its
        result as :func:`run_cell` reports it (``None`` where a number is missing: an
        ``"error"`` cell, or a non-finite number, whose names ``nonfinite`` joins by ``","``).
        """
        out = []
        for result in self.results:
            cell = result["cell"]
            record = {name: cell[name] for name in self.COLUMNS[:11]}
            record["expect"] = "/".join(cell["expect"])
            record.update({name: result[name] for name in self.COLUMNS[12:]})
            record["nonfinite"] = ",".join(result["nonfinite"])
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


def _reason_kind(reason: str) -> str:
    for prefix, kind in (("step limit", "step limit"), ("end time", "end time"),
                         ("solver failure", "solver failure")):
        if reason.startswith(prefix):
            return kind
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
