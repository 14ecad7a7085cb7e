"""The collapse fold of the well-posed model without a run to the start, its witness, and the
fold followed in a second parameter (beyond the paper).

* :func:`steady_fold` -- Newton's method from the problem's uniform start ``g0`` at ``mu_start``
  (:func:`spheroid.steady.newton.newton_solve`), long pseudo-arclength steps down in ``mu*`` to
  the first sign change of the tangent's ``mu`` component, and the fold itself as a zero of the
  minimally augmented system (S6) (:func:`spheroid.steady.fold.find_fold`).
* :func:`witness` -- one run from ``g0`` at ``mu_fold - offset``: it must collapse completely
  *and* pass the fold's state on its way (the closest stored state within
  :data:`WITNESS_APPROACH` of the distance from the start to the fold), which shows that the run
  from ``g0`` meets this fold's ghost and that nothing but complete collapse follows it.
* :func:`fold_curve` -- the fold in ``(p, mu*)`` for ``p = chi`` or ``growth_gradient``: a secant
  predictor from the previous two folds (state and ``mu*``), the fold solve (S6) as corrector,
  the step halved where the corrector fails; every point optionally witnessed.

Measured speed and agreement with the secant search: docs/boundary_search.md, "Lines by fold
continuation".
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace

import numpy as np

from analysis.phase.boundary import BoundaryProblem
from analysis.runtime.parallel import parallel_map
from spheroid.model.discretization import Discretization, Grid
from spheroid.model.elastic import EquilibriumSolver
from spheroid.model.initial import initial_growth
from spheroid.model.layout import split
from spheroid.results.display import RecordsDisplay
from spheroid.solver import simulate
from spheroid.steady.fold import FoldPoint, find_fold, solve_fold
from symbolic.errors import (
    ParameterError,
    SolverError,
    check_choice,
    check_instance,
    check_real,
)

__all__ = ["CURVE_PARAMETERS", "FoldCurve", "WITNESS_APPROACH", "WITNESS_ATOL", "WITNESS_OFFSET",
           "WITNESS_RTOL", "fold_curve", "steady_fold", "witness", "witness_verdict"]

#: how far below a fold the witness run is made
WITNESS_OFFSET = 2e-4
#: the witness's integration tolerances (the ``fast`` preset's), or the problem's if tighter:
#: it decides an outcome, not a trajectory, and decides the same one as at the problem's
#: tolerances down to 5e-5 from the fold (docs/boundary_search.md, "Where the time goes")
WITNESS_RTOL, WITNESS_ATOL = 1e-4, 1e-7
#: the parameters a fold curve follows
CURVE_PARAMETERS = ("chi", "growth_gradient")
#: a witness passes the fold when its closest stored state (max-norm of the log-growth
#: variables) is within this share of the distance from its start to the fold
WITNESS_APPROACH = 0.1
#: the shares of the sigma* = 0 size-control interval where the steady start is tried, in order
START_SHARES = (0.5, 0.75, 0.9, 0.97)
#: stored states of a witness run (the closest approach is read from them)
_WITNESS_RECORDS = 2000


def _disc(problem: BoundaryProblem, mu: float) -> Discretization:
    return Discretization(Grid(problem.n), problem.params_at(mu))


def _uniform_start(disc: Discretization, g0: float) -> np.ndarray:
    y = initial_growth(disc.grid, g0)
    return disc.combine(y, EquilibriumSolver(disc).solve(y).z)


def steady_fold(problem: BoundaryProblem, *, tol_mu: float = 1e-10) -> FoldPoint:
    """The first fold below a steady state reached by Newton's method from the uniform ``g0``.

    The start is tried at the shares :data:`START_SHARES` of the ``sigma* = 0`` size-control
    interval (as :func:`analysis.phase.continuation.continuation_point` starts its runs); the
    first that gives a steady state and a fold below it is returned. ``converged = False``, with
    every attempt's reason, if none does.
    """
    check_instance("problem", problem, BoundaryProblem)
    lower, upper = problem.analytic()
    reasons = []
    clock = time.perf_counter()
    fold = None
    for share in START_SHARES:
        mu_start = lower + share * (upper - lower) if upper > lower else lower
        disc = _disc(problem, mu_start)
        try:
            x0 = _uniform_start(disc, problem.g0)
        except SolverError as exc:  # reported in the result
            reasons.append(f"mu = {mu_start:.6g}: no elastic equilibrium at g0 ({exc})")
            continue
        fold = find_fold(disc, x0, mu_start, mu_start - 20.0 * (1.0 + problem.chi),
                         tol_mu=tol_mu)
        if fold.converged:
            break
        reasons.append(f"mu_start = {mu_start:.6g}: {fold.message}")
    if fold is None or not fold.converged:
        message = "; ".join(reasons)
        base = fold if fold is not None else FoldPoint(**_empty(problem))
        return replace(base, converged=False, message=message,
                       seconds=time.perf_counter() - clock)
    return replace(fold, seconds=time.perf_counter() - clock)


def _empty(problem: BoundaryProblem) -> dict:
    size = 4 * problem.n
    return {"x": np.zeros(size), "mu": math.nan, "converged": False, "residual": math.inf,
            "test": math.nan, "null": np.zeros(size), "mode_radius": math.nan,
            "participation": math.nan, "volume": math.nan, "iterations": 0, "seconds": 0.0,
            "message": ""}


def witness(problem: BoundaryProblem, fold: FoldPoint, offset: float) -> dict:
    """One run from ``g0`` at ``fold.mu - offset`` (up to ``problem.max_t_end``), at the
    looser of the problem's tolerances and :data:`WITNESS_RTOL`, :data:`WITNESS_ATOL`.

    Returns plain data: ``mu``, ``outcome``, ``reason``, ``approach`` (the smallest max-norm
    distance of a stored state's log-growth variables to the fold's, over the distance from the
    start), ``passes_fold`` (``approach <= WITNESS_APPROACH``), ``collapses`` (complete
    collapse, and the fold passed), ``seconds``.
    """
    clock = time.perf_counter()
    mu = fold.mu - check_real("offset", offset, lower=0.0, lower_open=True)
    options = problem.options.resolved()
    run = simulate(problem.params_at(mu), problem.options, g0=problem.g0,
                   outcome=problem.outcome, t_end=problem.max_t_end,
                   rtol=max(options.rtol, WITNESS_RTOL), atol=max(options.atol, WITNESS_ATOL),
                   max_records=_WITNESS_RECORDS)
    fold_y = split(fold.x)[0]  # the growth state, ordered as run.y
    distance = np.max(np.abs(np.asarray(run.y) - fold_y), axis=1)
    start, closest = float(distance[0]), float(np.min(distance))
    approach = closest / max(start, np.finfo(float).tiny)
    passes = approach <= WITNESS_APPROACH
    return {"mu": float(mu), "outcome": run.outcome, "reason": run.reason,
            "approach": approach, "passes_fold": bool(passes),
            "collapses": bool(passes and run.outcome == "collapse"),
            "seconds": time.perf_counter() - clock}


def witness_verdict(problem: BoundaryProblem, fold: FoldPoint, seen: dict) -> tuple[str, str]:
    """``(status, message)`` of a witnessed fold: ``"fold_collapse"`` when the witness collapses
    completely after passing the fold, else ``"fold_unwitnessed"`` with the reason."""
    where = (f"fold at mu = {fold.mu:.10g} (mode radius {fold.mode_radius:.3g}, "
             f"participation {fold.participation:.3g})")
    if seen["collapses"]:
        return "fold_collapse", (
            f"{where}; witness: the run from g0 = {problem.g0:g} at mu = {seen['mu']:.8g} "
            f"passes the fold's state (closest {seen['approach']:.2g} of the distance from its "
            "start) and collapses completely, so the fold is the collapse line")
    if not seen["passes_fold"]:
        why = (f"the run from g0 at mu = {seen['mu']:.8g} never comes near the fold's state "
               f"(closest {seen['approach']:.2g} of the distance from its start; it ends "
               f"{seen['outcome']!r}): the fold is not where that run goes")
    else:
        why = (f"the run from g0 at mu = {seen['mu']:.8g} passes the fold but ends "
               f"{seen['outcome']!r} ({seen['reason']}): the fold is not followed by complete "
               "collapse")
    return "fold_unwitnessed", f"{where}; {why}"


@dataclass(frozen=True)
class _Task:
    problem: BoundaryProblem
    fold: FoldPoint
    offset: float


def _witness_task(task: _Task) -> dict:
    return witness(task.problem, task.fold, task.offset)


class FoldCurve(RecordsDisplay, list):
    """The points of :func:`fold_curve` (plain dicts, in the order of the values), with the
    flat table, a plot and a short repr like the project's other results.

    Attributes
    ----------
    problem : the :class:`BoundaryProblem` (its ``parameter`` replaced by each point's value).
    parameter : ``"chi"`` or ``"growth_gradient"``.
    """

    #: the columns of :meth:`to_records` and :meth:`table`
    COLUMNS = ("value", "mu_fold", "mu_collapse", "status", "participation", "mode_radius",
               "volume", "iterations", "start", "witness_mu", "witness_outcome",
               "witness_approach", "seconds", "message")
    SHOWN = ("value", "mu_fold", "mu_collapse", "status", "start", "seconds")

    def __init__(self, points, problem: BoundaryProblem, parameter: str, folds=(), seen=()):
        super().__init__(points)
        self.problem, self.parameter = problem, parameter
        #: per point: the :class:`FoldPoint` (None without a fold) and the witness (or None)
        self.folds, self.witnesses = list(folds), list(seen)

    def to_records(self) -> list[dict]:
        """One flat dict per point with :data:`COLUMNS` (scalars or None), the problem's
        ``sigma``, ``kappa``, ``load``, ``n``, ``chi`` and the provenance of the point's own
        problem (its ``growth_gradient`` and model label follow the point on a curve in
        ``growth_gradient``)."""
        from spheroid.results.provenance import provenance

        p = self.problem
        fixed = {"parameter": self.parameter, "sigma": p.sigma, "kappa": p.kappa,
                 "load": p.load, "n": p.n}
        records = []
        for row in self:
            point = p.varied(**{self.parameter: row["value"]})
            records.append({**{name: row.get(name) for name in self.COLUMNS}, **fixed,
                            "chi": point.chi, **provenance(point)})
        return records

    def table(self) -> dict[str, list]:
        """:meth:`to_records` as a dict of columns."""
        records = self.to_records()
        return {name: [r[name] for r in records] for name in records[0]} if records else {}

    def plot(self, ax=None):
        """``mu*`` of the fold against the parameter (witnessed collapse lines as dots);
        returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(4.5, 3.5))
        value = np.array([r["value"] for r in self], float)
        fold = np.array([np.nan if r["mu_fold"] is None else r["mu_fold"] for r in self])
        line = np.array([np.nan if r["mu_collapse"] is None else r["mu_collapse"] for r in self])
        ax.plot(value, fold, "k-", lw=1.2, label="fold of the steady branch")
        ax.plot(value, line, "ro", ms=3, label="witnessed collapse line")
        ax.set_xlabel(r"$\chi$" if self.parameter == "chi" else r"$\ell$ (growth_gradient)")
        ax.set_ylabel(r"$\hat\mu^*$")
        ax.legend(fontsize=7)
        return ax

    def _title(self) -> str:
        p = self.problem
        return (f"FoldCurve({self.parameter}; sigma={p.sigma:g}, kappa={p.kappa:g}, "
                f"load={p.load:g}, N = {p.n}; {len(self)} points)")



