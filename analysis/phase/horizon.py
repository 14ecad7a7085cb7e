"""A finite-horizon phase boundary: the ``mu*`` at which a stated share of the body is resorbed
at the observation time ``T``.

The long-time lines of :mod:`analysis.phase.boundary` move with the grid without limit for
``sigma* != 0`` (docs/numerics.md, "Phase boundaries with sigma* != 0"). Here each run ends at
``T`` (``simulate(observe_at=T)``, :mod:`spheroid.results.horizon`) and the boundary is where the
resorbed fraction at ``T`` (by initial volume, interpolated) crosses ``share`` (default 1/2):
below it more than ``share`` is resorbed at ``T`` (the lower side), above it at most ``share``.

:func:`find_horizon_boundary` returns a bracket ``[lo, hi]`` of width at most ``tol`` whose ends
are verified runs on either side, as :func:`analysis.phase.boundary.find_boundary` does; ``mu`` is
its midpoint, ``mu_interpolated`` the regula-falsi root inside it. Which side a collapsed,
unbounded or failed run is on, and how the bracket is searched and refined: docs/boundary_search.md,
"Finite-horizon lines". The grid error is not in ``tol``: measure it with ``sizecontrol
convergence --observe-at T --boundary`` (measurements: docs/numerics.md, "Finite horizon").
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

from analysis.phase.boundary import BoundaryProblem, _converged_message
from analysis.runtime.cache import ResultCache
from analysis.runtime.fingerprint import code_fingerprint
from symbolic.errors import TOL_RELATIVE_FLOOR, check_instance, check_int, check_real

__all__ = ["HorizonRecord", "HorizonPoint", "observe", "find_horizon_boundary", "horizon_sweep"]


@dataclass(frozen=True)
class HorizonRecord:
    """One run observed at ``T`` (what the cache stores): its
    :class:`~spheroid.results.horizon.HorizonState` in brief."""

    mu: float
    status: str
    outcome: str
    t: float
    resorbed_fraction: float
    front_radius: float
    volume_ratio: float
    seconds: float
    cached: bool = False


def _observe_once(problem: BoundaryProblem, mu: float, observe_at: float) -> dict:
    start = time.perf_counter()
    run = problem.simulate(mu, observe_at=observe_at)
    state = run.horizon()
    return {"status": state.status, "outcome": run.outcome, "t": state.t,
            "resorbed_fraction": state.resorbed_fraction, "front_radius": state.front_radius,
            "volume_ratio": state.volume_ratio, "seconds": time.perf_counter() - start}


def observe(problem: BoundaryProblem, mu: float, observe_at: float,
            cache: ResultCache | None = None) -> HorizonRecord:
    """The run of ``problem`` at ``mu`` observed at ``observe_at`` (cached)."""
    cache = ResultCache(enabled=False) if cache is None else cache
    key = {"problem": problem.key(), "horizon": code_fingerprint(__name__), "mu": float(mu),
           "observe_at": float(observe_at)}
    hits = cache.hits
    value = cache.get_or_compute("horizon", key, lambda: _observe_once(problem, mu, observe_at))
    return HorizonRecord(mu=float(mu), cached=cache.hits > hits, **value)


@dataclass(frozen=True)
class HorizonPoint:
    """One finite-horizon boundary point with its evidence.

    Attributes
    ----------
    mu : midpoint of the final bracket (None unless ``status == "converged"``).
    mu_interpolated : the regula-falsi root of the final bracket (None likewise).
    bracket : ``(lo, hi)``: more than ``share`` resorbed at ``T`` at ``lo``, at most ``share``
        at ``hi`` (verified runs); ``fractions`` their resorbed fractions.
    status : ``"converged"`` (bracket at most ``tol`` wide) or ``"undecided"``; ``reason``.
    runs : runs used (``cached_runs`` of them from the cache); ``seconds`` spent.
    history : ``(mu, resorbed fraction, status)`` of every run, in order.
    """

    chi: float
    sigma: float
    n: int
    observe_at: float
    share: float
    mu: float | None
    mu_interpolated: float | None
    bracket: tuple
    fractions: tuple
    status: str
    reason: str
    runs: int
    cached_runs: int
    seconds: float
    tol: float
    history: tuple

    def as_dict(self) -> dict:
        data = asdict(self)
        data["bracket"], data["fractions"] = list(self.bracket), list(self.fractions)
        data["history"] = [list(h) for h in self.history]
        return data


def _root(a: HorizonRecord, b: HorizonRecord, share: float) -> float | None:
    """Zero of the line through ``(mu, fraction - share)`` of ``a`` and ``b`` (None if flat)."""
    fa, fb = a.resorbed_fraction - share, b.resorbed_fraction - share
    if fa == fb or a.mu == b.mu:
        return None
    return a.mu - fa * (b.mu - a.mu) / (fb - fa)


def find_horizon_boundary(problem: BoundaryProblem, observe_at: float, *, share: float = 0.5,
                          tol: float = 1e-3, cache: ResultCache | None = None,
                          max_bracket_steps: int = 12, check=None, start: float | None = None,
                          start_step: float | None = None) -> HorizonPoint:
    """The ``mu*`` at which the resorbed fraction at ``observe_at`` crosses ``share``, as a
    verified bracket of width at most ``tol`` (docs/boundary_search.md, "Finite-horizon lines").

    Parameters
    ----------
    problem : the boundary problem (its ``t_end`` and ``max_t_end`` are not used: every run
        ends at ``observe_at``).
    observe_at : observation time ``T > 0``.
    share : resorbed share of the initial volume in ``(0, 1)`` (default 1/2).
    tol : width of the final bracket in ``mu*``.
    cache : result cache (None: no caching).
    max_bracket_steps : runs allowed while searching for the bracket.
    check : optional ``check(lo_record, hi_record)`` called on every bracket (tests).
    start, start_step : first ``mu*`` (default: the analytic ``sigma* = 0`` collapse line plus
        0.15 times the analytic size-control interval, docs/boundary_search.md) and
        first step of the bracket search (default: a twentieth of the analytic size-control
        interval, at least 0.1).
    """
    check_instance("problem", problem, BoundaryProblem)
    observe_at = check_real("observe_at", observe_at, lower=0.0, lower_open=True)
    share = check_real("share", share, lower=0.0, upper=1.0, lower_open=True, upper_open=True)
    tol = check_real("tol", tol, lower=TOL_RELATIVE_FLOOR)
    check_instance("cache", cache, ResultCache, allow_none=True)
    check_int("max_bracket_steps", max_bracket_steps, lower=1)
    cache = ResultCache(enabled=False) if cache is None else cache
    clock = time.perf_counter()
    analytic = problem.analytic()
    width = max(analytic[1] - analytic[0], 0.0)
    step = max(0.05 * width, 0.1)
    guess = analytic[0] + 0.15 * width if start is None else check_real("start", start)
    if start_step is not None:
        step = check_real("start_step", start_step, lower=0.0, lower_open=True)
    records = []

    def run(mu):
        record = observe(problem, mu, observe_at, cache)
        records.append(record)
        return record

    def upper(record):
        return record.resorbed_fraction <= share

    def unknown(record):  # failed before T with at most ``share`` resorbed: either side
        return record.status == "failed" and upper(record)

    def finish(status, reason, lo=None, hi=None):
        done = status == "converged"
        root = None if not done else _root(lo, hi, share)
        return HorizonPoint(
            chi=problem.chi, sigma=problem.sigma, n=problem.n, observe_at=observe_at,
            share=share, mu=0.5 * (lo.mu + hi.mu) if done else None,
            mu_interpolated=(0.5 * (lo.mu + hi.mu) if root is None else root) if done else None,
            bracket=(None, None) if lo is None else (lo.mu, hi.mu),
            fractions=(None, None) if lo is None else (lo.resorbed_fraction,
                                                         hi.resorbed_fraction),
            status=status, reason=reason, runs=len(records),
            cached_runs=sum(r.cached for r in records), seconds=time.perf_counter() - clock,
            tol=tol, history=tuple((r.mu, r.resorbed_fraction, r.status) for r in records))

    def failed(record):
        return (f"mu = {record.mu:.6g}: the run failed before T = {observe_at:g} (t = "
                f"{record.t:g}) with the share {record.resorbed_fraction:.3g} <= {share:g} "
                "resorbed")

    delta = 0.45 * tol
    current = run(guess)
    if unknown(current):
        return finish("undecided", failed(current))
    previous = None  # the run before ``current`` on the same side
    lo = hi = None
    for _ in range(max_bracket_steps):
        direction = -1.0 if upper(current) else 1.0
        x = None
        if previous is not None:
            root = _root(current, previous, share)
            if root is not None and 0 < direction * (root - current.mu) <= step:
                x = root + direction * delta
        if x is None:
            x = current.mu + direction * step
            step *= 2.0
        candidate = run(x)
        if unknown(candidate):
            return finish("undecided", failed(candidate))
        if upper(candidate) == upper(current):
            previous, current = current, candidate
            continue
        lo, hi = (candidate, current) if upper(current) else (current, candidate)
        break
    if lo is None:
        return finish("undecided", f"no crossing of the share {share:g} within "
                      f"{max_bracket_steps} steps from mu = {guess:.6g}")
    if check is not None:
        check(lo, hi)
    widths = [hi.mu - lo.mu]
    bisect = False
    while hi.mu - lo.mu > tol and lo.mu < 0.5 * (lo.mu + hi.mu) < hi.mu:  # float resolution
        margin = 0.05 * tol
        root = None if bisect else _root(lo, hi, share)
        if root is None:
            x = 0.5 * (lo.mu + hi.mu)
        else:
            below, above = root - delta, root + delta
            if below <= lo.mu + margin:
                x = min(above, hi.mu - margin)
            elif above >= hi.mu - margin:
                x = max(below, lo.mu + margin)
            else:  # the probe that shrinks the bracket more if the root is right
                x = below if below - lo.mu >= hi.mu - above else above
        if not lo.mu < x < hi.mu:
            x = 0.5 * (lo.mu + hi.mu)
        middle = run(x)
        if unknown(middle):
            return finish("undecided", failed(middle), lo, hi)
        if upper(middle):
            hi = middle
        else:
            lo = middle
        if check is not None:
            check(lo, hi)
        widths.append(hi.mu - lo.mu)
        bisect = root is not None and len(widths) >= 3 and widths[-1] > 0.5 * widths[-3]
    return finish("converged", _converged_message(lo, hi, tol), lo, hi)


def _horizon_task(args) -> dict:
    """Module-level worker of :func:`horizon_sweep`: one point, as plain data, with its
    provenance (:func:`spheroid.results.provenance.provenance`)."""
    from spheroid.results.provenance import provenance

    problem, observe_at, share, tol, cache_root, use_cache = args
    cache = ResultCache(cache_root, enabled=use_cache)
    point = find_horizon_boundary(problem, observe_at, share=share, tol=tol, cache=cache)
    return {**point.as_dict(), **provenance(problem)}


def horizon_sweep(problem: BoundaryProblem, chis, observe_at: float, *, share: float = 0.5,
                  tol: float = 1e-3, cache: ResultCache | None = None, jobs: int = 1,
                  executor=None, progress: bool = False) -> list[dict]:
    """:func:`find_horizon_boundary` at every ``chi`` of ``chis`` (``problem.chi`` replaced),
    serially or in parallel (:func:`analysis.runtime.parallel.parallel_map`), as the
    :meth:`HorizonPoint.as_dict` of each with its provenance (the version, the model and its
    fields), in the order of ``chis``."""
    from analysis.runtime.parallel import parallel_map, resolve_workers

    check_instance("problem", problem, BoundaryProblem)
    observe_at = check_real("observe_at", observe_at, lower=0.0, lower_open=True)
    share = check_real("share", share, lower=0.0, upper=1.0, lower_open=True, upper_open=True)
    tol = check_real("tol", tol, lower=TOL_RELATIVE_FLOOR)
    check_instance("cache", cache, ResultCache, allow_none=True)
    cache = ResultCache(enabled=False) if cache is None else cache
    jobs, executor = resolve_workers(jobs, executor)
    tasks = [(problem.varied(chi=float(chi)), observe_at, share, tol, str(cache.root),
              cache.enabled) for chi in chis]
    return parallel_map(_horizon_task, tasks, jobs=jobs, executor=executor, progress=progress,
                        label=f"resorbed share {share:g} at T = {observe_at:g}")
