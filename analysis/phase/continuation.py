"""The collapse boundary as the fold of the stable steady-state branch (beyond the paper).

:func:`analysis.phase.fold.collapse_fold` simulates to a size-control steady state inside the analytic
interval and follows the branch of steady states downward in ``mu*`` by pseudo-arclength
continuation to the fold that ends it. This module runs it over ``chi`` (cached, in parallel) and
returns rows in the form of ``sizecontrol boundary``.

* ``sigma* = 0``: the fold is global and equals the analytic ``mu_collapse`` (tested).
* ``sigma* != 0``: the centre is singular (resorbed cells) and the first fold is *local* (one
  central cell collapses, the body goes on); the row reports ``status = "local_fold"`` and no
  ``mu_collapse``. With ``follow_front`` the front is followed fold by fold to the *quasi-static*
  collapse boundary (slowly decreasing ``mu*``), below the bisection's (a run from ``g0`` at
  fixed ``mu*``).
* The well-posed model (``growth_gradient > 0``): the steady start is Newton's method from
  ``g0`` (no run), the fold is solved directly, and one witness run from ``g0`` just below it
  must pass the fold's state and collapse completely (:mod:`analysis.phase.fold_curve`); over
  several monotone ``chi`` the folds are followed as one fold curve.
* The unbounded side has no fold (the branch's size diverges as ``mu*`` approaches
  ``mu_unbounded``): ``mu_unbounded`` is reported as None; use bisection.

Accuracy and timings against bisection (``kappa = 1``, ``p_ext = -1``, ``sizecontrol bench
continuation``): docs/numerics.md, "Steady-state continuation".
"""

from __future__ import annotations

import time

import numpy as np

from analysis.phase.boundary import BoundaryProblem
from analysis.phase.fold import GLOBAL_PARTICIPATION, collapse_fold
from analysis.phase.fold_curve import (
    WITNESS_OFFSET,
    fold_curve,
    steady_fold,
    witness,
    witness_verdict,
)
from analysis.reduced.regions import as_chi_array
from analysis.runtime.cache import ResultCache
from analysis.runtime.fingerprint import code_fingerprint
from analysis.runtime.parallel import parallel_map
from spheroid.results.display import RecordsDisplay
from spheroid.results.provenance import PROVENANCE_COLUMNS, provenance
from symbolic.errors import check_instance

__all__ = ["ContinuationRows", "continuation_point", "continuation_rows", "fold_row",
           "witnessed_point", "WITNESS_OFFSET"]


def continuation_point(problem: BoundaryProblem, *, follow_front: bool = False,
                       witness_offset: float = WITNESS_OFFSET) -> dict:
    """The continuation estimate of ``mu_collapse`` for one problem, as plain data.

    A local first fold (``status = "local_fold"``) is the collapse line when the body, started
    as the bracket searches start it (``g0``, the problem's outcome test), collapses completely
    just below it: one *witness* run at ``mu_fold - witness_offset``. If it collapses, the row
    reports ``mu_collapse = mu_fold`` with ``status = "fold_collapse"`` and the witness; if not,
    the fold stays a ``local_fold`` (the paper's model: a resorbed core and the body goes on).
    The well-posed model takes :func:`witnessed_point` first (no run to the start; the witness
    must also pass the fold's state), and this run-based search only where that finds no fold.
    """
    lower, upper = problem.analytic()
    # the well-posed model's fold is decided by the witness run, not by eigenvalues
    witnessed = problem.params.is_well_posed and not follow_front
    if witnessed:
        row = witnessed_point(problem, witness_offset=witness_offset)
        if row is not None:
            return row
    # the start must be size-controlled: the middle of the sigma* = 0 interval, or higher where
    # the collapse line lies above it (the well-posed model at a short length)
    for share in (0.5, 0.75, 0.9, 0.97):
        mu_start = lower + share * (upper - lower) if upper > lower else lower
        result = collapse_fold(problem.params_at(mu_start), problem.n, g0=problem.g0,
                               mu_start=mu_start, follow_front=follow_front,
                               stability=not witnessed)
        if result.status != "no_steady_start" or "'collapse'" not in result.message:
            break
    row = {"chi": problem.chi, "mu_collapse": result.mu_collapse if result.found else None,
           "mu_unbounded": None, "status": result.status, "kind": result.kind,
           "mu_first_fold": result.mu_fold, "message": result.message,
           "runs": 1 + len(result.stages), "seconds": result.seconds}
    if result.status == "local_fold":
        clock = time.perf_counter()
        mu = result.mu_fold - witness_offset
        run = problem.simulate(mu, t_end=problem.max_t_end)
        row["witness"] = {"mu": mu, "outcome": run.outcome, "reason": run.reason}
        row["runs"] += 1
        row["seconds"] += time.perf_counter() - clock
        if run.outcome == "collapse":
            branch = result.branch
            row.update(mu_collapse=result.mu_fold, status="fold_collapse",
                       message=f"fold at mu = {result.mu_fold:.10g} (local: mode radius "
                       f"{branch.fold_mode_radius:.3g}, participation "
                       f"{branch.fold_participation:.3g}); witness: the run from g0 = "
                       f"{problem.g0:g} at mu = {mu:.8g} ({witness_offset:g} below) collapses "
                       "completely, so the fold is the collapse line")
    return row


