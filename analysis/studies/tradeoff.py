"""Accuracy against cost of the spheroid solver: grid size, tolerance and integrator (issue 6).

Every *setting* (grid cells ``N``, integrator, tolerance) is run on one of four workloads, and
its wall time, peak memory, right-hand-side evaluations and errors are measured:

``fig6``
    The Fig. 6 trajectory (``kappa = 1, chi = 6.5, mu* = 2, sigma* = 0.15, p_ext = -1``, uniform
    start ``g0 = 1``, so ``V0`` is the same on every grid) with the paper's unregularised model.
    Quantities: the final volume ratio ``V/V0`` and the edge hoop stress
    ``profiles().hoop_stress_edge`` of the final (steady) state.
``fig6-core``
    The same with the regularised centre ``SpheroidParameters(core_radius=0.1)``.
``boundary``
    One ``sigma* = 0.15`` boundary point at ``chi = 6.5`` by bisection on long-time outcomes
    (:func:`analysis.phase.boundary.find_boundary`), the ``survival`` and the ``collapse`` side.
``continuation``
    The collapse boundary as the fold of the steady-state branch
    (:func:`analysis.phase.fold.collapse_fold`) at ``sigma* = 0, chi = 6.5``, where the fold is the
    analytic line (the reference is exact); the "tolerance" of a setting is the fold tolerance
    ``tol_mu`` (the continuation has no integrator tolerance). Its ``sigma* = 0.15`` status
    (:func:`analysis.phase.continuation.continuation_point`) is recorded as ``continuation-sigma`` rows.

Errors
------
All errors are absolute. For every workload and quantity the *reference* is a Richardson
extrapolation in ``N`` (:func:`richardson`) of the runs with the default integrator
(``BDF-DAE``) at the reference tolerance on the finest grids (the *ladder*); it reports the order
assumed and observed, whether the sequence is monotone, and its own error estimate. Three errors
are given per setting:

* ``total``: against the extrapolated reference (what the Pareto front uses);
* ``grid``: of the ``BDF-DAE`` run at the reference tolerance on the same ``N``, against the
  reference (the discretisation error);
* ``integration``: against the run with ``BDF-DAE`` at the tightest tolerance measured on the same
  ``N`` (the time-integration error at fixed ``N``; None if no run at or below the reference
  tolerance finished there). The setting that is its own integration reference has 0.

The paper's model has a resorbed core at the centre that grows with ``N`` (DESIGN.md, point 5), so
its volume ratio converges only to about ``1e-4`` and not monotonically; the extrapolation reports
``monotone = False`` / ``trusted = False`` there, and the regularised workload ``fig6-core`` is the
one on which the volume's error means something.

How things are measured
-----------------------
* Wall time: ``time.perf_counter`` around the call; the median over ``repeat`` runs if the first
  run took under 1 s, over 3 runs if under 5 s, else one run (``repeats`` in each row).
* Peak memory: ``tracemalloc`` peak of one extra run (not timed: tracemalloc slows these runs
  about 3x). It counts the Python and numpy allocations made by the run itself, which is what a
  setting changes; a ``getrusage`` RSS delta would be dominated by the ~100 MB of the interpreter
  and libraries and, being a high-water mark, would read 0 for every run after the largest one.
  It does not count memory that LAPACK or scipy's C code allocate internally. For ``boundary`` it
  is the peak of the bisection's most expensive run (the runs are sequential and independent,
  without cache), for ``continuation`` that of the whole call. It is skipped (and says so) when
  one run took over a quarter of the setting's time limit.
* Right-hand-side evaluations: ``run.stats.nfev`` (residual evaluations for BDF-DAE), summed over
  all runs of a bisection or continuation (counted by an observer of ``simulate`` during the
  measurement); the continuation's Newton iterations are given apart.
* Each setting runs in a worker process (``spawn``) with single-threaded BLAS, under a time limit;
  a setting over the limit is stopped, and the settings of the same integrator that are at least
  as expensive (larger ``N``, tighter tolerance) are skipped. ``atol = 1e-3 rtol`` throughout
  (the package default pair is ``1e-6, 1e-9``), so that a tight ``rtol`` is not capped by a fixed
  ``atol``.

Grids (:data:`GRIDS`)
---------------------
Not full products everywhere: grid error (``N``) and integration error (tolerance at fixed ``N``)
are measured apart, and where a product would cost hours for nothing (bisections with explicit
integrators at every ``N``) the grid is two lines through a base point.

``quick`` (``sizecontrol tradeoff --quick``; about 3 minutes of CPU, so 2-3 minutes with two
workers on two cores; measured 3.2 min with another two-process job on the machine): ``N`` in
{12, 25, 50}, ``rtol`` in {1e-3, 1e-6}, ``BDF-DAE`` and ``LSODA`` (one ``RK45`` point) on both
Fig. 6 workloads, ladders {50, 100, 200} (paper model, ``rtol`` 1e-8) and {100, 200, 400}
(regularised, 1e-10); one bisection setting (``N = 12``, ``rtol = 1e-4``) with a ladder of
{12, 16} and a bracket of 1e-2 -- a sample of the method, not a converged boundary (its
reference is flagged untrustworthy); the continuation on ``N`` in {12, 25, 50}.

``full`` (the command line's default): ``N`` in {12, 25, 50, 100, 200, 400}, ``rtol`` in {1e-3,
1e-4, 1e-6, 1e-8, 1e-10}, all seven integrators on both Fig. 6 workloads (ladders {100, 200,
400}); the bisections (bracket 2e-4) with ``BDF-DAE`` at ``rtol = 1e-6`` on ``N`` in {12, 25, 50,
100, 200} and with every integrator at ``rtol`` in {1e-3, 1e-4, 1e-6} (``BDF-DAE`` also 1e-8) on
``N = 25``; the continuation on the same ``N`` and tolerances as Fig. 6; time limits of 300 s per
setting (per bisection 2400 s with ``BDF-DAE``, 600 s with the others). Several hours on two
cores, dominated by the scipy integrators on the nested formulation at ``N >= 200`` and by the
bisections at ``N >= 100``; run it with ``--checkpoint`` so that an interruption loses nothing,
and render a partial checkpoint with ``--from-json``.
The settings of the default integrator run first, so a partial run already has every reference.

:func:`tradeoff` runs a grid and returns plain data; :func:`to_markdown` and :func:`plot` render
it; :func:`from_rows` rebuilds the payload from saved rows.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import math
import os
import statistics
import sys
import time
import tracemalloc
from collections import deque
from dataclasses import asdict, dataclass

import numpy as np

from spheroid.scenarios import FIG6, FIG6_CORE

from . import WORKLOADS
from symbolic.errors import ParameterError, SolverError, check_int, check_real

__all__ = ["GRIDS", "REFERENCE_METHOD", "WORKLOADS", "Setting", "analyse", "from_rows",
           "measure", "pareto_front", "plot", "presets", "richardson", "run_settings",
           "settings_of", "to_markdown", "tradeoff"]

REFERENCE_METHOD = "BDF-DAE"
#: the Fig. 6 scenario and the boundary problem
BOUNDARY_CHI, BOUNDARY_SIGMA = FIG6.params.chi, FIG6.params.sigma
#: quantities of each workload, with the order assumed for the extrapolation (None: observed)
QUANTITIES = {"fig6": ("volume_ratio", "hoop_stress_edge"),
              "fig6-core": ("volume_ratio", "hoop_stress_edge"),
              "boundary": ("mu_survival", "mu_collapse"),
              "continuation": ("mu_fold",), "continuation-sigma": ()}
ASSUMED_ORDER = {"volume_ratio": 2.0, "hoop_stress_edge": 2.0, "mu_survival": None,
                 "mu_collapse": None, "mu_fold": None}
_ALL_METHODS = ("BDF-DAE", "BDF", "Radau", "LSODA", "RK45", "DOP853", "RK23")

#: the grids; each workload lists product blocks of (n, rtol, methods), the reference tolerance,
#: the extrapolation ladder and its time limit per setting (seconds)
GRIDS = {
    "quick": {
        "repeat": 3,
        "workloads": {
            "fig6": {"blocks": [{"n": (12, 25, 50), "rtol": (1e-3, 1e-6),
                                 "methods": ("BDF-DAE", "LSODA")},
                                {"n": (25,), "rtol": (1e-6,), "methods": ("RK45",)}],
                     "ref_rtol": 1e-8, "ref_n": (50, 100, 200), "timeout": 120},
            "fig6-core": {"blocks": [{"n": (12, 25, 50), "rtol": (1e-3, 1e-6),
                                      "methods": ("BDF-DAE", "LSODA")},
                                     {"n": (50,), "rtol": (1e-6,), "methods": ("RK45",)}],
                          "ref_rtol": 1e-10, "ref_n": (100, 200, 400), "timeout": 120},
            "boundary": {"blocks": [{"n": (12,), "rtol": (1e-4,), "methods": ("BDF-DAE",)}],
                         "ref_rtol": 1e-6, "ref_n": (12, 16), "tol": 1e-2,
                         "sides": ("survival", "collapse"), "timeout": 240},
            "continuation": {"blocks": [{"n": (12, 25, 50), "rtol": (1e-3, 1e-6, 1e-10),
                                         "methods": ("continuation",)}],
                             "ref_rtol": 1e-10, "ref_n": (12, 25, 50), "timeout": 120},
            "continuation-sigma": {"n": (12, 25), "timeout": 120},
        },
    },
    "full": {
        "repeat": 5,
        "workloads": {
            "fig6": {"blocks": [{"n": (12, 25, 50, 100, 200, 400),
                                 "rtol": (1e-3, 1e-4, 1e-6, 1e-8, 1e-10),
                                 "methods": _ALL_METHODS}],
                     "ref_rtol": 1e-10, "ref_n": (100, 200, 400), "timeout": 300},
            "fig6-core": {"blocks": [{"n": (12, 25, 50, 100, 200, 400),
                                      "rtol": (1e-3, 1e-4, 1e-6, 1e-8, 1e-10),
                                      "methods": _ALL_METHODS}],
                          "ref_rtol": 1e-10, "ref_n": (100, 200, 400), "timeout": 300},
            "boundary": {"blocks": [{"n": (12, 25, 50, 100, 200), "rtol": (1e-6,),
                                     "methods": ("BDF-DAE",)},
                                    {"n": (25,), "rtol": (1e-3, 1e-4, 1e-6),
                                     "methods": _ALL_METHODS},
                                    {"n": (25,), "rtol": (1e-8,), "methods": ("BDF-DAE",)}],
                         "ref_rtol": 1e-6, "ref_n": (25, 50, 100, 200), "tol": 2e-4,
                         "sides": ("survival", "collapse"),
                         "timeout": {"BDF-DAE": 2400, "*": 600}},
            "continuation": {"blocks": [{"n": (12, 25, 50, 100, 200, 400),
                                         "rtol": (1e-3, 1e-4, 1e-6, 1e-8, 1e-10),
                                         "methods": ("continuation",)}],
                             "ref_rtol": 1e-10, "ref_n": (100, 200, 400), "timeout": 300},
            "continuation-sigma": {"n": (12, 25, 50, 100), "timeout": 300},
        },
    },
}


# ----------------------------------------------------------------------------- settings
@dataclass(frozen=True)
class Setting:
    """One point of the grid.

    ``rtol`` is the integrator's relative tolerance (``atol = 1e-3 rtol``); for ``continuation``
    it is the fold tolerance ``tol_mu``. ``side`` is the boundary side (``boundary`` only);
    ``tol`` the bisection's bracket width. ``role`` is ``"grid"`` (fully measured),
    ``"reference"`` (only needed for the references: one timed run, no memory run) or
    ``"status"`` (``continuation-sigma``: what the method reports).
    """

    workload: str
    n: int
    method: str
    rtol: float
    side: str = ""
    tol: float = 0.0
    role: str = "grid"

    @property
    def key(self) -> tuple:
        return (self.workload, self.side, self.n, self.method, float(self.rtol))

    @property
    def atol(self) -> float:
        return 1e-3 * self.rtol

    def label(self) -> str:
        side = f" {self.side}" if self.side else ""
        return f"{self.workload}{side} N={self.n} {self.method} rtol={self.rtol:g}"


def _grid_spec(grid) -> dict:
    if isinstance(grid, str):
        if grid not in GRIDS:
            raise ParameterError(f"`grid` must be one of {', '.join(GRIDS)}, got {grid!r}")
        return GRIDS[grid]
    if not isinstance(grid, dict) or "workloads" not in grid:
        raise ParameterError("`grid` must be a name of GRIDS or a dict with `workloads`")
    return grid


def settings_of(grid) -> list[Setting]:
    """Every setting of a grid (a name of :data:`GRIDS` or a dict of the same form): the product
    blocks, plus ``BDF-DAE`` at the reference tolerance on every grid size and ladder size."""
    spec = _grid_spec(grid)
    out: dict[tuple, Setting] = {}
    for workload, w in spec["workloads"].items():
        if workload not in WORKLOADS:
            raise ParameterError(f"unknown workload {workload!r}; one of {', '.join(WORKLOADS)}")
        if workload == "continuation-sigma":
            for n in w["n"]:
                s = Setting(workload, check_int("n", n, lower=8), "continuation", 1e-9,
                            role="status")
                out[s.key] = s
            continue
        sides = tuple(w.get("sides", ("",)))
        tol = float(w.get("tol", 0.0))
        ref_method = "continuation" if workload == "continuation" else REFERENCE_METHOD
        sizes = set(w.get("ref_n", ()))
        for block in w["blocks"]:
            for n in block["n"]:
                sizes.add(n)
                for rtol in block["rtol"]:
                    for method in block["methods"]:
                        for side in sides:
                            s = Setting(workload, check_int("n", n, lower=8), method,
                                        check_real("rtol", rtol, lower=1e-13, upper=0.1),
                                        side, tol)
                            out[s.key] = s
        for n in sorted(sizes):
            for side in sides:
                s = Setting(workload, n, ref_method, float(w["ref_rtol"]), side, tol,
                            role="reference")
                out.setdefault(s.key, s)
    return list(out.values())


# ----------------------------------------------------------------------------- measuring
@contextlib.contextmanager
def _counting_runs():
    """Count the runs of a bisection or continuation inside the block, with their evaluations
    and steps, and remember the call of the costliest (:mod:`spheroid.observers`)."""
    from spheroid.observers import observe_runs

    record = {"runs": 0, "nfev": 0, "steps": 0, "largest": None, "largest_nfev": -1}

    def count(run, call):
        record["runs"] += 1
        record["nfev"] += run.stats.nfev
        record["steps"] += run.stats.steps
        if run.stats.nfev > record["largest_nfev"]:
            params = call.pop("params")
            record["largest_nfev"], record["largest"] = run.stats.nfev, ((params,), call)

    with observe_runs(count):
        yield record


def _fig6(setting: Setting) -> dict:
    from spheroid.solver import simulate

    scenario = FIG6_CORE if setting.workload == "fig6-core" else FIG6
    run = simulate(scenario.params, n=setting.n, t_end=scenario.t_end,
                   g0=1.0, method=setting.method, rtol=setting.rtol, atol=setting.atol,
                   max_records=4)
    final = run.profiles()
    steady = run.outcome == "size_control"
    near_steady = run.outcome == "undecided" and "end time" in run.reason
    return {"values": {"volume_ratio": float(run.volume_ratio[-1]),
                       "hoop_stress_edge": final.hoop_stress_edge},
            "ok": steady or near_steady, "outcome": run.outcome, "reason": run.reason,
            "nfev": run.stats.nfev, "steps": run.stats.steps,
            "extra": {"t_final": run.t_final, "resorbed_cells": final.resorbed_cells,
                      "resorbed_core_radius": final.resorbed_core_radius,
                      "fallback_at": run.stats.fallback_at}}


def _boundary(setting: Setting) -> tuple[dict, dict]:
    from analysis.phase.boundary import BoundaryProblem, find_boundary

    problem = BoundaryProblem(chi=BOUNDARY_CHI, sigma=BOUNDARY_SIGMA, n=setting.n,
                              method=setting.method, rtol=setting.rtol, atol=setting.atol)
    with _counting_runs() as counted:
        point = find_boundary(problem, setting.side, tol=setting.tol)
    lo, hi = point.bracket
    half = None if lo is None or point.status != "converged" else 0.5 * (hi - lo)
    return ({"values": {f"mu_{setting.side}": point.mu}, "ok": point.status == "converged",
             "outcome": point.status, "reason": point.reason, "nfev": counted["nfev"],
             "steps": counted["steps"],
             "extra": {"runs": point.runs, "bracket": list(point.bracket),
                       "bracket_half_width": half,
                       "upper_resorbed_fraction": point.upper_resorbed_fraction}},
            counted)


def _continuation(setting: Setting) -> dict:
    from analysis.phase.fold import collapse_fold

    from analysis.phase.boundary import BoundaryProblem

    problem = BoundaryProblem(chi=BOUNDARY_CHI, sigma=0.0, n=setting.n)
    lower, upper = problem.analytic()
    mu_start = lower + 0.5 * (upper - lower)  # as analysis.phase.continuation.continuation_point
    with _counting_runs() as counted:
        result = collapse_fold(problem.params(mu_start), setting.n, g0=problem.g0,
                               mu_start=mu_start, tol_mu=setting.rtol)
    return {"values": {"mu_fold": result.mu_collapse if result.found else None},
            "ok": bool(result.found), "outcome": result.status, "reason": result.message,
            "nfev": counted["nfev"], "steps": counted["steps"],
            "extra": {"kind": result.kind, "analytic": lower,
                      "newton_iterations": sum(b.newton_iterations for b in result.branches),
                      "factorizations": sum(b.factorizations for b in result.branches)}}


def _continuation_sigma(setting: Setting) -> dict:
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.continuation import continuation_point

    point = continuation_point(BoundaryProblem(chi=BOUNDARY_CHI, sigma=BOUNDARY_SIGMA,
                                               n=setting.n))
    return {"values": {}, "ok": True, "outcome": point["status"],
            "reason": point["message"], "nfev": None, "steps": None,
            "extra": {"kind": point["kind"], "mu_collapse": point["mu_collapse"],
                      "mu_first_fold": point["mu_first_fold"]}}


def _once(setting: Setting):
    """One run of the setting: (result dict, what a memory run needs)."""
    if setting.workload in ("fig6", "fig6-core"):
        return _fig6(setting), None
    if setting.workload == "boundary":
        return _boundary(setting)
    if setting.workload == "continuation":
        return _continuation(setting), None
    if setting.workload == "continuation-sigma":
        return _continuation_sigma(setting), None
    raise ParameterError(f"unknown workload {setting.workload!r}")


def _repeats_after(first_seconds: float, repeat: int) -> int:
    """How many timed runs in all, given the first run's time (fewer for expensive settings)."""
    if first_seconds < 1.0:
        return repeat
    if first_seconds < 5.0:
        return min(3, repeat)
    return 1


