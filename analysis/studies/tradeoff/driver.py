"""Running a grid: the order of the settings, time limits and skips, the checkpoint, and the
payload.

Each setting runs in a worker process of
:func:`analysis.runtime.parallel.run_with_time_limits` (spawned, warmed up, single-threaded
BLAS) under its time limit; a setting over the limit is stopped, and the settings of the same
integrator that are at least as expensive (larger ``N``, tighter tolerance) are skipped. The
settings of the reference integrator run first, so a partial run already has every reference,
and small grids before large ones. Finished rows can be appended to a JSON-lines checkpoint that
a later run resumes from, and :func:`from_rows` renders such a file without running anything.
"""

from __future__ import annotations

import functools
import json
import os
import time
from dataclasses import replace

from analysis.runtime.parallel import run_with_time_limits
from symbolic.errors import ParameterError, check_int, check_real
from symbolic.files import append_text

from .evaluate import PRESET_FRONTS, analyse, presets
from .grid import REFERENCE_METHOD, Setting, grid_spec, plain_spec, settings_of
from .measure import MeasureTask, measure_task, warm_up
from .records import Measurement, Payload
from .report import notes

__all__ = ["from_rows", "run_settings", "tradeoff"]

#: what the payload says about how times, memory and errors are measured
TIMING = "median of time.perf_counter over repeats (1 s/5 s rule), single-threaded BLAS per worker"
MEMORY = "tracemalloc peak of one extra run (Python and numpy allocations)"
#: among settings of equal N: the long bisections first
_PRIORITY = {"boundary": 0, "fig6": 1, "continuation": 2, "continuation-sigma": 3, "fig6-core": 4}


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


def read_checkpoint(path, settings) -> dict[tuple, Measurement]:
    """The rows of a JSON-lines checkpoint that belong to ``settings``, by setting key."""
    wanted = {s.key for s in settings}
    done = {}
    if path is not None and os.path.exists(path):
        with open(path) as handle:
            for line in handle:
                if line.strip():
                    row = Measurement.from_dict(json.loads(line))
                    if row.setting.key in wanted:
                        done[row.setting.key] = row
    return done


def run_settings(settings, *, repeat: int = 3, jobs: int = 1, timeouts=None,
                 checkpoint=None, progress=None) -> list[Measurement]:
    """Measure every setting in worker processes; rows in the order of ``settings``.

    Parameters
    ----------
    settings : list of :class:`~analysis.studies.tradeoff.grid.Setting`.
    repeat : see :func:`~analysis.studies.tradeoff.measure.measure`.
    jobs : worker processes (each single-threaded BLAS).
    timeouts : ``{workload: seconds}`` time limit per setting (missing or None: none; a dict
        ``{method: seconds, "*": seconds}`` gives one per integrator). A setting over it
        is stopped (status ``"timeout"``, its timing kept if the timing runs had finished)
        and the settings it covers (same integrator, ``N`` no smaller, ``rtol`` no larger) are
        skipped (status ``"skipped"``).
    checkpoint : optional path of a JSON-lines file; finished rows are appended to it, and rows
        already in it are reused (an interrupted grid resumes).
    progress : optional callable receiving one line per finished setting.

    Returns
    -------
    list of Measurement
    """
    jobs = check_int("jobs", jobs, lower=1)
    timeouts = timeouts or {}
    settings = list(settings)
    done = read_checkpoint(checkpoint, settings)
    order = sorted((s for s in settings if s.key not in done),
                   key=lambda s: (s.method not in (REFERENCE_METHOD, "continuation"), s.n,
                                  _PRIORITY[s.workload], s.side, -s.rtol, s.method))
    stopped = [r.setting for r in done.values() if r.status == "timeout"]
    total, count = len(settings), len(done)

    def finish(row: Measurement) -> None:
        nonlocal count
        count += 1
        done[row.setting.key] = row
        if checkpoint is not None:
            # rewritten atomically: an interrupted append never leaves half a line
            append_text(checkpoint, json.dumps(row.to_dict(), allow_nan=False) + "\n")
        if progress is not None:
            seconds = "-" if row.seconds is None else f"{row.seconds:.3g} s"
            progress(f"[{count}/{total}] {row.setting.label()}: {row.status}, {seconds}"
                     f" (x{row.repeats})")

    def tasks():
        for setting in order:
            cover = _covered_by(setting, stopped)
            if cover is not None:
                finish(Measurement.empty(setting, "skipped",
                                         f"skipped: {cover.label()} timed out"))
            else:
                yield MeasureTask(setting, _limit(timeouts, setting))

    def on_outcome(task: MeasureTask, outcome) -> None:
        if outcome.status == "done":
            finish(outcome.result)
        elif outcome.status == "error":
            finish(Measurement.empty(task.setting, "error", outcome.message))
        elif outcome.result is not None:  # the timing runs finished, the memory run not
            finish(replace(outcome.result, memory=f"memory run {outcome.message}"))
        else:  # skip what is at least as expensive
            stopped.append(task.setting)
            finish(Measurement.empty(task.setting, "timeout", outcome.message))

    if order:
        run_with_time_limits(functools.partial(measure_task, repeat=repeat), tasks(),
                             jobs=min(jobs, len(order)), time_limit=lambda task: task.limit,
                             warm_up=warm_up, on_outcome=on_outcome)
    return [done[s.key] for s in settings]


