"""The collapse fold of the stable steady branch in ``mu*``: :func:`collapse_fold` (beyond the paper).

The search runs the time integrator (:func:`spheroid.solver.simulate`) to reach a steady state,
refines it (:func:`spheroid.steady.newton.solve_steady`) and continues the branch downward in
``mu*`` (:func:`spheroid.steady.continuation.continue_branch`) to its first fold. With
``sigma* = 0`` the fold is global and is ``mu_collapse``; with ``sigma* != 0`` the paper's model
has a resorbed, singular centre and the first fold is local (docs/numerics.md, "Steady states"
and "Continuation"): the result says so instead of returning a number.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from spheroid.model.discretization import Discretization, Grid
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from spheroid.steady.continuation import Branch, BranchPoint, continue_branch
from spheroid.steady.newton import SteadyState, solve_steady
from spheroid.steady.system import SteadySystem, linear_stability, resorbed_cells
from symbolic.errors import SolverError, check_int, check_real

__all__ = ["GLOBAL_PARTICIPATION", "FoldResult", "FrontStage", "collapse_fold"]

#: a fold whose null vector has a participation below this is *local* (a few cells collapse)
GLOBAL_PARTICIPATION = 0.5


@dataclass(frozen=True)
class FrontStage:
    """One local fold of the resorption front (``follow_front``): the fold's ``mu*``, the cells
    frozen on the branch that ended there, and where its null vector lives."""

    mu_fold: float
    frozen_cells: int
    mode_radius: float
    participation: float


@dataclass(frozen=True)
class FoldResult:
    """The fold that ends the stable size-control branch on its low-``mu*`` side.

    Attributes
    ----------
    mu_collapse : the continuation estimate of the collapse boundary (None if not found): the
        fold itself when it is *global*; with ``follow_front``, the last fold of the resorption
        front (after which every cell is resorbed).
    found : ``mu_collapse`` was found.
    mu_fold : the first fold below ``mu_start`` (global or local; None if there is none).
    kind : ``"global"`` (null vector spread over the body: participation >=
        :data:`GLOBAL_PARTICIPATION`) or ``"local"`` (a few central cells collapse, the body goes on
        with a larger resorbed core, docs/design.md point 6); None without a fold.
    status : ``"fold"``, or why not: ``"local_fold"`` (only a local fold, ``follow_front`` off),
        ``"no_steady_start"`` (the run at ``mu_start`` did not end in size control),
        ``"singular"`` (the steady-state system is singular at resorbed cells: use
        ``freeze_resorbed``), ``"start_failed"``, ``"start_unstable"``, ``"front_undecided"``, or
        the status of the last :class:`Branch`.
    message : details (always set).
    mu_start : where the run and the branch started.
    start : the steady state at ``mu_start`` (None if the run did not reach one).
    branch : the first branch (None if it was not started); ``branches`` all of them
        (one per stage of the front).
    stages : the local folds passed with ``follow_front``, in order.
    after_fold_max_real : largest real part of (S2) at the first point past the first fold
        (> 0: the branch beyond is unstable, as it must be past a fold of the stable branch).
    fold_mode_radius, fold_participation : of the first fold (:class:`Branch`).
    run_seconds, continuation_seconds, seconds : timings (all simulate runs; steady solves and
        branches; everything).
    """

    mu_collapse: float | None
    found: bool
    mu_fold: float | None
    kind: str | None
    status: str
    message: str
    mu_start: float
    start: SteadyState | None
    branch: Branch | None
    branches: tuple[Branch, ...]
    stages: tuple[FrontStage, ...]
    after_fold_max_real: float | None
    fold_mode_radius: float | None
    fold_participation: float | None
    run_seconds: float
    continuation_seconds: float
    seconds: float

    @property
    def success(self) -> bool:
        return self.found


def _point_stability(disc: Discretization, frozen: np.ndarray, point: BranchPoint) -> float:
    """Largest real part of (S2) at a branch point (living cells only)."""
    system = SteadySystem(disc, frozen)
    sub = system.at(point.mu)
    return linear_stability(sub, sub.linearize(*disc.split(point.x)), ~frozen)[1]


def _fold_kind(branch: Branch) -> str:
    return "global" if branch.fold_participation >= GLOBAL_PARTICIPATION else "local"


class _FoldSearch:
    """The steps of :func:`collapse_fold`, with their timings."""

    def __init__(self, params: SpheroidParameters, n: int, t_end: float, tol_mu: float,
                 max_points: int, mu_stop: float):
        self.simulate = simulate
        self.params, self.n, self.t_end = params, n, t_end
        self.tol_mu, self.max_points, self.mu_stop = tol_mu, max_points, mu_stop
        self.disc = Discretization(Grid(n), params)
        self.run_seconds = 0.0

    def run(self, mu: float, **kwargs):
        clock = time.perf_counter()
        run = self.simulate(replace(self.params, mu=mu), n=self.n, t_end=self.t_end,
                            max_records=4, **kwargs)
        self.run_seconds += time.perf_counter() - clock
        return run

    def branch(self, x: np.ndarray, mu: float, freeze: bool) -> Branch:
        return continue_branch(self.disc, x, mu, self.mu_stop, tol_mu=self.tol_mu,
                               freeze_resorbed=freeze, stability=False,
                               max_points=self.max_points)

    def jump(self, branch: Branch, offset: float):
        """Run from the fold state at ``mu_fold - offset``: where the dynamics goes after a local
        fold (returns the run and whether every cell ended resorbed)."""
        fold = branch.points[branch.fold_index]
        y, z = self.disc.split(fold.x)
        run = self.run(branch.mu_fold - offset, y0=y, z0=z)
        x = self.disc.combine(run.y[-1], run.z[-1])
        gone = bool(np.all(resorbed_cells(self.disc, x)))
        return run, x, gone or run.outcome == "collapse"


def collapse_fold(params: SpheroidParameters, n: int, g0: float = 1.0, *,
                  mu_start: float | None = None, t_end: float = 500.0,
                  mu_stop: float | None = None, tol_mu: float = 1e-9,
                  freeze_resorbed: bool = False, follow_front: bool = False,
                  front_offset: float = 1e-3, max_stages: int | None = None,
                  max_points: int = 200, stability: bool = True,
                  raise_on_failure: bool = False) -> FoldResult:
    """``mu_collapse`` as the fold of the stable steady-state branch (beyond the paper).

    Simulates from the uniform ``|G| = g0`` at ``mu_start`` (default ``params.mu``, which must lie
    in the size-control region) to a size-control steady state, refines it with
    :func:`solve_steady`, then continues the branch downward in ``mu*`` (:func:`continue_branch`)
    to the first fold.

    * ``sigma* = 0``: the fold is global, the homogeneous sphere's ``-5 chi/54 - c_hat``:
      ``mu_collapse``.
    * ``sigma* != 0``: the paper's model has a resorbed, singular centre
      (``status = "singular"`` unless ``freeze_resorbed``), and the first fold is *local*: the
      innermost living cell collapses, at ``mu*`` just below the start, and the body continues
      with one more resorbed cell. That fold is not the collapse boundary and is reported
      as ``status = "local_fold"``. With ``follow_front`` the front is followed through its local
      folds (after each, a run from the fold state at ``mu_fold - front_offset`` finds the next
      branch, its resorbed cells are frozen, the continuation goes on) until a run leaves no living
      cell: the last fold is the *quasi-static* collapse boundary, a history (slowly decreasing
      ``mu*``) different from that of the bisection (a run from ``g0`` at fixed ``mu*``), and lower
      than it (bistability between a thin living shell and total collapse).

    The measured folds (the ``sigma* = 0`` accuracy, the local folds' ``mu*`` and the staircase
    of ``follow_front``): docs/numerics.md, "Steady-state continuation" and "Local folds and the
    resorption front".

    Parameters
    ----------
    params : physical parameters (``params.mu`` is the default start).
    n : grid cells.
    g0 : uniform initial ``|G|`` of the run.
    mu_start : ``mu*`` of the run and of the first branch point.
    t_end : end time of every run.
    mu_stop : lower end of the continuation (default ``mu_start - 20 (1 + chi)``).
    tol_mu : accuracy of every fold's ``mu``.
    freeze_resorbed : freeze resorbed cells (module docstring); implied by ``follow_front``.
    follow_front : follow the resorption front through its local folds (see above).
    front_offset : how far below a local fold the run that finds the next branch is made.
    max_stages : local folds followed at most (default ``2 n``).
    max_points : branch points per branch before giving up.
    stability : check the start's linear stability and that of the branch past the fold (dense
        eigenvalues, most of the cost); off, the start is taken as stable because the run
        settled onto it, and a caller decides what the fold means by a run (the witness of
        :func:`analysis.phase.continuation.continuation_point`).
    raise_on_failure : raise :class:`SolverError` instead of returning ``found = False``.

    Returns
    -------
    FoldResult
    """
    clock = time.perf_counter()
    mu_start = params.mu if mu_start is None else check_real("mu_start", mu_start)
    params = replace(params, mu=mu_start)
    mu_stop = mu_start - 20.0 * (1.0 + params.chi) if mu_stop is None else mu_stop
    max_stages = 2 * n if max_stages is None else check_int("max_stages", max_stages, lower=1)
    freeze = freeze_resorbed or follow_front
    search = _FoldSearch(params, n, t_end, tol_mu, max_points, mu_stop)
    branches: list[Branch] = []
    stages: list[FrontStage] = []
    state = {"start": None, "after": None}

    def finish(status, message, mu_collapse=None):
        found = mu_collapse is not None
        if raise_on_failure and not found:
            raise SolverError(f"collapse fold: {message}")
        first = branches[0] if branches else None
        has_fold = first is not None and first.fold_index is not None
        total = time.perf_counter() - clock
        return FoldResult(
            mu_collapse=mu_collapse, found=found, mu_fold=first.mu_fold if has_fold else None,
            kind=_fold_kind(first) if has_fold else None, status=status, message=message,
            mu_start=mu_start, start=state["start"], branch=first, branches=tuple(branches),
            stages=tuple(stages), after_fold_max_real=state["after"],
            fold_mode_radius=first.fold_mode_radius if has_fold else None,
            fold_participation=first.fold_participation if has_fold else None,
            run_seconds=search.run_seconds,
            continuation_seconds=total - search.run_seconds, seconds=total)

    run = search.run(mu_start, g0=g0)
    if run.outcome != "size_control":
        return finish("no_steady_start", f"the run at mu = {mu_start:g} ended {run.outcome!r} "
                      f"({run.reason}); start inside the size-control region")
    disc = search.disc
    start = solve_steady(disc, disc.combine(run.y[-1], run.z[-1]), mu_start,
                         freeze_resorbed=freeze, stability=stability)
    state["start"] = start
    if not start.converged:
        status = "singular" if start.status == "singular" else "start_failed"
        return finish(status, f"steady state at mu = {mu_start:g}: {start.message}")
    if stability and start.stable is None:
        return finish("singular", f"the steady state at mu = {mu_start:g} has a neutral "
                      f"direction (max Re lambda = {start.max_real:.3g}, round-off of 0): "
                      f"{int(np.sum(start.resorbed))} resorbed cells at the singular centre "
                      "(docs/design.md, point 5); freeze_resorbed=True or follow_front=True treats them")
    if stability and not start.stable:
        return finish("start_unstable", f"the steady state at mu = {mu_start:g} is unstable "
                      f"(max Re lambda = {start.max_real:.3g})")
    x, mu = start.x, mu_start
    while True:
        branch = search.branch(x, mu, freeze)
        branches.append(branch)
        if not branch.fold_found:
            return finish(branch.status, f"no fold located below mu = {mu:.8g} with "
                          f"{int(np.sum(branch.frozen))} resorbed cells: {branch.message}")
        if len(branches) == 1 and stability:
            state["after"] = _point_stability(disc, branch.frozen, branch.points[-1])
        if _fold_kind(branch) == "global" and not stages:
            return finish("fold", f"global fold: {branch.message}", branch.mu_fold)
        where = (f"fold at mu = {branch.mu_fold:.10g} with {int(np.sum(branch.frozen))} "
                 f"resorbed cells, mode radius {branch.fold_mode_radius:.3g}, participation "
                 f"{branch.fold_participation:.3g}")
        if not follow_front:
            return finish("local_fold", f"local {where}: the innermost living cells collapse "
                          "and the body continues with a larger resorbed core, so this is not "
                          "the collapse boundary; use follow_front=True or the bisection of "
                          "analysis.phase.boundary")
        stages.append(FrontStage(branch.mu_fold, int(np.sum(branch.frozen)),
                                 branch.fold_mode_radius, branch.fold_participation))
        if len(stages) > max_stages:
            return finish("front_undecided", f"max_stages = {max_stages} local folds passed; "
                          f"last {where}")
        jump, x, collapsed = search.jump(branch, front_offset)
        if collapsed:
            return finish("fold", f"the front ran through the body: after the {where} no cell "
                          f"is left ({len(stages)} folds followed)", branch.mu_fold)
        if jump.outcome != "size_control":
            return finish("front_undecided", f"after the {where} the run at "
                          f"mu = {branch.mu_fold - front_offset:.8g} ended {jump.outcome!r} "
                          f"({jump.reason})")
        mu = branch.mu_fold - front_offset