def _values(parameter: str, values) -> list[float]:
    try:
        out = [float(v) for v in np.asarray(values, dtype=float).ravel()]
    except (TypeError, ValueError):
        raise ParameterError(f"`values` must be numbers, got {values!r}") from None
    if len(out) == 0 or not all(math.isfinite(v) for v in out):
        raise ParameterError("`values` must be one or more finite numbers")
    steps = np.diff(out)
    if steps.size and not (np.all(steps > 0) or np.all(steps < 0)):
        raise ParameterError("`values` must be strictly monotone (a curve is followed in order)")
    if parameter == "growth_gradient" and min(out) <= 0.0:
        raise ParameterError("`values` of growth_gradient must be > 0 (the well-posed model)")
    if parameter == "chi" and min(out) < 0.0:
        raise ParameterError("`values` of chi must be >= 0")
    return out


def _fold_at(problem: BoundaryProblem, parameter: str, value: float, guess, tol_mu: float):
    """Newton on (S6) at ``parameter = value`` from ``guess = (x, mu, null)``."""
    varied = problem.varied(**{parameter: value})
    x, mu, null = guess
    return varied, solve_fold(_disc(varied, mu), x, mu, null=null, tol_mu=tol_mu, maxiter=12)


def _predict(points: list, value: float):
    """Secant predictor of ``(x, mu, null)`` at ``value`` from the last two ``(value, fold)``."""
    v1, f1 = points[-1]
    if len(points) < 2:
        return f1.x, f1.mu, f1.null
    v0, f0 = points[-2]
    a = (value - v1) / (v1 - v0)
    return f1.x + a * (f1.x - f0.x), f1.mu + a * (f1.mu - f0.mu), f1.null


