"""Sweeps of phase boundaries over ``chi``: :func:`boundary_sweep` and its result.

Each boundary point is a :func:`analysis.phase.boundary.find_boundary`. Along a sweep the points
of one side are run in chains of neighbouring ``chi``: each point starts from its predecessors'
offset from the analytic ``sigma* = 0`` line (a warm start), which cuts the runs per point; the
chains are fixed by the ``chi`` list, not by who runs them, so results are identical serially,
on worker processes, or on any :class:`concurrent.futures.Executor`
(:func:`analysis.runtime.parallel.parallel_map`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import REGIME_COLORS, as_chi_array, regions
from analysis.runtime.cache import ResultCache
from analysis.runtime.parallel import parallel_map, resolve_workers
from spheroid.results.display import RecordsDisplay
from spheroid.results.provenance import PROVENANCE_COLUMNS, provenance
from symbolic.errors import (
    TOL_RELATIVE_FLOOR,
    ParameterError,
    check_choice,
    check_instance,
    check_int,
    check_real,
)

from .boundary import ALL_SIDES, SIDES, STRATEGIES, BoundaryPoint, BoundaryProblem, find_boundary

__all__ = ["BoundarySweep", "boundary_sweep", "interval_width", "band_closed", "band_note",
           "answers_exactly", "second_collapse", "SWEEP_STRATEGIES", "REDUCED_MODEL",
           "PDE_MODEL"]


def _warm_start(problem: BoundaryProblem, side: str, tol: float,
                done: list[BoundaryPoint]) -> tuple[float | None, float | None]:
    """``(start, start_step)`` for the point ``problem.chi`` of a chain from the points ``done``
    before it: the offset from the analytic ``sigma* = 0`` line, extrapolated linearly in
    ``chi`` from the last two converged points (held constant from one). The first step is
    the error the same rule made at the last point (half the last offset if it had no
    prediction), at least ``0.9 tol``. ``(None, None)`` (a cold start) without a converged
    point before."""
    def line(chi):
        analytic = problem.varied(chi=chi).analytic()
        return analytic[1] if side == "unbounded" else analytic[0]

    known = [p for p in done if p.status == "converged"]
    if not known:
        return None, None
    last = known[-1]
    offsets = [p.mu - line(p.chi) for p in known[-2:]]
    if len(known) == 1:
        predicted = offsets[-1]
    else:
        slope = (offsets[1] - offsets[0]) / (known[-1].chi - known[-2].chi)
        predicted = offsets[1] + slope * (problem.chi - last.chi)
    before, _ = _warm_start(problem.varied(chi=last.chi), side, tol, known[:-1])
    missed = 0.5 * abs(offsets[-1]) if before is None else abs(last.mu - before)
    return line(problem.chi) + predicted, max(0.9 * tol, missed)


def _boundary_task(args) -> list[dict]:
    """Module-level worker for :func:`parallel_map`: a chain of cached boundary points at
    consecutive ``chi`` on one side, each warm-started from those before it, as plain data."""
    problem, chis, side, tol, strategy, cache_root, use_cache = args
    cache = ResultCache(cache_root, enabled=use_cache)
    done, out = [], []
    for chi in chis:
        here = problem.varied(chi=chi)
        start, step = _warm_start(here, side, tol, done)
        key = {"problem": here.key(), "side": side, "tol": tol, "strategy": strategy,
               "start": start, "start_step": step}
        value = cache.get_or_compute(
            "boundary", key, lambda: find_boundary(here, side, tol=tol, cache=cache,
                                                   strategy=strategy, start=start,
                                                   start_step=step).as_dict())
        done.append(BoundaryPoint.from_dict(value))
        out.append(value)
    return out


@dataclass(frozen=True, repr=False)
class BoundarySweep(RecordsDisplay):
    """Boundary points over ``chi``; ``rows()`` gives the command line's JSON rows,
    ``to_records()`` / ``table()`` a flat table (one row per point)."""

    problem: BoundaryProblem
    chi: tuple[float, ...]
    points: dict[tuple[float, str], BoundaryPoint]
    seconds: float
    #: which model answered (:data:`REDUCED_MODEL` or :data:`PDE_MODEL`)
    model: str = "spheroid: the radial PDE on N cells"

    #: the columns of :meth:`to_records` and :meth:`table`
    COLUMNS = ("chi", "side", "mu", "bracket_lo", "bracket_hi", "status", "reason", "runs",
               "cached_runs", "seconds", "tol", "upper_resorbed_fraction",
               "upper_resorbed_region", "sigma", "kappa", "load", "n", "band") \
        + PROVENANCE_COLUMNS

    def to_records(self) -> list[dict]:
        """One flat dict per boundary point (``chi`` in the order given, then the sides
        ``collapse``, ``survival`` if computed, ``unbounded``), with the keys :data:`COLUMNS`:
        scalars only (``None`` where undecided), ready for ``pandas.DataFrame(records)`` or a
        CSV writer. ``mu`` is the boundary (the middle of the final bracket
        ``[bracket_lo, bracket_hi]``); ``sigma``, ``kappa``, ``load`` and ``n`` are the
        problem's, and the model fields and the version are its provenance
        (:func:`spheroid.results.provenance.provenance`), so that records of two models stay apart.
        """
        problem = self.problem
        origin = provenance(problem)
        out = []
        for chi in self.chi:
            for side in ("collapse", "survival", "unbounded"):
                point = self.points.get((chi, side))
                if point is None:
                    continue
                out.append({"chi": chi, "side": side, "mu": point.mu,
                            "bracket_lo": point.bracket[0], "bracket_hi": point.bracket[1],
                            "status": point.status, "reason": point.reason,
                            "runs": point.runs, "cached_runs": point.cached_runs,
                            "seconds": point.seconds, "tol": point.tol,
                            "upper_resorbed_fraction": point.upper_resorbed_fraction,
                            "upper_resorbed_region": point.upper_resorbed_region,
                            "sigma": problem.sigma, "kappa": problem.kappa,
                            "load": problem.load, "n": problem.n,
                            "band": "closed" if self.band_closed(chi) else "open", **origin})
        return out

    def table(self) -> dict[str, list]:
        """:meth:`to_records` as a dict of columns (``{"chi": [...], "side": [...], ...}``)."""
        records = self.to_records()
        return {name: [r[name] for r in records] for name in self.COLUMNS}

    #: the columns a repr shows
    SHOWN = ("chi", "side", "mu", "status", "runs")

    def _title(self) -> str:
        p = self.problem
        return (f"BoundarySweep(sigma={p.sigma:g}, kappa={p.kappa:g}, load={p.load:g}; "
                f"{self.label()}; {len(self.points)} points, {self.seconds:.3g} s)")

    def band_closed(self, chi: float) -> bool:
        """Whether the size-control band at ``chi`` is closed (:func:`band_closed`)."""
        return band_closed(self.points[(chi, "collapse")], self.points[(chi, "unbounded")])

    def rows(self) -> list[dict]:
        """One row per ``chi``: the lines, their brackets and runs, and ``band`` (``"open"`` or
        ``"closed"``, with ``note`` where closed: :func:`band_closed`)."""
        out = []
        for chi in self.chi:
            lower, upper = self.points[(chi, "collapse")], self.points[(chi, "unbounded")]
            closed = band_closed(lower, upper)
            row = {"chi": chi, "mu_collapse": lower.mu, "mu_unbounded": upper.mu,
                   "band": "closed" if closed else "open",
                   "runs": lower.runs + upper.runs, "seconds": lower.seconds + upper.seconds,
                   "status": [lower.status, upper.status],
                   "brackets": [list(lower.bracket), list(upper.bracket)],
                   "resorbed_above_collapse": {"fraction": lower.upper_resorbed_fraction,
                                               "region": lower.upper_resorbed_region}}
            middle = self.points.get((chi, "survival"))
            if middle is not None:
                row["mu_survival"] = middle.mu
                row["runs"] += middle.runs
                row["seconds"] += middle.seconds
                row["status"].insert(1, middle.status)
                row["brackets"].insert(1, list(middle.bracket))
            again = None if closed else second_collapse(lower, upper)
            if closed:
                row["note"] = band_note(lower, upper)
            elif again is not None:
                row["collapse_below_unbounded"] = again
                row["note"] = (f"not monotone in mu*: the body collapses again at mu* = "
                               f"{again:.6g}, below the unbounded line; the size-control band "
                               "ends below it")
            out.append(row)
        return out

    def plot(self, ax=None, *, mu_range=None, chi_max=None, point=None, label=None,
             color=None, fill=None, legend=True):
        """Region diagram with the numeric boundaries (lines with dots) over the analytic
        ``sigma* = 0`` lines (dashed), regions coloured as in Fig. 7; returns the Axes.

        Sweeps compose: a second sweep drawn on the same Axes (another model, another grid)
        fills only its own size-control band, hatched and translucent, so the first stays
        visible; the analytic lines are drawn once and the legend has every entry once
        (:mod:`analysis.reduced.overlay`).

        Parameters
        ----------
        ax : matplotlib Axes or None (a new figure).
        mu_range : ``(mu_min, mu_max)``; default frames the lines with a margin.
        chi_max : top of the vertical axis; default ``max(chi)``.
        point : a ``(mu, chi)`` pair to mark with a black dot.
        label : legend entry of the numeric lines (default: the model, :meth:`label`).
        color : colour of the lines (default: black, then the overlay colours).
        fill : ``"regions"``, ``"band"`` or False (default: ``"regions"`` on an empty Axes,
            ``"band"`` over another diagram).
        legend : draw the Axes' legend.
        """
        import matplotlib.pyplot as plt

        from analysis.reduced.overlay import (
            GID,
            default_color,
            diagram_names,
            draw_diagram,
            has_diagram,
            one_legend,
        )

        if ax is None:
            _, ax = plt.subplots(figsize=(4.5, 3.5))
        first = not has_diagram(ax)
        chi = np.array(self.chi)

        def values(side):
            mus = [self.points[(c, side)].mu for c in chi]
            return np.array([np.nan if m is None else m for m in mus], float)  # gaps, not data

        lower, upper = values("collapse"), values("unbounded")
        model = ReducedModel("sphere", kappa=self.problem.kappa, load=self.problem.load)
        top = float(chi.max()) if chi_max is None else chi_max
        analytic = regions(model, np.linspace(0, top, 100))
        if mu_range is None:
            finite = np.concatenate((lower[np.isfinite(lower)], upper[np.isfinite(upper)],
                                     analytic.mu_collapse, analytic.mu_unbounded))
            pad = 0.15 * (finite.max() - finite.min())
            mu_range = (finite.min() - pad, finite.max() + pad)
        lo, hi = mu_range if first else ax.get_xlim()
        ok = np.isfinite(lower) & np.isfinite(upper)
        color = default_color(ax) if color is None else color
        draw_diagram(ax, chi[ok], lower[ok], upper[ok], (lo, hi), fill=fill, color=color,
                     label=self.label() if label is None else label, marker=".",
                     regime_colors=REGIME_COLORS)
        if first:
            ax.plot(analytic.mu_collapse, analytic.chi, "--", color="0.35", lw=0.9,
                    label=r"$\hat\sigma^*=0$ (analytic)", gid=GID + "-analytic")
            ax.plot(analytic.mu_unbounded, analytic.chi, "--", color="0.35", lw=0.9,
                    gid=GID + "-analytic")
            ax.set_xlim(lo, hi)
            ax.set_ylim(0, top)
            ax.set_xlabel(r"$\hat\mu^*$")
            ax.set_ylabel(r"$\hat\chi$")

        c, lw, up = chi[ok], lower[ok], upper[ok]
        ax.fill_betweenx(c, lo, lw, color=REGIME_COLORS["collapse"], lw=0, label="collapse")
        ax.fill_betweenx(c, lw, up, color=REGIME_COLORS["size_control"], lw=0,
                         label="size control")
        ax.fill_betweenx(c, up, hi, color=REGIME_COLORS["unbounded"], lw=0,
                         label="unbounded growth")
        ax.plot(lw, c, "k.-", lw=0.8, ms=3)
        ax.plot(up, c, "k.-", lw=0.8, ms=3)
        shut = [k for k, value in enumerate(c) if self.band_closed(float(value))]
        if shut:
            ax.plot(lw[shut], c[shut], "x", color="k", ms=6, mew=1.2,
                    label="no size-control band")
        ax.plot(analytic.mu_collapse, analytic.chi, "--", color="0.35", lw=0.9,
                label=r"$\hat\sigma^*=0$")
        ax.plot(analytic.mu_unbounded, analytic.chi, "--", color="0.35", lw=0.9)
        if point is not None:
            ax.plot([point[0]], [point[1]], "ko", ms=5)
        labels = diagram_names(ax)
        sigma = rf"$\hat\sigma^*={self.problem.sigma:g}$"
        ax.set_title(f"{sigma}: {labels[0]}" if len(labels) == 1 else
                     f"{sigma}: {len(labels)} models (legend)", fontsize=9)
        if legend:  # beside the diagram, not on it
            one_legend(ax, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
        return ax

    def label(self) -> str:
        """The model and grid of the sweep, as legends and titles name it
        (:func:`spheroid.results.provenance.model_label`): ``"paper model, N = 50"``."""
        from spheroid.results.provenance import model_label

        return f"{model_label(self.problem)}, N = {self.problem.n}"


def boundary_sweep(problem: BoundaryProblem, chi, *, tol: float | None = None,
                   cache: ResultCache | None = None, jobs: int = 1, executor=None,
                   progress: bool = False, survival: bool = False,
                   strategy: str = "auto", chain: int = 1) -> BoundarySweep:
    """The boundaries for every ``chi`` (``problem.chi`` is replaced), in parallel: collapse and
    unbounded, and survival too if ``survival``.

    Each side's ``chi`` values, in the order given, are cut into chains of ``chain``
    consecutive values; along a chain each point is warm-started from the points before it
    (:func:`find_boundary` with ``start`` and ``start_step``; ``chain = 1``: every point
    starts cold from the analytic line). The chains ``(side, chi...)`` are the tasks of
    :func:`analysis.runtime.parallel.parallel_map`: serially for ``jobs = 1``, on a process
    pool for ``jobs > 1``, or on any ``concurrent.futures.Executor`` or ``dask.distributed``
    ``Client`` (given as ``executor`` or as ``jobs``). The chains do not depend on who runs them, so the results are identical
    whatever runs them; more chains (a smaller ``chain``) give more parallel tasks and more
    cold starts.

    Warm starts are off by default (``chain = 1``). Where the long-time outcome is not monotone
    in ``mu*`` there is more than one transition, and a verified bracket started from a
    neighbour's offset can close on another one than the bracket started from the analytic
    line: in the paper-quality Fig. 7B sweep (chains of 6 from ``chi = 0``) the survival point at
    ``chi = 4`` closed on the unbounded line (2.77) instead of 0.94, after the points at
    ``chi <= 1``, where the two lines meet. Use ``chain > 1`` only for a line known to be a
    single transition over the swept range.

    Parameters
    ----------
    strategy : ``"auto"`` (default): the exact reduced model where it is the answer
        (:func:`answers_exactly`: ``sigma* = 0`` and a uniform start in the basin), else
        ``"secant"``; ``"reduced"`` insists on the reduced model (a ``ParameterError`` where it
        does not answer); ``"secant"`` or ``"bisection"`` run the spheroid
        (:func:`find_boundary`).
    chain : points per chain, an integer >= 1.
    """
    check_instance("problem", problem, BoundaryProblem)
    check_choice("strategy", strategy, SWEEP_STRATEGIES)
    chain = check_int("chain", chain, lower=1)
    chis = tuple(float(c) for c in np.atleast_1d(as_chi_array(chi, max_ndim=1)))
    tol = check_real("tol", problem.line_tol() if tol is None else tol, lower=TOL_RELATIVE_FLOOR)
    check_instance("cache", cache, ResultCache, allow_none=True)
    jobs, executor = resolve_workers(jobs, executor)
    if strategy == "auto":
        strategy = "reduced" if answers_exactly(problem) else STRATEGIES[0]
    if strategy == "reduced":
        if not answers_exactly(problem):
            raise ParameterError("`strategy` = 'reduced': the reduced model answers only for "
                                 "sigma* = 0 and a uniform start g0 >= 1/2 (got sigma* = "
                                 f"{problem.sigma:g}, g0 = {problem.g0:g})")
        return _reduced_sweep(problem, chi, survival)
    cache = ResultCache(enabled=False) if cache is None else cache
    sides = ALL_SIDES if survival else SIDES
    tasks = [(problem, chis[i:i + chain], side, float(tol), strategy, str(cache.root),
              cache.enabled) for side in sides for i in range(0, len(chis), chain)]
    start = time.perf_counter()
    results = parallel_map(_boundary_task, tasks, jobs=jobs, executor=executor,
                           progress=progress, label=f"boundaries sigma*={problem.sigma:g}")
    points = {(chi, task[2]): BoundaryPoint.from_dict(r)
              for task, values in zip(tasks, results) for chi, r in zip(task[1], values)}
    return BoundarySweep(problem, chis, points, time.perf_counter() - start, PDE_MODEL)


#: the strategies of :func:`boundary_sweep`: the bracket searches of :func:`find_boundary`, the
#: exact reduced model, or the choice between them
SWEEP_STRATEGIES = ("auto", "reduced") + STRATEGIES
#: what :attr:`BoundarySweep.model` says for each kind of answer
REDUCED_MODEL = "reduced: the homogeneous sphere (exact, eq:homogeneous-dynamics-short)"
PDE_MODEL = "spheroid: the radial PDE on N cells"


def answers_exactly(problem: BoundaryProblem) -> bool:
    """True where the reduced model of the homogeneous sphere is the exact answer: with
    ``sigma* = 0`` a uniform start stays uniform in every variant of the model (the core
    ramp, the current-configuration anisotropy and the gradient energy all vanish on it), and
    from ``g0 >= 1/2`` (above the unstable root, which lies below ``1/2``) its outcome is that of
    the scalar ODE: collapse below ``mu*_c = -5 chi/54 - c_hat``, unbounded above
    ``chi/2 - c_hat``."""
    return problem.sigma == 0.0 and problem.g0 >= 0.5


def _reduced_sweep(problem: BoundaryProblem, chi, survival: bool) -> BoundarySweep:
    """The lines of the reduced model as exact points (bracket of width 0, no runs)."""
    start = time.perf_counter()
    chis = tuple(float(c) for c in np.atleast_1d(as_chi_array(chi, max_ndim=1)))
    points = {}
    for value in chis:
        collapse, unbounded = problem.varied(chi=value).analytic()
        for side, mu in (("collapse", collapse), ("survival", collapse),
                         ("unbounded", unbounded)):
            if side == "survival" and not survival:
                continue
            points[(value, side)] = BoundaryPoint(
                value, side, mu, (mu, mu), "converged", "exact: the reduced model of the "
                "homogeneous sphere (sigma* = 0, uniform start)", 0, 0, 0.0, 0.0, ())
    return BoundarySweep(problem, chis, points, time.perf_counter() - start, REDUCED_MODEL)


def band_closed(collapse: BoundaryPoint, unbounded: BoundaryPoint) -> bool:
    """True if the two lines leave no size-control band (at the resolution of their brackets):
    exact lines that meet; brackets that touch or overlap (a band, if any, narrower than them);
    or a run at the upper end of the collapse bracket that grew without bound, with no run of
    either search between the two brackets' outer ends in size control. A collapse at the lower end of the unbounded bracket alone does not
    close the band: the outcome need not be monotone in ``mu*`` (:func:`second_collapse`)."""
    if collapse.mu is None or unbounded.mu is None:
        return False
    if not collapse.history and not unbounded.history:
        return unbounded.mu <= collapse.mu
    if collapse.bracket[1] >= unbounded.bracket[0]:
        return True
    lo, hi = collapse.bracket[0], unbounded.bracket[1]
    if any(lo <= m <= hi and o == "size_control"
           for m, o in collapse.history + unbounded.history):
        return False
    return _outcome_at(collapse, collapse.bracket[1]) == "unbounded"


def second_collapse(collapse: BoundaryPoint, unbounded: BoundaryPoint) -> float | None:
    """The ``mu*`` of a run that collapsed completely above a size-controlled run, below the
    unbounded line (the largest such), or None: the outcome is then not monotone in ``mu*``
    and the size-control band ends below the unbounded line."""
    runs = collapse.history + unbounded.history
    controlled = [m for m, o in runs if o == "size_control"]
    if not controlled or unbounded.mu is None:
        return None
    again = [m for m, o in runs if o == "collapse" and min(controlled) < m < unbounded.mu]
    return max(again) if again else None


def _outcome_at(point: BoundaryPoint, mu: float) -> str | None:
    return next((o for m, o in reversed(point.history) if m == mu), None)


def band_note(collapse: BoundaryPoint, unbounded: BoundaryPoint) -> str:
    """The text of a closed band (:func:`band_closed`) for tables, JSON and plots."""
    if not collapse.history and not unbounded.history:  # exact lines
        return (f"no size-control band: the lines meet (collapse at mu* = {collapse.mu:.6g}, "
                f"unbounded growth at mu* = {unbounded.mu:.6g}, exact)")
    lo, hi = collapse.bracket[0], unbounded.bracket[1]
    runs = _outcome_at(collapse, collapse.bracket[1]) == "unbounded"
    why = ("the run at the upper end of the collapse bracket grew without bound" if runs
           else "the two brackets touch, so any band is narrower than them")
    return (f"no size-control band: mu* = {lo:.6g} collapses and mu* = {hi:.6g} grows without "
            f"bound, and {why}")


def interval_width(sweep: BoundarySweep, chi: float) -> float | None:
    """``mu_unbounded - mu_collapse`` at ``chi`` (None if a point is undecided)."""
    lower, upper = sweep.points[(chi, "collapse")].mu, sweep.points[(chi, "unbounded")].mu
    if lower is None or upper is None:
        return None
    return upper - lower