def _peak_bytes(setting: Setting, memo) -> int:
    tracemalloc.start()
    try:
        if setting.workload == "boundary" and memo is not None and memo["largest"] is not None:
            from spheroid.solver import simulate

            args, kwargs = memo["largest"]
            simulate(*args, **kwargs)
        else:
            _once(setting)
        return int(tracemalloc.get_traced_memory()[1])
    finally:
        tracemalloc.stop()


def measure(setting: Setting, *, repeat: int = 3, memory: bool | None = None,
            memory_budget: float | None = None, send=None) -> dict:
    """Measure one setting in this process; returns its row (plain data).

    Parameters
    ----------
    setting : the setting.
    repeat : timed runs for a cheap setting (see the module docstring for the rule).
    memory : make the tracemalloc run (default: for ``role == "grid"`` only).
    memory_budget : skip the tracemalloc run (which costs about 3 runs) when the first timed run
        took longer than this many seconds (None: never skip).
    send : optional callable ``send(kind, data)``; the row is sent as ``("timing", row)`` before
        the memory run, so that a caller that stops a slow memory run keeps the timing.
    """
    repeat = check_int("repeat", repeat, lower=1)
    memory = setting.role == "grid" if memory is None else memory
    seconds = []
    start = time.perf_counter()
    result, memo = _once(setting)
    seconds.append(time.perf_counter() - start)
    total = 1 if setting.role != "grid" else _repeats_after(seconds[0], repeat)
    for _ in range(total - 1):
        start = time.perf_counter()
        _once(setting)
        seconds.append(time.perf_counter() - start)
    row = {**asdict(setting), "atol": setting.atol,
           "status": "ok" if result["ok"] else "failed",
           "outcome": result["outcome"], "reason": result["reason"],
           "seconds": statistics.median(seconds), "seconds_runs": seconds,
           "repeats": len(seconds), "peak_bytes": None,
           "memory": "tracemalloc peak" if memory else "not measured",
           "nfev": result["nfev"], "steps": result["steps"],
           "values": {k: (None if v is None or not math.isfinite(v) else float(v))
                      for k, v in result["values"].items()},
           "extra": result["extra"]}
    if memory and memory_budget is not None and seconds[0] > memory_budget:
        memory = False
        row["memory"] = (f"not measured: one run took {seconds[0]:.3g} s, over the budget "
                         f"{memory_budget:g} s of a tracemalloc run")
    if memory:
        if send is not None:
            send("timing", row)
        row = dict(row, peak_bytes=_peak_bytes(setting, memo))
        if setting.workload == "boundary":
            row["memory"] = "tracemalloc peak of the bisection's most expensive run"
    return row