def fold_row(problem: BoundaryProblem, fold, seen: dict | None, start: str) -> dict:
    """The row of a fold found by :func:`analysis.phase.fold_curve.steady_fold` or on a fold
    curve, judged by its witness ``seen`` (:func:`analysis.phase.fold_curve.witness`)."""
    kind = "global" if fold.participation >= GLOBAL_PARTICIPATION else "local"
    row = {"chi": problem.chi, "mu_collapse": None, "mu_unbounded": None, "status": "fold",
           "kind": kind, "mu_first_fold": fold.mu, "message": fold.message, "runs": 0,
           "seconds": fold.seconds, "start": start}
    if seen is not None:
        status, message = witness_verdict(problem, fold, seen)
        row.update(status=status, message=message, runs=1,
                   seconds=fold.seconds + seen["seconds"],
                   witness={k: seen[k] for k in ("mu", "outcome", "reason", "approach",
                                                "seconds")},
                   mu_collapse=fold.mu if status == "fold_collapse" else None)
    return row


def witnessed_point(problem: BoundaryProblem, *,
                    witness_offset: float = WITNESS_OFFSET) -> dict | None:
    """The well-posed model's collapse line as its witnessed fold, with no run to the start:
    the steady start by Newton's method from ``g0``, the fold solved directly
    (:func:`analysis.phase.fold_curve.steady_fold`), one witness run. None if no steady start
    or no fold was found that way (the caller then runs to a start)."""
    fold = steady_fold(problem)
    if not fold.converged:
        return None
    return fold_row(problem, fold, witness(problem, fold, witness_offset), "newton")


def _key(problem: BoundaryProblem, follow_front: bool) -> dict:
    return {"problem": problem.key(), "follow_front": follow_front,
            "fingerprint": code_fingerprint(__name__)}


def _task(args) -> dict:
    problem, follow_front, root, enabled = args
    cache = ResultCache(root, enabled=enabled)
    return cache.get_or_compute("continuation", _key(problem, follow_front),
                                lambda: continuation_point(problem, follow_front=follow_front))


def _curve_rows(problem: BoundaryProblem, chis: list, cache: ResultCache, jobs, executor,
                progress) -> list:
    """The rows of a well-posed problem over ``chis`` (monotone) from one fold curve
    (:func:`analysis.phase.fold_curve.fold_curve`), cached per ``chi`` as
    :func:`continuation_point`'s rows; a ``chi`` where the curve finds no fold gets
    :func:`continuation_point`."""
    keys = [_key(problem.varied(chi=c), False) for c in chis]
    rows = [cache.get("continuation", key) for key in keys]
    missing = [i for i, row in enumerate(rows) if row is None]
    if len(missing) >= 2:
        curve = fold_curve(problem, "chi", [chis[i] for i in missing], jobs=jobs,
                           executor=executor, progress=progress)
        for i, fold, seen in zip(missing, curve.folds, curve.witnesses):
            if fold is not None:
                rows[i] = fold_row(problem.varied(chi=chis[i]), fold, seen, "curve")
                cache.put("continuation", keys[i], rows[i])
    for i, row in enumerate(rows):
        if row is None:
            rows[i] = _task((problem.varied(chi=chis[i]), False, str(cache.root),
                             cache.enabled))
    return rows