def tradeoff(grid="quick", *, jobs: int = 1, repeat: int | None = None, timeout=None,
             workloads=None, checkpoint=None, progress=None) -> Payload:
    """Run a grid and return everything it measured and derived.

    Parameters
    ----------
    grid : a name of :data:`~analysis.studies.tradeoff.grid.GRIDS` or a dict of the same form.
    jobs : worker processes.
    repeat : timed runs of a cheap setting (default: the grid's).
    timeout : time limit per setting in seconds for every workload (default: the grid's).
    workloads : only these workloads of the grid.
    checkpoint, progress : see :func:`run_settings`.

    Returns
    -------
    Payload
        its :meth:`~analysis.studies.tradeoff.records.Payload.to_dict` is the ``--json``
        payload.
    """
    spec = dict(grid_spec(grid))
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
    rows = run_settings(settings_of(spec), repeat=repeat, jobs=jobs, timeouts=limits,
                        checkpoint=checkpoint, progress=progress)
    payload = _payload(name, spec, rows, repeat=repeat, jobs=jobs, timeouts=limits,
                       seconds=time.perf_counter() - start)
    return replace(payload, load_average={"before": load_before, "after": _load()})


def from_rows(rows, grid) -> Payload:
    """The payload of already measured rows (a checkpoint file's, say) for ``grid``.

    Parameters
    ----------
    rows : :class:`~analysis.studies.tradeoff.records.Measurement` or their plain-data form
        (the lines of a checkpoint); rows of settings not in the grid are left out, and errors
        and fronts are computed anew.
    grid : a name of :data:`~analysis.studies.tradeoff.grid.GRIDS` or a dict of that form.
    """
    spec = grid_spec(grid)
    wanted = {s.key for s in settings_of(spec)}
    rows = [r if isinstance(r, Measurement) else Measurement.from_dict(r) for r in rows]
    rows = [r.assessed({}, ()) for r in rows if r.setting.key in wanted]
    return _payload(grid if isinstance(grid, str) else "custom", spec, rows,
                    repeat=spec.get("repeat"), jobs=None,
                    timeouts={k: v.get("timeout") for k, v in spec["workloads"].items()},
                    seconds=None)


def _load() -> list[float] | None:
    """1, 5 and 15 minute load averages (other work on the machine slows the timings)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def _payload(name, spec, rows, *, repeat, jobs, timeouts, seconds) -> Payload:
    assessment = analyse(rows, spec)
    choices = {q: presets(assessment.references, assessment.fronts, q)
               for q in PRESET_FRONTS if q in assessment.fronts}
    payload = Payload(name, plain_spec(spec), repeat, jobs, timeouts, os.cpu_count(), TIMING,
                      MEMORY, "absolute", assessment.rows, assessment.references,
                      assessment.fronts, seconds, choices, ())
    return replace(payload, notes=tuple(notes(payload)))