# ----------------------------------------------------------------------------- workers
def _worker_main(conn, repeat: int) -> None:
    """Loop of a worker process: receive settings, send ``timing``/``row``/``error`` messages.

    A short run first warms the process up (imports, lazily built kernels), so that the first
    setting's time does not include them."""
    from spheroid.solver import simulate

    simulate(n=8, t_end=1.0, max_records=2)
    conn.send(("ready", None))
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        setting, budget = task
        try:
            row = measure(setting, repeat=repeat, memory_budget=budget,
                          send=lambda kind, data: conn.send((kind, data)))
            conn.send(("row", row))
        except Exception as exc:  # noqa: BLE001 - reported as the setting's status, never lost
            conn.send(("error", f"{type(exc).__name__}: {exc}"))


_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


class _Worker:
    def __init__(self, context, repeat: int):
        saved = {k: os.environ.get(k) for k in _THREAD_VARIABLES}
        os.environ.update({k: "1" for k in _THREAD_VARIABLES})  # inherited by the child
        try:
            self.conn, child = context.Pipe()
            self.process = context.Process(target=_worker_main, args=(child, repeat),
                                           daemon=True)
            self.process.start()
            child.close()
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        self.setting: Setting | None = None
        self.ready = False  # warmed up (the time limit does not count the start-up)
        self.limit: float | None = None
        self.started = 0.0
        self.partial: dict | None = None

    def submit(self, setting: Setting, limit: float | None) -> None:
        self.setting, self.started, self.partial = setting, time.perf_counter(), None
        self.limit = limit
        # a tracemalloc run costs about three runs: none if one run took over a quarter of
        # the time limit (it would be stopped, and the time spent lost)
        self.conn.send((setting, None if limit is None else limit / 4))

    def stop(self) -> None:
        with contextlib.suppress(Exception):
            self.conn.send(None)
        self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join()

    def kill(self) -> None:
        self.process.terminate()
        self.process.join()