class ContinuationRows(RecordsDisplay, list):
    """The rows of :func:`continuation_rows` (a list of the :func:`continuation_point` dicts,
    in the order of ``chi``), with the flat table of :class:`analysis.phase.sweep.BoundarySweep`.

    Attributes
    ----------
    problem : the :class:`BoundaryProblem` (its ``chi`` replaced by each row's).
    """

    #: the columns of :meth:`to_records` and :meth:`table`
    COLUMNS = ("chi", "mu_collapse", "mu_unbounded", "status", "kind", "mu_first_fold",
               "message", "runs", "seconds", "sigma", "kappa", "load", "n") + PROVENANCE_COLUMNS

    def __init__(self, rows, problem: BoundaryProblem):
        super().__init__(rows)
        self.problem = problem

    def to_records(self) -> list[dict]:
        """One flat dict per ``chi`` with the keys :data:`COLUMNS`: scalars only (``None`` where
        the method gives no value: ``mu_unbounded`` always, ``mu_collapse`` at a local fold),
        ready for ``pandas.DataFrame(records)`` or a CSV writer; ``sigma``, ``kappa``, ``load``
        and ``n`` are the problem's, then its provenance (model fields and version,
        :func:`spheroid.results.provenance.provenance`)."""
        p = self.problem
        fixed = {"sigma": p.sigma, "kappa": p.kappa, "load": p.load, "n": p.n,
                 **provenance(p)}
        return [{**{name: row.get(name) for name in self.COLUMNS[:9]}, **fixed} for row in self]

    def table(self) -> dict[str, list]:
        """:meth:`to_records` as a dict of columns (``{"chi": [...], "status": [...], ...}``)."""
        records = self.to_records()
        return {name: [r[name] for r in records] for name in self.COLUMNS}

    #: the columns a repr shows
    SHOWN = ("chi", "mu_collapse", "status", "kind", "runs")

    def _title(self) -> str:
        from spheroid.results.provenance import model_label

        p = self.problem
        return (f"ContinuationRows(sigma={p.sigma:g}, kappa={p.kappa:g}, load={p.load:g}; "
                f"{model_label(p)}, N = {p.n}; {len(self)} rows)")



def continuation_rows(problem: BoundaryProblem, chi, *, cache: ResultCache | None = None,
                      jobs: int = 1, executor=None, progress: bool = False,
                      follow_front: bool = False) -> ContinuationRows:
    """:func:`continuation_point` for every ``chi`` (``problem.chi`` replaced), in input order.

    For the well-posed model (without ``follow_front``) and two or more strictly monotone
    ``chi``, the folds are followed along one fold curve in ``(chi, mu*)``
    (:func:`analysis.phase.fold_curve.fold_curve`) and each is witnessed; the rows are those of
    :func:`continuation_point` (``start`` says ``"curve"``).

    ``jobs`` and ``executor`` are those of :func:`analysis.runtime.parallel.parallel_map`: worker
    processes, or a :class:`concurrent.futures.Executor` or ``dask.distributed`` ``Client``.

    Returns
    -------
    ContinuationRows
        a list of the rows, with ``to_records()`` and ``table()``.
    """
    check_instance("problem", problem, BoundaryProblem)
    check_instance("cache", cache, ResultCache, allow_none=True)
    cache = ResultCache(enabled=False) if cache is None else cache
    chis = [float(c) for c in as_chi_array(chi, max_ndim=1).ravel()]
    steps = np.diff(chis)
    if (problem.params.is_well_posed and not follow_front and len(chis) >= 2
            and (np.all(steps > 0) or np.all(steps < 0))):
        return ContinuationRows(_curve_rows(problem, chis, cache, jobs, executor, progress),
                                problem)
    tasks = [(problem.varied(chi=c), bool(follow_front), str(cache.root), cache.enabled)
             for c in chis]
    rows = parallel_map(_task, tasks, jobs=jobs, executor=executor, progress=progress,
                        label="continuation")
    return ContinuationRows(rows, problem)
