"""Measuring one setting: the workloads, wall time, peak memory and evaluations.

The workloads of :data:`analysis.studies.WORKLOADS`: ``fig6`` (the Fig. 6 trajectory,
:data:`spheroid.model.scenarios.FIG6`, the paper's model from ``g0 = 1``), ``fig6-core`` (the
same with the regularised centre, :data:`spheroid.model.scenarios.FIG6_CORE`), ``boundary`` (one
boundary point by bisection, :func:`analysis.phase.boundary.find_boundary`), ``continuation``
(the ``sigma* = 0`` collapse fold, :func:`analysis.phase.fold.collapse_fold`) and
``continuation-sigma`` (its status at the Fig. 6 ``sigma*``). Their quantities:
docs/tradeoff.md, "The workloads".

:func:`measure` times a setting (``time.perf_counter``, repeated by :func:`repeats_after`),
takes the ``tracemalloc`` peak of one extra run and counts right-hand-side evaluations
(``run.stats.nfev``, summed by an observer of ``simulate``); ``atol = 1e-3 rtol`` throughout.
What each of these counts and why: docs/tradeoff.md, "How things are measured".
"""

from __future__ import annotations

import contextlib
import statistics
import time
import tracemalloc
from dataclasses import dataclass, replace

from spheroid.model.scenarios import FIG6, FIG6_CORE
from symbolic.errors import ParameterError, check_int

from .grid import BOUNDARY_CHI, BOUNDARY_SIGMA, Setting
from .records import Measurement, finite_or_none

__all__ = ["MeasureTask", "RunResult", "measure", "measure_task", "repeats_after", "warm_up"]


@dataclass(frozen=True)
class RunResult:
    """One run of a workload: the values of its quantities, whether it ended as expected
    (``ok``), what it reported, its evaluations and workload-specific evidence."""

    values: dict
    ok: bool
    outcome: str | None
    reason: str | None
    nfev: int | None
    steps: int | None
    extra: dict


@dataclass
class _RunCount:
    runs: int = 0
    nfev: int = 0
    steps: int = 0
    largest: tuple | None = None  # (args, kwargs) of the costliest simulate call
    largest_nfev: int = -1


@contextlib.contextmanager
def _counting_runs():
    """Count the runs of a bisection or continuation inside the block, with their evaluations
    and steps, and remember the call of the costliest (:mod:`spheroid.integrate.observers`)."""
    from spheroid.integrate.observers import observe_runs

    record = _RunCount()

    def count(run, call):
        record.runs += 1
        record.nfev += run.stats.nfev
        record.steps += run.stats.steps
        if run.stats.nfev > record.largest_nfev:
            params = call.pop("params")
            record.largest_nfev, record.largest = run.stats.nfev, ((params,), call)

    with observe_runs(count):
        yield record


def _fig6(setting: Setting) -> RunResult:
    from spheroid.solver import simulate

    scenario = FIG6_CORE if setting.workload == "fig6-core" else FIG6
    run = simulate(scenario.params, n=setting.n, t_end=scenario.t_end,
                   g0=1.0, method=setting.method, rtol=setting.rtol, atol=setting.atol,
                   max_records=4)
    final = run.profiles()
    steady = run.outcome == "size_control"
    near_steady = run.outcome == "undecided" and "end time" in run.reason
    return RunResult({"volume_ratio": float(run.volume_ratio[-1]),
                      "hoop_stress_edge": final.hoop_stress_edge},
                     steady or near_steady, run.outcome, run.reason, run.stats.nfev,
                     run.stats.steps,
                     {"t_final": run.t_final, "resorbed_cells": final.resorbed_cells,
                      "resorbed_core_radius": final.resorbed_core_radius,
                      "fallback_at": run.stats.fallback_at})


def _boundary(setting: Setting) -> tuple[RunResult, _RunCount]:
    from analysis.phase.boundary import BoundaryProblem, find_boundary

    problem = BoundaryProblem.of(chi=BOUNDARY_CHI, sigma=BOUNDARY_SIGMA, n=setting.n,
                              method=setting.method, rtol=setting.rtol, atol=setting.atol)
    with _counting_runs() as counted:
        point = find_boundary(problem, setting.side, tol=setting.tol)
    lo, hi = point.bracket
    half = None if lo is None or point.status != "converged" else 0.5 * (hi - lo)
    return (RunResult({f"mu_{setting.side}": point.mu}, point.status == "converged",
                      point.status, point.reason, counted.nfev, counted.steps,
                      {"runs": point.runs, "bracket": list(point.bracket),
                       "bracket_half_width": half,
                       "upper_resorbed_fraction": point.upper_resorbed_fraction}),
            counted)