def fold_curve(problem: BoundaryProblem, parameter: str = "chi", values=None, *,
               witness_offset: float | None = None, witnessed: bool = True,
               tol_mu: float = 1e-10, max_halvings: int = 4, jobs: int = 1, executor=None,
               progress: bool = False) -> FoldCurve:
    """The fold of the stable steady branch followed in ``(parameter, mu*)``.

    The first point is :func:`steady_fold`; every next one is the fold solve (S6) at the next
    value, predicted by the secant through the previous two folds (state and ``mu*``). Where the
    corrector fails or jumps (``|mu - predicted| > 0.25`` of the predictor's step in ``mu*``
    plus 0.05), the step is halved (at most ``max_halvings`` times; intermediate folds are not
    reported), and the point is solved from scratch (:func:`steady_fold`) as a last resort
    (``start = "scratch"``).

    Parameters
    ----------
    problem : the well-posed boundary problem (``growth_gradient > 0``); ``problem.chi`` or
        its ``growth_gradient`` is replaced by each value.
    parameter : ``"chi"`` or ``"growth_gradient"``.
    values : the parameter's values, strictly monotone.
    witness_offset : how far below each fold the witness runs (default
        :data:`WITNESS_OFFSET`).
    witnessed : run the witness of every point (:func:`witness`); without it no point is
        reported as ``mu_collapse`` (status ``"fold"``).
    tol_mu : accuracy of each fold's ``mu*``.
    max_halvings : step halvings allowed between two values.
    jobs, executor, progress : of :func:`analysis.runtime.parallel.parallel_map`, for the
        witness runs (the folds are followed in order, in this process).

    Returns
    -------
    FoldCurve
    """
    check_instance("problem", problem, BoundaryProblem)
    check_choice("parameter", parameter, CURVE_PARAMETERS)
    if not problem.params.is_well_posed:
        raise ParameterError("`problem` must be the well-posed model (growth_gradient > 0): "
                             "the paper model's first fold is a local fold of the resorbed "
                             "centre, not the collapse line")
    if values is None:
        raise ParameterError("`values` must be given (the parameter's values)")
    values = _values(parameter, values)
    offset = WITNESS_OFFSET if witness_offset is None else check_real(
        "witness_offset", witness_offset, lower=0.0, lower_open=True)
    points: list[tuple[float, FoldPoint]] = []
    rows, tasks, folds = [], [], []
    for value in values:
        clock = time.perf_counter()
        varied, fold, start = problem.varied(**{parameter: value}), None, "curve"
        if points:
            target, done = value, points[-1][0]
            halvings = 0
            while True:
                guess = _predict(points, target)
                _, trial = _fold_at(problem, parameter, target, guess, tol_mu)
                step_mu = abs(guess[1] - points[-1][1].mu)
                if trial.converged and abs(trial.mu - guess[1]) <= 0.25 * step_mu + 0.05:
                    if target == value:
                        fold = trial
                        break
                    points.append((target, trial))  # an intermediate fold: predictor only
                    done, target = target, value
                    continue
                if halvings == max_halvings:
                    break
                halvings += 1
                target = 0.5 * (done + target)
        if fold is None:
            fold, start = steady_fold(varied, tol_mu=tol_mu), "scratch"
        if fold.converged:
            points.append((value, fold))
        row = {"value": value, "mu_fold": fold.mu if fold.converged else None,
               "mu_collapse": None, "status": "fold" if fold.converged else "no_fold",
               "participation": fold.participation if fold.converged else None,
               "mode_radius": fold.mode_radius if fold.converged else None,
               "volume": fold.volume if fold.converged else None,
               "iterations": fold.iterations, "start": start, "witness_mu": None,
               "witness_outcome": None, "witness_approach": None,
               "seconds": time.perf_counter() - clock, "message": fold.message}
        rows.append(row)
        folds.append(fold if fold.converged else None)
        if witnessed and fold.converged:
            tasks.append((len(rows) - 1, varied, fold))
    seen = parallel_map(_witness_task, [_Task(p, f, offset) for _, p, f in tasks], jobs=jobs,
                        executor=executor, progress=progress, label="fold witnesses")
    witnesses = [None] * len(rows)
    for (index, varied, fold), result in zip(tasks, seen):
        witnesses[index] = result
        status, message = witness_verdict(varied, fold, result)
        rows[index].update(status=status, message=message, witness_mu=result["mu"],
                           witness_outcome=result["outcome"],
                           witness_approach=result["approach"],
                           seconds=rows[index]["seconds"] + result["seconds"],
                           mu_collapse=fold.mu if status == "fold_collapse" else None)
    return FoldCurve(rows, problem, parameter, folds, witnesses)