def _empty_row(setting: Setting, status: str, reason: str, seconds=None) -> dict:
    return {**asdict(setting), "atol": setting.atol, "status": status, "outcome": None,
            "reason": reason, "seconds": seconds, "seconds_runs": [], "repeats": 0,
            "peak_bytes": None, "memory": "not measured", "nfev": None, "steps": None,
            "values": {q: None for q in _quantities(setting)}, "extra": {}}


def _quantities(setting: Setting) -> tuple:
    if setting.workload == "boundary":
        return (f"mu_{setting.side}",)
    return QUANTITIES[setting.workload]


def _covered_by(setting: Setting, stopped: list[Setting]) -> Setting | None:
    """A stopped setting of the same workload, side and method that is no more expensive."""
    for s in stopped:
        if (s.workload, s.side, s.method) == (setting.workload, setting.side, setting.method) \
                and setting.n >= s.n and setting.rtol <= s.rtol:
            return s
    return None


def _limit(timeouts: dict, setting: Setting) -> float | None:
    limit = timeouts.get(setting.workload)
    if isinstance(limit, dict):
        return limit.get(setting.method, limit.get("*"))
    return limit


_PRIORITY = {"boundary": 0, "fig6": 1, "continuation": 2, "continuation-sigma": 3, "fig6-core": 4}


def run_settings(settings, *, repeat: int = 3, jobs: int = 1, timeouts=None,
                 checkpoint=None, progress=None) -> list[dict]:
    """Measure every setting in worker processes; rows in the order of ``settings``.

    Parameters
    ----------
    settings : list of :class:`Setting`.
    repeat : see :func:`measure`.
    jobs : worker processes (each single-threaded BLAS).
    timeouts : ``{workload: seconds}`` time limit per setting (missing or None: none; a dict
        ``{method: seconds, "*": seconds}`` gives one per integrator). A setting over it
        is stopped (row status ``"timeout"``, its timing kept if the timing runs had finished)
        and the settings it covers (same integrator, ``N`` no smaller, ``rtol`` no larger) are
        skipped (status ``"skipped"``).
    checkpoint : optional path of a JSON-lines file; finished rows are appended to it, and rows
        already in it are reused (an interrupted grid resumes).
    progress : optional callable receiving one line per finished setting.
    """
    import multiprocessing
    from multiprocessing.connection import wait

    jobs = check_int("jobs", jobs, lower=1)
    timeouts = timeouts or {}
    settings = list(settings)
    done: dict[tuple, dict] = {}
    if checkpoint is not None and os.path.exists(checkpoint):
        wanted = {s.key for s in settings}
        with open(checkpoint) as handle:
            for line in handle:
                if line.strip():
                    row = json.loads(line)
                    key = (row["workload"], row["side"], row["n"], row["method"],
                           float(row["rtol"]))
                    if key in wanted:
                        done[key] = row
    # the default integrator first (the references and the presets need it), then the others;
    # small grids first (a stopped setting then skips the larger ones, and an interrupted grid
    # has its cheap part), the long bisections first among equals
    order = sorted((s for s in settings if s.key not in done),
                   key=lambda s: (s.method not in (REFERENCE_METHOD, "continuation"), s.n,
                                  _PRIORITY[s.workload], s.side, -s.rtol, s.method))
    queue = deque(order)
    stopped = [Setting(**_setting_fields(r)) for r in done.values() if r["status"] == "timeout"]
    total, count = len(settings), len(done)

    def finish(setting: Setting, row: dict) -> None:
        nonlocal count
        count += 1
        done[setting.key] = row
        if checkpoint is not None:
            with open(checkpoint, "a") as handle:
                handle.write(json.dumps(row, allow_nan=False) + "\n")
        if progress is not None:
            seconds = "-" if row["seconds"] is None else f"{row['seconds']:.3g} s"
            progress(f"[{count}/{total}] {setting.label()}: {row['status']}, {seconds}"
                     f" (x{row['repeats']})")

    if not queue:
        return [done[s.key] for s in settings]
    context = multiprocessing.get_context("spawn")
    workers = [_Worker(context, repeat) for _ in range(min(jobs, len(queue)))]
    try:
        while queue or any(w.setting is not None for w in workers):
            for w in workers:
                while w.ready and w.setting is None and queue:
                    setting = queue.popleft()
                    cover = _covered_by(setting, stopped)
                    if cover is not None:
                        finish(setting, _empty_row(setting, "skipped",
                                                   f"skipped: {cover.label()} timed out"))
                        continue
                    w.submit(setting, _limit(timeouts, setting))
            busy = [w for w in workers if w.setting is not None or not w.ready]
            for conn in wait([w.conn for w in busy], timeout=0.25):
                w = next(w for w in busy if w.conn is conn)
                try:
                    kind, data = conn.recv()
                except (EOFError, OSError):
                    kind, data = "error", "the worker process died"
                if kind == "ready":
                    w.ready = True
                    continue
                if w.setting is None:  # a worker died while starting
                    raise SolverError(f"a tradeoff worker process failed to start: {data}")
                if kind == "timing":
                    w.partial = data
                    continue
                if kind == "row":
                    finish(w.setting, data)
                else:
                    finish(w.setting, _empty_row(w.setting, "error", data))
                    if not w.process.is_alive():
                        workers[workers.index(w)] = _Worker(context, repeat)
                        continue
                w.setting = None
            now = time.perf_counter()
            for i, w in enumerate(workers):
                limit = w.limit if w.setting is not None else None
                if limit is not None and now - w.started > limit:
                    w.kill()
                    setting = w.setting
                    if w.partial is not None:  # the timing runs finished, the memory run not
                        row = dict(w.partial, memory=f"memory run stopped at the time limit "
                                                     f"{limit:g} s")
                    else:  # skip what is at least as expensive
                        stopped.append(setting)
                        row = _empty_row(setting, "timeout", f"stopped at the time limit "
                                                             f"{limit:g} s", seconds=None)
                    finish(setting, row)
                    workers[i] = _Worker(context, repeat)
    finally:
        for w in workers:
            if w.setting is not None:
                w.kill()
            else:
                w.stop()
    return [done[s.key] for s in settings]