def _continuation(setting: Setting) -> RunResult:
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.fold import collapse_fold

    problem = BoundaryProblem.of(chi=BOUNDARY_CHI, sigma=0.0, n=setting.n)
    lower, upper = problem.analytic()
    mu_start = lower + 0.5 * (upper - lower)  # as analysis.phase.continuation.continuation_point
    with _counting_runs() as counted:
        result = collapse_fold(problem.params_at(mu_start), setting.n, g0=problem.g0,
                               mu_start=mu_start, tol_mu=setting.rtol)
    return RunResult({"mu_fold": result.mu_collapse if result.found else None},
                     bool(result.found), result.status, result.message, counted.nfev,
                     counted.steps,
                     {"kind": result.kind, "analytic": lower,
                      "newton_iterations": sum(b.newton_iterations for b in result.branches),
                      "factorizations": sum(b.factorizations for b in result.branches)})


def _continuation_sigma(setting: Setting) -> RunResult:
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.continuation import continuation_point

    point = continuation_point(BoundaryProblem.of(chi=BOUNDARY_CHI, sigma=BOUNDARY_SIGMA,
                                               n=setting.n))
    return RunResult({}, True, point["status"], point["message"], None, None,
                     {"kind": point["kind"], "mu_collapse": point["mu_collapse"],
                      "mu_first_fold": point["mu_first_fold"]})


def _once(setting: Setting) -> tuple[RunResult, _RunCount | None]:
    """One run of the setting, and what a memory run of a bisection needs."""
    if setting.workload in ("fig6", "fig6-core"):
        return _fig6(setting), None
    if setting.workload == "boundary":
        return _boundary(setting)
    if setting.workload == "continuation":
        return _continuation(setting), None
    if setting.workload == "continuation-sigma":
        return _continuation_sigma(setting), None
    raise ParameterError(f"unknown workload {setting.workload!r}")


def repeats_after(first_seconds: float, repeat: int) -> int:
    """How many timed runs in all, given the first run's time (fewer for expensive settings)."""
    if first_seconds < 1.0:
        return repeat
    if first_seconds < 5.0:
        return min(3, repeat)
    return 1


def _peak_bytes(setting: Setting, counted: _RunCount | None) -> int:
    tracemalloc.start()
    try:
        if setting.workload == "boundary" and counted is not None and counted.largest:
            from spheroid.solver import simulate

            args, kwargs = counted.largest
            simulate(*args, **kwargs)
        else:
            _once(setting)
        return int(tracemalloc.get_traced_memory()[1])
    finally:
        tracemalloc.stop()


def measure(setting: Setting, *, repeat: int = 3, memory: bool | None = None,
            memory_budget: float | None = None, report_timing=None) -> Measurement:
    """Measure one setting in this process.

    Parameters
    ----------
    setting : the setting.
    repeat : timed runs for a cheap setting (see :func:`repeats_after`).
    memory : make the tracemalloc run (default: for ``role == "grid"`` only).
    memory_budget : skip the tracemalloc run (which costs several runs) when the first timed run
        took longer than this many seconds (None: never skip).
    report_timing : optional callable receiving the measurement before the memory run, so
        that a caller that stops a slow memory run keeps the timing.

    Returns
    -------
    Measurement
    """
    repeat = check_int("repeat", repeat, lower=1)
    memory = setting.role == "grid" if memory is None else memory
    seconds = []
    start = time.perf_counter()
    result, counted = _once(setting)
    seconds.append(time.perf_counter() - start)
    total = 1 if setting.role != "grid" else repeats_after(seconds[0], repeat)
    for _ in range(total - 1):
        start = time.perf_counter()
        _once(setting)
        seconds.append(time.perf_counter() - start)
    row = Measurement(setting, "ok" if result.ok else "failed", outcome=result.outcome,
                      reason=result.reason, seconds=statistics.median(seconds),
                      seconds_runs=tuple(seconds), repeats=len(seconds),
                      memory="tracemalloc peak" if memory else "not measured",
                      nfev=result.nfev, steps=result.steps,
                      values={k: finite_or_none(v) for k, v in result.values.items()},
                      extra=result.extra)
    if memory and memory_budget is not None and seconds[0] > memory_budget:
        memory = False
        row = replace(row, memory=f"not measured: one run took {seconds[0]:.3g} s, over the "
                                  f"budget {memory_budget:g} s of a tracemalloc run")
    if memory:
        if report_timing is not None:
            report_timing(row)
        row = replace(row, peak_bytes=_peak_bytes(setting, counted))
        if setting.workload == "boundary":
            row = replace(row, memory="tracemalloc peak of the bisection's most expensive run")
    return row


@dataclass(frozen=True)
class MeasureTask:
    """A setting to measure in a worker, with its time limit (seconds, or None)."""

    setting: Setting
    limit: float | None


def measure_task(task: MeasureTask, report, *, repeat: int) -> Measurement:
    """:func:`measure` as a task of :func:`analysis.runtime.parallel.run_with_time_limits`: the
    timing is reported before the memory run, and a tracemalloc run, which costs several runs,
    is not made if one run took over a quarter of the time limit (it would be stopped, and the
    time spent lost)."""
    budget = None if task.limit is None else task.limit / 4
    return measure(task.setting, repeat=repeat, memory_budget=budget, report_timing=report)


def warm_up() -> None:
    """A short run, so that imports and lazily built kernels are not in the first timing."""
    from spheroid.solver import simulate

    simulate(n=8, t_end=1.0, max_records=2)