# ----------------------------------------------------------------------------- extrapolation
def _observed_order(n, v) -> float | None:
    """Order ``p`` with ``v(N) = v_inf + C N^-p`` through three points (None if there is none:
    differences of opposite sign, or not shrinking)."""
    d1, d2 = v[1] - v[0], v[2] - v[1]
    if d1 == 0.0 or d2 == 0.0 or d1 * d2 < 0.0 or abs(d2) >= abs(d1):
        return None
    ratio = d1 / d2
    h = [1.0 / float(k) for k in n]

    def f(p):
        return (h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p) - ratio

    lo, hi = 1e-3, 30.0
    if f(lo) > 0.0 or f(hi) < 0.0:
        return None
    for _ in range(200):  # bisection: f increases with p for h0 > h1 > h2
        mid = 0.5 * (lo + hi)
        if f(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _extrapolate(n0, v0, n1, v1, p) -> float:
    return v1 + (v1 - v0) / ((float(n1) / float(n0)) ** p - 1.0)


def richardson(n, values, order: float | None = None) -> dict:
    """Richardson extrapolation to ``N -> infinity`` of ``values`` on grids ``n``.

    With ``v(N) = v_inf + C N^-p``, the last two grids give
    ``v_inf = v_2 + (v_2 - v_1) / ((N_2/N_1)^p - 1)``.

    Parameters
    ----------
    n, values : grid sizes and values (at least two; sorted by ``n`` here).
    order : the assumed order ``p``; None uses the order observed on the last three grids
        (1 if there is none).

    Returns
    -------
    dict with

    * ``value`` (the extrapolate ``R``), ``finest``, ``differences`` (between successive grids);
    * ``order_assumed``, ``order_observed`` (on the last three grids; None without three grids or
      without a monotone, shrinking sequence there), ``order_observed_before`` (on the three
      grids before, if there are four), ``order_used``;
    * ``monotone`` (every difference of the same sign; None with two grids);
    * ``difference_of_extrapolations``: ``|R - R_before|``, ``R_before`` the extrapolation one
      grid coarser (with the order used, or with ``order_observed_before`` when the order is
      observed: the extrapolation through the three grids the order came from is exact there,
      so that difference would be 0 by construction); None where it cannot be formed;
    * ``finest_minus_extrapolate`` ``|v_finest - R|``; ``error_estimate`` the larger of the two;
    * ``trusted``: three grids or more, monotone, an observed order within 50 % of the order
      used, and, for an observed order, confirmed by the grids before (four grids).
    """
    pairs = sorted(zip((int(k) for k in n), (float(v) for v in values)))
    if len(pairs) < 2 or len({k for k, _ in pairs}) != len(pairs):
        raise ParameterError("`n` must hold at least two distinct grid sizes")
    if not all(math.isfinite(v) for _, v in pairs):
        raise ParameterError("`values` must be finite")
    ns, vs = [k for k, _ in pairs], [v for _, v in pairs]
    diffs = [b - a for a, b in itertools.pairwise(vs)]
    observed = _observed_order(ns[-3:], vs[-3:]) if len(ns) >= 3 else None
    before = _observed_order(ns[-4:-1], vs[-4:-1]) if len(ns) >= 4 else None
    monotone = None
    if len(ns) >= 3:
        monotone = bool(all(d > 0.0 for d in diffs) or all(d < 0.0 for d in diffs)
                        or all(d == 0.0 for d in diffs))
    used = order if order is not None else (observed if observed is not None else 1.0)
    value = _extrapolate(ns[-2], vs[-2], ns[-1], vs[-1], used)
    previous = None
    if order is not None and len(ns) >= 3:
        previous = _extrapolate(ns[-3], vs[-3], ns[-2], vs[-2], used)
    elif order is None and before is not None:
        previous = _extrapolate(ns[-3], vs[-3], ns[-2], vs[-2], before)
    two = None if previous is None else abs(value - previous)
    fine = abs(vs[-1] - value)
    trusted = bool(len(ns) >= 3 and monotone and observed is not None
                   and abs(observed - used) <= 0.5 * used
                   and (order is not None or (before is not None
                                              and abs(before - observed) <= 0.5 * observed)))
    return {"n": ns, "values": vs, "differences": diffs, "value": value, "finest": vs[-1],
            "order_assumed": order, "order_observed": observed, "order_observed_before": before,
            "order_used": used, "monotone": monotone, "difference_of_extrapolations": two,
            "finest_minus_extrapolate": fine, "error_estimate": max(fine, two or 0.0),
            "trusted": trusted}


# ----------------------------------------------------------------------------- Pareto front
def pareto_front(points) -> list[int]:
    """Indices of the non-dominated points of ``[(cost, error), ...]`` (both minimised),
    sorted by cost.

    A point is dominated if another is no worse in both and better in one; equal points do not
    dominate each other. Points with a non-finite coordinate are ignored.
    """
    pts = [(float(x), float(y), i) for i, (x, y) in enumerate(points)
           if math.isfinite(float(x)) and math.isfinite(float(y))]
    pts.sort()
    front, best_before = [], math.inf  # smallest error among strictly cheaper points
    k = 0
    while k < len(pts):
        j = k
        while j < len(pts) and pts[j][0] == pts[k][0]:
            j += 1
        group_best = pts[k][1]  # sorted by (cost, error): the first of a cost group is its best
        if group_best < best_before:
            front += [i for x, y, i in pts[k:j] if y == group_best]
        best_before = min(best_before, group_best)
        k = j
    return front


# ----------------------------------------------------------------------------- analysis
def _find(rows, workload, side, n, method, rtol):
    for r in rows:
        if (r["workload"], r["side"], r["n"], r["method"], r["rtol"]) == \
                (workload, side, n, method, rtol):
            return r
    return None


def _value(row, quantity):
    if row is None or row["status"] != "ok":
        return None
    return row["values"].get(quantity)


def analyse(rows: list[dict], grid) -> dict:
    """References, errors and Pareto fronts of measured rows (the rows gain ``errors`` and
    ``on_front``); returns ``{"references", "fronts"}``."""
    spec = _grid_spec(grid)
    references, fronts = [], {}
    for workload, w in spec["workloads"].items():
        for quantity in QUANTITIES[workload]:
            side = quantity[3:] if workload == "boundary" else ""
            if workload == "boundary" and side not in w.get("sides", ()):
                continue
            ref_method = "continuation" if workload == "continuation" else REFERENCE_METHOD
            ref_rtol = float(w["ref_rtol"])
            ladder = [(n, _value(_find(rows, workload, side, n, ref_method, ref_rtol), quantity))
                      for n in w["ref_n"]]
            ladder = [(n, v) for n, v in ladder if v is not None]
            entry = {"workload": workload, "quantity": quantity, "method": ref_method,
                     "rtol": ref_rtol, "ladder_n": list(w["ref_n"])}
            if workload == "continuation":  # sigma* = 0: the fold is the analytic line
                from analysis.phase.boundary import BoundaryProblem

                exact = BoundaryProblem(chi=BOUNDARY_CHI, sigma=0.0).analytic()[0]
                entry.update({"kind": "analytic", "value": exact, "error_estimate": 0.0,
                              "trusted": True})
                if len(ladder) >= 2:
                    entry["richardson"] = richardson(*zip(*ladder), order=None)
            elif len(ladder) >= 2:
                entry.update({"kind": "richardson",
                              **richardson(*zip(*ladder), order=ASSUMED_ORDER[quantity])})
                if workload in ("fig6", "fig6-core"):  # does the resorbed centre move with N?
                    entry["core_radius_on_ladder"] = [
                        _find(rows, workload, side, n, ref_method, ref_rtol).get("extra", {})
                        .get("resorbed_core_radius") for n, _ in ladder]
                if workload == "boundary":  # a bisection knows its point to its bracket only
                    half = max(_find(rows, workload, side, n, ref_method, ref_rtol)["extra"]
                               ["bracket_half_width"] for n, _ in ladder)
                    entry["bisection_resolution"] = half
                    entry["error_estimate"] = max(entry["error_estimate"], half)
            else:
                entry.update({"kind": "none", "value": None, "error_estimate": None,
                              "trusted": False,
                              "message": f"fewer than two ladder grids finished: {ladder}"})
            references.append(entry)
            reference = entry["value"]
            mine = [r for r in rows if r["workload"] == workload and r["side"] == side]
            for r in mine:
                v = _value(r, quantity)
                grid_row = _find(rows, workload, side, r["n"], ref_method, ref_rtol)
                tight = [x for x in mine if x["n"] == r["n"] and x["method"] == ref_method
                         and x["rtol"] <= ref_rtol and _value(x, quantity) is not None]
                tight = min(tight, key=lambda x: x["rtol"]) if tight else None
                g = _value(grid_row, quantity)
                t = _value(tight, quantity)
                r.setdefault("errors", {})[quantity] = {
                    "total": None if v is None or reference is None else abs(v - reference),
                    "grid": None if g is None or reference is None else abs(g - reference),
                    "integration": None if v is None or t is None else abs(v - t),
                    "integration_reference_rtol": None if tight is None else tight["rtol"]}
            candidates = [r for r in mine if r["seconds"] is not None
                          and r["errors"][quantity]["total"] is not None]
            points = [(r["seconds"], r["errors"][quantity]["total"]) for r in candidates]
            on_front = [candidates[i] for i in pareto_front(points)]
            for r in on_front:
                r.setdefault("on_front", []).append(quantity)
            fronts[f"{workload}:{quantity}"] = [
                {"n": r["n"], "method": r["method"], "rtol": r["rtol"], "seconds": r["seconds"],
                 "error": r["errors"][quantity]["total"]} for r in on_front]
    return {"references": references, "fronts": fronts}


#: error targets of the presets (absolute), and the front each is chosen on
PRESET_TARGETS = {"fast": 1e-3, "default": 1e-5, "accurate": 1e-7}


def presets(payload: dict, front: str = "fig6-core:volume_ratio") -> dict:
    """The cheapest setting on ``front`` meeting each target of :data:`PRESET_TARGETS` (None if
    none does, or if the target is below the reference's own error estimate)."""
    points = payload["fronts"].get(front, [])
    workload, quantity = front.split(":")
    ref = next((r for r in payload["references"]
                if r["workload"] == workload and r["quantity"] == quantity), None)
    floor = 0.0 if ref is None or ref.get("error_estimate") is None else ref["error_estimate"]
    out = {}
    for name, target in PRESET_TARGETS.items():
        ok = [p for p in points if p["error"] <= target]
        out[name] = dict(min(ok, key=lambda p: p["seconds"]), target=target,
                         resolvable=target >= floor) if ok else None
    return {"front": front, "reference_error_estimate": floor, "presets": out}


def _notes(payload: dict) -> list[str]:
    notes = []
    for ref in payload["references"]:
        name = f"{ref['workload']}:{ref['quantity']}"
        if ref["kind"] == "richardson":
            order = ref["order_observed"]
            text = (f"{name}: extrapolated {ref['value']:.10g} from N = {ref['n']} (order used "
                    f"{ref['order_used']:g}, observed "
                    f"{'none' if order is None else format(order, '.3g')}), error estimate "
                    f"{ref['error_estimate']:.2e}")
            radii = ref.get("core_radius_on_ladder")
            if radii and None not in radii and len(set(radii)) > 1:
                text += (f"; the resorbed core's initial radius changes along the ladder "
                         f"({', '.join(format(r, '.4g') for r in radii)}): the centre depends "
                         f"on N")
            if "bisection_resolution" in ref:
                text += (f" (including the bisection's half bracket "
                         f"{ref['bisection_resolution']:.1e})")
            if not ref["trusted"]:
                diffs = ", ".join(format(d, ".2e") for d in ref["differences"])
                why = (f"the differences change sign (non-monotone: {diffs})"
                       if ref["monotone"] is False
                       else "fewer than three grids" if ref["monotone"] is None
                       else f"the differences do not shrink ({diffs})" if order is None
                       else "the observed order is not confirmed by the grids before"
                       if ref["order_assumed"] is None
                       else "the observed order differs from the one used")
                text += f"; NOT TRUSTWORTHY: {why}"
            notes.append(text)
    lingering = [r for r in payload["rows"] if r["status"] == "ok" and r["outcome"] == "undecided"]
    if lingering:
        notes.append("ran to t_end without meeting the steady-state test (rates left above the "
                     "threshold by the integrator; final values used as they are): "
                     + "; ".join(f"N={r['n']} {r['method']} rtol={r['rtol']:g} "
                                 f"({r['workload']}, {_num(r['seconds'])} s)" for r in lingering))
    bad = [r for r in payload["rows"] if r["status"] != "ok" and r["role"] != "status"]
    for r in bad:
        outcome = "" if r["outcome"] is None else f" ({r['outcome']})"
        notes.append(f"problem: {Setting(**_setting_fields(r)).label()}: {r['status']}"
                     f"{outcome}: {r['reason']}")
    return notes


def _setting_fields(row: dict) -> dict:
    return {k: row[k] for k in ("workload", "n", "method", "rtol", "side", "tol", "role")}


def tradeoff(grid="quick", *, jobs: int = 1, repeat: int | None = None, timeout=None,
             workloads=None, checkpoint=None, progress=None) -> dict:
    """Run a grid and return everything as plain data (the ``--json`` payload).

    Parameters
    ----------
    grid : a name of :data:`GRIDS` or a dict of the same form.
    jobs : worker processes.
    repeat : timed runs of a cheap setting (default: the grid's).
    timeout : time limit per setting in seconds for every workload (default: the grid's).
    workloads : only these workloads of the grid.
    checkpoint, progress : see :func:`run_settings`.
    """
    spec = dict(_grid_spec(grid))
    name = grid if isinstance(grid, str) else "custom"
    if workloads is not None:
        unknown = set(workloads) - set(spec["workloads"])
        if unknown:
            raise ParameterError(f"`workloads` not in the grid: {', '.join(sorted(unknown))}")
        spec["workloads"] = {k: v for k, v in spec["workloads"].items() if k in workloads}
    repeat = spec.get("repeat", 3) if repeat is None else check_int("repeat", repeat, lower=1)
    limits = {k: (v.get("timeout") if timeout is None else
                  check_real("timeout", timeout, lower=0.0, lower_open=True))
              for k, v in spec["workloads"].items()}
    start = time.perf_counter()
    load_before = _load()
    settings = settings_of(spec)
    rows = run_settings(settings, repeat=repeat, jobs=jobs, timeouts=limits,
                        checkpoint=checkpoint, progress=progress)
    payload = _payload(name, spec, rows, repeat=repeat, jobs=jobs, timeouts=limits,
                       seconds=time.perf_counter() - start)
    payload["load_average"] = {"before": load_before, "after": _load()}
    return payload


def _load() -> list[float] | None:
    """1, 5 and 15 minute load averages (other work on the machine slows the timings)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def _payload(name, spec, rows, *, repeat, jobs, timeouts, seconds) -> dict:
    analysis = analyse(rows, spec)
    payload = {"grid": name, "spec": _plain(spec), "repeat": repeat, "jobs": jobs,
               "timeouts": timeouts, "cpu_count": os.cpu_count(),
               "timing": "median of time.perf_counter over repeats (1 s/5 s rule), "
                         "single-threaded BLAS per worker",
               "memory": "tracemalloc peak of one extra run (Python and numpy allocations)",
               "error": "absolute", "rows": rows, **analysis, "seconds": seconds}
    payload["presets"] = {k: presets(payload, k) for k in
                          ("fig6-core:volume_ratio", "fig6:hoop_stress_edge")
                          if k in payload["fronts"]}
    payload["notes"] = _notes(payload)
    return payload


def from_rows(rows: list[dict], grid) -> dict:
    """The payload of already measured rows (a checkpoint file's, say) for ``grid``."""
    spec = _grid_spec(grid)
    wanted = {s.key for s in settings_of(spec)}
    rows = [dict(r) for r in rows if (r["workload"], r["side"], r["n"], r["method"],
                                      float(r["rtol"])) in wanted]
    for r in rows:
        r.pop("errors", None)
        r.pop("on_front", None)
    return _payload(grid if isinstance(grid, str) else "custom", spec, rows,
                    repeat=spec.get("repeat"), jobs=None,
                    timeouts={k: v.get("timeout") for k, v in spec["workloads"].items()},
                    seconds=None)


def _plain(obj):
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


# ----------------------------------------------------------------------------- rendering
def _num(value, fmt=".3g") -> str:
    if value is None:
        return "–"
    if isinstance(value, float) and value == 0.0:
        return "0"
    return format(value, fmt)


def _mib(value) -> str:
    return "–" if value is None else f"{value / 2**20:.2f}"


def to_markdown(payload: dict) -> str:
    """The payload as Markdown: references, one table per workload, fronts, presets, notes."""
    out = [f"# Accuracy/cost trade-off of the spheroid solver (grid `{payload['grid']}`)", ""]
    seconds = payload.get("seconds")
    load = payload.get("load_average") or {}
    out.append(f"Total wall time {_num(seconds, '.4g')} s with {payload.get('jobs')} worker(s) "
               f"on {payload.get('cpu_count')} CPUs (load average before {load.get('before')}, "
               f"after {load.get('after')}). Times: {payload['timing']}. Memory: "
               f"{payload['memory']}. Errors are absolute; `atol = 1e-3 rtol`. For "
               f"`continuation` the tolerance column is the fold tolerance `tol_mu`.")
    out += ["", ("## References (Richardson extrapolation in N of BDF-DAE at the reference "
                 "tolerance)"), "",
            ("| workload | quantity | ladder N | ladder values | order used / observed | "
             "monotone | reference | diff. of two extrapolations | finest - reference | "
             "trusted |"),
            "|---|---|---|---|---|---|---|---|---|---|"]
    for ref in payload["references"]:
        if ref["kind"] == "richardson":
            out.append(
                f"| {ref['workload']} | {ref['quantity']} | {ref['n']} | "
                f"{', '.join(format(v, '.10g') for v in ref['values'])} | "
                f"{_num(ref['order_used'])} / {_num(ref['order_observed'])} | "
                f"{ref['monotone']} | {ref['value']:.10g} | "
                f"{_num(ref['difference_of_extrapolations'], '.2e')} | "
                f"{_num(ref['finest_minus_extrapolate'], '.2e')} | {ref['trusted']} |")
        elif ref["kind"] == "analytic":
            out.append(f"| {ref['workload']} | {ref['quantity']} | {ref['ladder_n']} | – | – | "
                       f"– | {ref['value']:.12g} (analytic, sigma*=0) | – | – | True |")
        else:
            out.append(f"| {ref['workload']} | {ref['quantity']} | {ref['ladder_n']} | – | – | "
                       f"– | none: {ref['message']} | – | – | False |")
    by_workload: dict[str, list] = {}
    for r in payload["rows"]:
        by_workload.setdefault(r["workload"], []).append(r)
    for workload, rows in by_workload.items():
        rows = sorted(rows, key=lambda r: (r["side"], r["n"], r["method"], -r["rtol"]))
        out += ["", f"## {workload}", ""]
        if workload == "continuation-sigma":
            out += [(f"What `continuation_point` reports at sigma* = {BOUNDARY_SIGMA}, "
                     f"chi = {BOUNDARY_CHI} (no boundary value: the centre is singular or the "
                     "first fold is local)."), "",
                    "| N | status | seconds | message |", "|---|---|---|---|"]
            for r in rows:
                out.append(f"| {r['n']} | {r['outcome']} | {_num(r['seconds'])} | "
                           f"{(r['reason'] or '').replace('|', '/')[:160]} |")
            continue
        quantities = QUANTITIES[workload]
        if workload == "boundary":
            quantities = tuple(f"mu_{s}" for s in sorted({r["side"] for r in rows}))
        head = "| side | N | method | tol | status | outcome | s | reps | MiB | nfev | info |"
        rule = "|---|---|---|---|---|---|---|---|---|---|---|"
        for q in quantities:
            head += f" {q} | err total | err grid | err integ |"
            rule += "---|---|---|---|"
        out += [head + " front |", rule + "---|"]
        for r in rows:
            line = (f"| {r['side'] or '–'} | {r['n']} | {r['method']} | {r['rtol']:g} | "
                    f"{r['status']}{'' if r['role'] == 'grid' else ' (ref)'} | "
                    f"{r['outcome'] or '–'} | {_num(r['seconds'])} | {r['repeats']} | "
                    f"{_mib(r['peak_bytes'])} | {_num(r['nfev'], 'd')} | {_info(r)} |")
            for q in quantities:
                e = r.get("errors", {}).get(q)
                if e is None:
                    line += " | | | |"
                    continue
                line += (f" {_num(r['values'].get(q), '.10g')} | {_num(e['total'], '.2e')} | "
                         f"{_num(e['grid'], '.2e')} | {_num(e['integration'], '.2e')} |")
            line += f" {', '.join(r.get('on_front', [])) or ''} |"
            out.append(line)
    out += ["", "## Pareto fronts (time against total error)", ""]
    for key, front in payload["fronts"].items():
        items = "; ".join(f"N={p['n']} {p['method']} {p['rtol']:g}: {p['seconds']:.3g} s, "
                          f"{p['error']:.2e}" for p in front)
        out.append(f"* `{key}`: {items or 'empty'}")
    if payload.get("presets"):
        out += ["", "## Presets (cheapest setting on the front meeting the target)", ""]
        for key, pre in payload["presets"].items():
            out.append(f"* on `{key}` (reference error estimate "
                       f"{pre['reference_error_estimate']:.1e}):")
            for name, p in pre["presets"].items():
                target = PRESET_TARGETS[name]
                if p is None:
                    out.append(f"  * {name} (error <= {target:g}): no setting")
                else:
                    flag = "" if p["resolvable"] else " (below the reference's resolution)"
                    out.append(f"  * {name} (error <= {target:g}): N={p['n']} {p['method']} "
                               f"rtol={p['rtol']:g}: {p['seconds']:.3g} s, error "
                               f"{p['error']:.2e}{flag}")
    if payload.get("notes"):
        out += ["", "## Notes and problems", ""] + [f"* {n}" for n in payload["notes"]]
    return "\n".join(out) + "\n"


def _info(row: dict) -> str:
    """Workload-specific evidence: resorbed core cells, bisection runs and half bracket,
    continuation Newton iterations."""
    extra = row.get("extra") or {}
    if row["workload"] in ("fig6", "fig6-core") and "resorbed_cells" in extra:
        return f"core {extra['resorbed_cells']} cells"
    if row["workload"] == "boundary" and "runs" in extra:
        return f"{extra['runs']} runs, ±{_num(extra['bracket_half_width'], '.1e')}"
    if row["workload"] == "continuation" and "newton_iterations" in extra:
        return f"{extra['newton_iterations']} Newton"
    return ""


_MARKERS = {"BDF-DAE": "o", "BDF": "s", "Radau": "D", "LSODA": "^", "RK45": "v", "DOP853": "P",
            "RK23": "X", "continuation": "o"}


def plot(payload: dict, axes=None):
    """Total error against wall time, one panel per workload and quantity, the Pareto front
    marked (black line, ringed points); returns the array of Axes."""
    import matplotlib.pyplot as plt

    keys = [k for k in payload["fronts"]]
    if axes is None:
        ncols = min(3, max(len(keys), 1))
        nrows = max(1, math.ceil(len(keys) / ncols))
        _, axes = plt.subplots(nrows, ncols, figsize=(4.3 * ncols, 3.4 * nrows),
                               constrained_layout=True, squeeze=False)
    from matplotlib.ticker import NullFormatter

    axes = np.asarray(axes).ravel()
    floor = 1e-17  # an error of exactly 0 (a setting that is its own reference) is drawn here
    refs = {(r["workload"], r["quantity"]): r for r in payload["references"]}
    for ax, key in zip(axes, keys):
        workload, quantity = key.split(":")
        side = quantity[3:] if workload == "boundary" else ""
        rows = [r for r in payload["rows"] if r["workload"] == workload and r["side"] == side
                and r["seconds"] is not None and r.get("errors", {}).get(quantity, {})
                .get("total") is not None]
        methods = sorted({r["method"] for r in rows}, key=list(_MARKERS).index)
        colors = plt.cm.tab10(np.linspace(0, 1, 10))
        for i, method in enumerate(methods):
            mine = [r for r in rows if r["method"] == method]
            x = [r["seconds"] for r in mine]
            y = [max(r["errors"][quantity]["total"], floor) for r in mine]
            size = [12 + 10 * math.log2(r["n"] / 12 + 1) for r in mine]
            ax.scatter(x, y, s=size, marker=_MARKERS.get(method, "o"), color=colors[i % 10],
                       alpha=0.75, label=method, lw=0)
        front = payload["fronts"][key]
        if front:
            fx = [p["seconds"] for p in front]
            fy = [max(p["error"], floor) for p in front]
            ax.step(fx, fy, where="post", color="k", lw=0.9)
            ax.scatter(fx, fy, s=60, facecolors="none", edgecolors="k", lw=1.0,
                       label="Pareto front")
        ref = refs.get((workload, quantity))
        if ref is not None and ref.get("error_estimate"):
            ax.axhline(ref["error_estimate"], color="0.5", ls=":", lw=0.9,
                       label="reference error estimate")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())
        if any(r["errors"][quantity]["total"] == 0.0 for r in rows):
            ax.text(0.02, 0.02, "error 0 drawn at 1e-17", transform=ax.transAxes, fontsize=6)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel(f"|error| of {quantity}")
        trust = "" if ref is None or ref.get("trusted") else " (reference NOT trustworthy)"
        model = {"fig6": "Fig. 6, paper model", "fig6-core": "Fig. 6, core_radius 0.1",
                 "boundary": f"sigma*={BOUNDARY_SIGMA} bisection",
                 "continuation": "sigma*=0 continuation"}.get(workload, workload)
        ax.set_title(f"{model}: {quantity}{trust}", fontsize=8)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, loc="best")
    for ax in axes[len(keys):]:
        ax.set_visible(False)
    return axes


def _main_progress(line: str) -> None:  # pragma: no cover - used by the command line
    print(line, file=sys.stderr, flush=True)
