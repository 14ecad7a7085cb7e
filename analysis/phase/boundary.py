"""Phase boundaries of the full spheroid from verified brackets of long-time outcomes.

For a :class:`BoundaryProblem` (the physical point but ``mu*``, its run options and start), the
boundaries are the transitions of the long-time outcome of :func:`spheroid.solver.simulate` as
``mu*`` grows: ``mu_collapse`` (below it every cell is resorbed), ``mu_survival`` (below it more
than half of the body by initial volume is resorbed) and ``mu_unbounded`` (above it growth is
unbounded). Each is found on a bracket ``[lo, hi]`` whose ends are *verified* to have the lower
and the upper outcome at every step, and reported once ``hi - lo <= tol``; the search starts at
the analytic ``sigma* = 0`` line of the homogeneous sphere (:mod:`analysis.reduced.regions`).
Strategies: ``"secant"`` (default; a per-run indicator extrapolated to zero, straddled) and
``"bisection"``, with the same guarantee. Undecided runs are repeated with 4x the end time up to
``RunOptions.max_t_end``. Every run and point is cached (:mod:`analysis.runtime.cache`), keyed
by the problem and the code's fingerprint.

The method in full (indicator laws, partially collapsed bodies, survival across the unbounded
line, the resolution set by ``steady_rate``, with their measurements): docs/boundary_search.md.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import asdict, dataclass, field, fields, replace

import numpy as np

from analysis.phase import STRATEGIES
from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import regions
from analysis.runtime.cache import ResultCache
from analysis.runtime.fingerprint import code_fingerprint
from spheroid.model.discretization import resorbed_size_for
from spheroid.integrate.outcome import OutcomeOptions
from spheroid.integrate.options import RunOptions
from spheroid.model.parameters import SpheroidParameters
from spheroid.integrate.presets import preset
from spheroid.solver import simulate
from symbolic.errors import (
    MAGNITUDE_MAX,
    TOL_RELATIVE_FLOOR,
    ParameterError,
    check_choice,
    check_instance,
    check_int,
    check_real,
)

__all__ = ["SIDES", "ALL_SIDES", "STRATEGIES", "SURVIVAL_RESORBED_FRACTION", "BoundaryProblem",
           "RunRecord", "BoundaryPoint", "classify", "find_boundary"]

#: the boundaries: complete collapse, survival of at least half the body, unbounded growth
SIDES = ("collapse", "unbounded")
ALL_SIDES = ("collapse", "survival", "unbounded")
#: largest resorbed fraction (of the initial volume) of a body that "survives"
SURVIVAL_RESORBED_FRACTION = 0.5
_PARAM_NAMES = frozenset(f.name for f in fields(SpheroidParameters)) - {"mu"}
_OPTION_NAMES = frozenset(f.name for f in fields(RunOptions))


@dataclass(frozen=True)
class BoundaryProblem:
    """Everything that fixes a boundary point except ``mu*`` and the side.

    The classmethod :meth:`of` builds a problem from the fields of both objects as keywords;
    :meth:`varied` changes any of them (``dataclasses.replace`` on the object that holds it).
    The fields of ``params`` and ``options`` read as attributes (``problem.chi``,
    ``problem.n``).

    Parameters
    ----------
    params : the physical point (:class:`~spheroid.model.parameters.SpheroidParameters`); its ``mu``
        is the one varied (stored as 0).
    options : grid, tolerances, end time and integrator of every run
        (:class:`~spheroid.integrate.options.RunOptions`, resolved against its accuracy preset).
        ``t_end`` is the first end time of a run, ``max_t_end`` the largest after
        extensions (x4 each).
    g0 : uniform initial ``|G|`` (the basin of the stable state must contain it).
    outcome : terminal conditions of the runs (default: the steady-state threshold of
        ``options``). Its ``resorbed_size`` must reach the top of the resorption floor's damping
        band (:func:`spheroid.model.discretization.resorbed_size_for`; above ``1e-6`` only for a high
        ``necrotic_floor``): the default is raised to it, an explicit ``outcome`` below it is
        refused.
    """

    params: SpheroidParameters = field(default_factory=SpheroidParameters)
    options: RunOptions = field(default_factory=RunOptions)
    g0: float = 1.0
    outcome: OutcomeOptions | None = None

    def __post_init__(self):
        check_instance("params", self.params, SpheroidParameters)
        check_instance("options", self.options, RunOptions)
        object.__setattr__(self, "params", replace(self.params, mu=0.0))
        object.__setattr__(self, "options", self.options.resolved())
        lines = self.analytic()  # where the search starts: inside the range of mu*
        if not max(abs(v) for v in lines) <= MAGNITUDE_MAX:
            raise ParameterError(
                f"`load` = {self.load:g} (kappa = {self.kappa:g}, chi = {self.chi:g}) puts the "
                f"boundaries at mu* = {lines[0]:.6g} and {lines[1]:.6g}, outside the valid "
                f"range |mu*| <= {MAGNITUDE_MAX:g}")
        resorbed = resorbed_size_for(self.params.necrotic_floor)
        if self.outcome is None:
            object.__setattr__(self, "outcome", self._default_outcome())
        check_instance("outcome", self.outcome, OutcomeOptions)
        if self.outcome.resorbed_size < resorbed:
            raise ParameterError(
                f"`outcome.resorbed_size` = {self.outcome.resorbed_size:g} is below the top of "
                f"the damping band of `necrotic_floor` = {self.necrotic_floor:g} ({resorbed:g}): "
                "cells parked in the band would count as living")
        check_real("g0", self.g0, lower=0.0, lower_open=True)

    def _default_outcome(self) -> OutcomeOptions:
        return OutcomeOptions(steady_rate=self.options.steady_rate,
                              resorbed_size=resorbed_size_for(self.params.necrotic_floor))

    @classmethod
    def of(cls, **values) -> "BoundaryProblem":
        """The problem from keywords: the fields of ``SpheroidParameters`` (``mu`` excepted),
        of ``RunOptions``, ``g0`` and ``outcome``; each goes to the object that holds it."""
        outcome = values.pop("outcome", None)
        problem = cls().varied(**values)
        return problem if outcome is None else replace(problem, outcome=outcome)

    def varied(self, **changes) -> "BoundaryProblem":
        """This problem with some fields of ``params``, ``options`` or its own changed."""
        physics = {k: changes.pop(k) for k in list(changes) if k in _PARAM_NAMES}
        numerics = {k: changes.pop(k) for k in list(changes) if k in _OPTION_NAMES}
        unknown = sorted(set(changes) - {"g0", "outcome"})
        if unknown:
            raise ParameterError(f"`{unknown[0]}` is not a parameter of a boundary problem")
        if "outcome" not in changes and self.outcome == self._default_outcome():
            changes["outcome"] = None  # the default follows the floor and the steady rate
        return replace(self, params=replace(self.params, **physics),
                       options=replace(self.options, **numerics), **changes)

    def __getattr__(self, name):
        if name in _PARAM_NAMES:
            return getattr(self.params, name)
        if name in _OPTION_NAMES:
            return getattr(self.options, name)
        raise AttributeError(f"'BoundaryProblem' object has no attribute {name!r}")

    def line_tol(self) -> float:
        """The default bracket width of a phase line: the ``boundary_tol`` of the accuracy
        preset of ``options``."""
        return preset(self.options.accuracy).boundary_tol

    def params_at(self, mu: float) -> SpheroidParameters:
        """The physical parameters at ``mu*``."""
        return replace(self.params, mu=mu)

    def simulate(self, mu: float, **options):
        """One run of the problem at ``mu*`` (:func:`spheroid.solver.simulate` with the problem's
        grid, start, integrator and outcome test; ``options``: ``t_end`` or ``observe_at``),
        keeping only the few records a classification needs."""
        return simulate(self.params_at(mu), self.options, g0=self.g0, outcome=self.outcome,
                        max_records=4, **options)

    def key(self) -> dict:
        """Plain-data form of the problem for cache keys."""
        data = asdict(self)
        data["fingerprint"] = code_fingerprint(__name__)
        return data

    def analytic(self) -> tuple[float, float]:
        """The ``sigma* = 0`` boundaries of the homogeneous sphere at this ``(chi, kappa, p)``."""
        d = regions(ReducedModel("sphere", kappa=self.kappa, load=self.load), [self.chi])
        return float(d.mu_collapse[0]), float(d.mu_unbounded[0])


@dataclass(frozen=True)
class RunRecord:
    """The classified long-time outcome of one run (what the cache stores)."""

    mu: float
    outcome: str
    t_final: float
    t_end: float
    reason: str
    volume_ratio: float
    resorbed_fraction: float
    resorbed_region: str
    seconds: float
    cached: bool = False


def _run_once(problem: BoundaryProblem, mu: float, t_end: float) -> dict:
    start = time.perf_counter()
    run = problem.simulate(mu, t_end=t_end)
    final = run.profiles()
    return {"outcome": run.outcome, "t_final": run.t_final, "t_end": t_end,
            "reason": run.reason, "volume_ratio": float(run.volume_ratio[-1]),
            "resorbed_fraction": final.resorbed_fraction,
            "resorbed_region": final.resorbed_region,
            "seconds": time.perf_counter() - start}


def classify(problem: BoundaryProblem, mu: float, cache: ResultCache | None = None) -> RunRecord:
    """The long-time outcome at ``mu``, extending undecided runs' end time by 4x up to
    ``problem.max_t_end`` (cached per run)."""
    cache = ResultCache(enabled=False) if cache is None else cache
    t_end = problem.t_end
    while True:
        key = {"problem": problem.key(), "mu": float(mu), "t_end": t_end}
        hits = cache.hits
        value = cache.get_or_compute("outcome", key, lambda: _run_once(problem, mu, t_end))
        record = RunRecord(mu=float(mu), cached=cache.hits > hits, **value)
        if record.outcome != "undecided" or "end time" not in record.reason:
            return record
        if t_end * 4 > problem.max_t_end:
            return record
        t_end *= 4


def _probe(run, x: float, tol: float, hi: RunRecord) -> RunRecord:
    """The run at ``x``; if it is undecided (a probe on, or extremely near, the boundary
    itself), the run once more a seventh of ``tol`` off it, inside the bracket."""
    middle = run(x)
    if middle.outcome == "undecided":
        middle = run(x + tol / 7.0 if x + tol / 7.0 < hi.mu else x - tol / 7.0)
    return middle


def _narrowed(side: str, lo: RunRecord, hi: RunRecord, middle: RunRecord, check):
    """The bracket ``(lo, hi)`` with ``middle`` replacing the end on its side (checked)."""
    if _is_upper(side, middle):
        hi = middle
    else:
        lo = middle
    if check is not None:
        check(lo, hi)
    return lo, hi


def _converged_message(lo: RunRecord, hi: RunRecord, tol: float) -> str:
    """Why a search ended converged: the bracket is within ``tol``, or it is two neighbouring
    floats (the resolution of ``mu*`` there)."""
    width = hi.mu - lo.mu
    if width <= tol:
        return f"bracket width {width:.3g} <= tol {tol:g}"
    return f"bracket width {width:.3g}: two neighbouring floats, the resolution at mu*"


def _settle_survival(run, lo, hi, tol, check, finish):
    """The survival bracket's step across the unbounded line (:func:`_across_unbounded`):
    ``(lo, hi, point)`` with ``point`` the finished boundary point if that step decided it
    (converged on the unbounded line, or undecided on a failed run), else None."""
    lo, hi, decided, failure = _across_unbounded(run, lo, hi, tol, check)
    if failure is not None:
        return lo, hi, finish("undecided", f"mu = {failure.mu:.6g}: {failure.reason}", lo, hi,
                              hi)
    if decided is not None:
        return lo, hi, finish("converged", decided, lo, hi, hi)
    return lo, hi, None


def _across_unbounded(run, lo: RunRecord, hi: RunRecord, tol: float, check):
    """The survival bracket ``(lo, hi)`` when its upper end is unbounded and its lower end
    bounded: it contains the unbounded line, where runs grow too slowly to be decided
    (docs/boundary_search.md, Survival and unbounded growth). The unbounded line is found
    inside it first (a bracket of width ``<= tol``); then, if the bounded end of that bracket
    has more than half of the body resorbed, the survival line *is* the unbounded line
    (decided), else the survival search goes on below it, between ``lo`` and that bounded
    survivor.

    Returns ``(lo, hi, reason, failure)``: the survival bracket, a reason if it is decided,
    and the undecided run that stopped the search (else None)."""
    if lo.outcome == "unbounded" or hi.outcome != "unbounded":
        return lo, hi, None, None
    below, above = lo, hi  # bounded / unbounded
    while above.mu - below.mu > tol and below.mu < 0.5 * (below.mu + above.mu) < above.mu:
        middle = _probe(run, 0.5 * (below.mu + above.mu), tol, above)
        if middle.outcome == "undecided":
            return lo, hi, None, middle
        below, above = _narrowed("unbounded", below, above, middle, None)
    if _is_upper("survival", below):  # a bounded survivor: the survival line lies below
        hi = below
        if check is not None:
            check(lo, hi)
        return lo, hi, None, None
    if check is not None:
        check(below, above)
    fraction = ("every cell resorbed" if below.outcome == "collapse" else
                f"a resorbed fraction {below.resorbed_fraction:.4g} > "
                f"{SURVIVAL_RESORBED_FRACTION:g}")
    return below, above, (f"the survival line is the unbounded line (bracket width "
                          f"{above.mu - below.mu:.3g} <= tol {tol:g}): no bounded state with "
                          f"at least half of the body alive below it ({fraction} at its "
                          f"bounded end), unbounded growth above it"), None


def _is_upper(side: str, record: RunRecord) -> bool:
    """Does the run lie on the upper (larger mu) side of the boundary ``side``?"""
    if side == "collapse":
        return record.outcome != "collapse"
    if side == "survival":  # unbounded growth lies above the survival line, whatever resorbed
        return record.outcome == "unbounded" or (
            record.outcome == "size_control"
            and record.resorbed_fraction <= SURVIVAL_RESORBED_FRACTION)
    return record.outcome == "unbounded"


@dataclass(frozen=True)
class BoundaryPoint:
    """One boundary point with its evidence.

    Attributes
    ----------
    mu : midpoint of the final bracket (``None`` if undecided).
    bracket : ``(lo, hi)``, verified outcomes at both ends (``lo`` lower, ``hi`` upper).
    status : ``"converged"`` (bracket narrower than ``tol``) or ``"undecided"``.
    runs : runs used (``cached_runs`` of them from the cache); ``seconds`` spent.
    history : ``(mu, outcome)`` of every run, in order.
    """

    chi: float
    side: str
    mu: float | None
    bracket: tuple[float, float] | tuple[None, None]
    status: str
    reason: str
    runs: int
    cached_runs: int
    seconds: float
    tol: float
    history: tuple[tuple[float, str], ...]
    upper_resorbed_fraction: float = 0.0
    upper_resorbed_region: str = "none"

    def as_dict(self) -> dict:
        data = asdict(self)
        data["bracket"] = list(self.bracket)
        data["history"] = [list(h) for h in self.history]
        return data

    @classmethod
    def from_dict(cls, data: dict) -> "BoundaryPoint":
        data = dict(data)
        data["bracket"] = tuple(data["bracket"])
        data["history"] = tuple(tuple(h) for h in data["history"])
        return cls(**data)


def find_boundary(problem: BoundaryProblem, side: str, *, tol: float | None = None,
                  cache: ResultCache | None = None, max_bracket_steps: int = 12,
                  check=None, strategy: str = "secant", start: float | None = None,
                  start_step: float | None = None) -> BoundaryPoint:
    """One boundary as a verified bracket of width at most ``tol``.

    Parameters
    ----------
    problem : the boundary problem.
    side : ``"collapse"``, ``"survival"`` or ``"unbounded"``.
    tol : width of the final bracket in ``mu*`` (None: the ``boundary_tol`` of the problem's
        accuracy preset, :meth:`BoundaryProblem.line_tol`).
    cache : result cache (None: no caching).
    max_bracket_steps : steps allowed while searching for the bracket.
    check : optional callable ``check(lo_record, hi_record)`` called after every step (tests use
        it to verify the bracket invariant).
    strategy : ``"secant"`` (default) or ``"bisection"``, see :data:`STRATEGIES` and
        docs/boundary_search.md (Strategies). Both return a bracket with the same guarantee.
    start : first ``mu*`` to run (None: the analytic ``sigma* = 0`` line). A sweep passes the
        value predicted from its neighbouring ``chi`` (warm start).
    start_step : first step of the bracket search from ``start`` (None: a twentieth of the
        analytic size-control interval, at least 0.1, the cold default; with ``start`` given
        it is at least ``0.9 tol``).
    """
    check_instance("problem", problem, BoundaryProblem)
    check_choice("strategy", strategy, STRATEGIES)
    check_choice("side", side, ALL_SIDES)
    tol = check_real("tol", problem.line_tol() if tol is None else tol, lower=TOL_RELATIVE_FLOOR)
    check_instance("cache", cache, ResultCache, allow_none=True)
    check_int("max_bracket_steps", max_bracket_steps, lower=1)
    if side != "unbounded" and tol < 2.0 * problem.outcome.steady_rate:
        warnings.warn(f"`tol` = {tol:g} is finer than the resolution of a collapse boundary, "
                      f"about the steady-state threshold steady_rate = "
                      f"{problem.outcome.steady_rate:g} (docs/boundary_search.md, Resolution); "
                      "lower steady_rate in the problem's outcome options", RuntimeWarning,
                      stacklevel=2)
    cache = ResultCache(enabled=False) if cache is None else cache
    clock = time.perf_counter()
    analytic = problem.analytic()
    guess = analytic[1] if side == "unbounded" else analytic[0]
    width = max(analytic[1] - analytic[0], 0.0)
    step = max(0.05 * width, 0.1)
    if start is not None:
        guess = check_real("start", start)
        step = max(0.9 * tol, step if start_step is None else
                   check_real("start_step", start_step, lower=0.0, lower_open=True))
    elif start_step is not None:
        step = check_real("start_step", start_step, lower=0.0, lower_open=True)
    history, records = [], []

    def run(mu):
        record = classify(problem, mu, cache)
        history.append((record.mu, record.outcome))
        records.append(record)
        return record

    def finish(status, reason, lo=None, hi=None, upper=None):
        mu = None if lo is None or status != "converged" else 0.5 * (lo.mu + hi.mu)
        bracket = (None, None) if lo is None else (lo.mu, hi.mu)
        cached = sum(r.cached for r in records)
        return BoundaryPoint(problem.chi, side, mu, bracket, status, reason, len(records), cached,
                             time.perf_counter() - clock, tol, tuple(history),
                             0.0 if upper is None else upper.resorbed_fraction,
                             "none" if upper is None else upper.resorbed_region)

    first = run(guess)
    if first.outcome == "undecided":
        # exactly on the sigma* = 0 line of unbounded growth, growth is unbounded but only like
        # t^(1/2): undecidable in finite time; start beside it instead (non-dyadic offsets, so
        # that no later midpoint falls back onto the line)
        for offset in (-0.3 * step, 0.35 * step):
            first = run(guess + offset)
            if first.outcome != "undecided":
                break
        else:
            return finish("undecided", f"mu = {guess:.6g}: {first.reason}")
    if strategy == "secant":
        return _secant(problem, side, tol, first, step, run, finish, check, max_bracket_steps)
    if _is_upper(side, first):
        hi, lo = first, None
        for _ in range(max_bracket_steps):
            candidate = run(hi.mu - step)
            if candidate.outcome == "undecided":
                return finish("undecided", f"mu = {candidate.mu:.6g}: {candidate.reason}")
            if _is_upper(side, candidate):
                hi, step = candidate, 2 * step
            else:
                lo = candidate
                break
    else:
        lo, hi = first, None
        for _ in range(max_bracket_steps):
            candidate = run(lo.mu + step)
            if candidate.outcome == "undecided":
                return finish("undecided", f"mu = {candidate.mu:.6g}: {candidate.reason}")
            if _is_upper(side, candidate):
                hi = candidate
                break
            lo, step = candidate, 2 * step
    if lo is None or hi is None:
        return finish("undecided", f"no change of outcome within {max_bracket_steps} doublings "
                      f"of the step from mu = {guess:.6g}")
    if check is not None:
        check(lo, hi)
    if side == "survival":
        lo, hi, settled = _settle_survival(run, lo, hi, tol, check, finish)
        if settled is not None:
            return settled
    while hi.mu - lo.mu > tol and lo.mu < 0.5 * (lo.mu + hi.mu) < hi.mu:  # float resolution
        middle = _probe(run, 0.5 * (lo.mu + hi.mu), tol, hi)
        if middle.outcome == "undecided":
            return finish("undecided", f"mu = {middle.mu:.6g}: {middle.reason}", lo, hi, hi)
        lo, hi = _narrowed(side, lo, hi, middle, check)
    return finish("converged", _converged_message(lo, hi, tol), lo, hi, hi)


def _indicator(side: str, record: RunRecord) -> float | None:
    """A positive number that vanishes linearly in ``mu*`` as the run's ``mu*`` approaches the
    boundary ``side`` from the run's own side, or None where no such number is known.

    * ``collapse``: ``1 / t_final^2``, on both sides. Near a fold of the steady branch a run
      passes the fold's ghost (below) or creeps onto the steady state (above) in a time
      ``~ |mu - mu_c|^(-1/2)``.
    * ``unbounded``, runs that stay bounded: ``1 / (V/V0)^2``; the final size diverges like
      ``|mu - mu_u|^(-1/2)`` (docs/boundary_search.md, Undecided runs). Unbounded runs: None.
    * ``survival``: None.

    Where the law does not hold (a discontinuous transition, a jump between branches of
    partially collapsed states) the extrapolations that use it are rejected by
    :func:`_estimate` or caught by the bisection safeguard of :func:`_secant`; the bracket
    guarantee never depends on it.
    """
    if side == "collapse" and record.outcome in ("collapse", "size_control"):
        return 1.0 / max(record.t_final, 1e-300) ** 2
    if side == "unbounded" and record.outcome == "size_control":
        return 1.0 / max(record.volume_ratio, 1e-300) ** 2
    return None


#: largest reach of an extrapolation, in units of the spacing of the two runs it uses
MAX_REACH = 2.0


def _extrapolate(side: str, runs) -> tuple[float, float] | None:
    """``(root, reach)``: the zero of the indicator extrapolated linearly from the first two of
    ``runs`` (nearest to the boundary first), or None if the indicator is unknown, does not
    decrease towards the boundary, or the reach beyond the first run exceeds
    :data:`MAX_REACH` times the spacing of the two."""
    values = [(r.mu, y) for r in runs
              if (y := _indicator(side, r)) is not None and np.isfinite(y) and y > 0]
    if len(values) < 2:
        return None
    (m1, y1), (m2, y2) = values[0], values[1]
    if not y2 > y1 or m1 == m2:
        return None
    root = m1 + (m1 - m2) * y1 / (y2 - y1)
    reach = abs(root - m1)
    return (root, reach) if reach <= MAX_REACH * abs(m1 - m2) else None


def _estimate(side: str, lowers, uppers, lo: RunRecord, hi: RunRecord) -> float | None:
    """The boundary inside the bracket ``(lo, hi)`` by :func:`_extrapolate` from the lower runs
    at or below ``lo`` and from the upper runs at or above ``hi``; of two accepted estimates the
    one with the shorter reach, or None."""
    best = None
    for runs in (sorted((r for r in lowers if r.mu <= lo.mu), key=lambda r: -r.mu),
                 sorted((r for r in uppers if r.mu >= hi.mu), key=lambda r: r.mu)):
        found = _extrapolate(side, runs)
        if found is not None and lo.mu < found[0] < hi.mu:
            if best is None or found[1] < best[1]:
                best = found
    return None if best is None else best[0]


def _secant(problem, side, tol, first, step, run, finish, check, max_bracket_steps):
    """The ``"secant"`` strategy of :func:`find_boundary` from its first run (see
    docs/boundary_search.md, Strategies): bracket search and refinement guided by :func:`_estimate`,
    straddling each estimate with two runs ``0.45 tol`` either side of it, with bisection
    whenever two steps did not halve the bracket or no estimate is accepted."""
    delta = 0.45 * tol
    lowers, uppers = [], []

    def classified(record):
        (uppers if _is_upper(side, record) else lowers).append(record)
        return record

    classified(first)
    current = first
    lo = hi = None
    for _ in range(max_bracket_steps):
        upward = not _is_upper(side, current)
        direction = 1.0 if upward else -1.0
        same = lowers if upward else uppers
        x = None
        # the nearest runs first: the search moves away from the first run
        found = _extrapolate(side, sorted(same, key=lambda r: -direction * r.mu))
        if found is not None and direction * (found[0] - current.mu) > 0:
            # overshoot by delta, so that a right estimate closes the bracket at once; never
            # further than the next step of the geometric search
            x = found[0] + direction * delta
            if abs(x - current.mu) > step:
                x = None
        if x is None:
            x = current.mu + direction * step
            step *= 2.0
        candidate = classified(run(x))
        if candidate.outcome == "undecided":
            return finish("undecided", f"mu = {candidate.mu:.6g}: {candidate.reason}")
        if _is_upper(side, candidate) == _is_upper(side, current):
            current = candidate
            continue
        lo, hi = (current, candidate) if upward else (candidate, current)
        break
    if lo is None or hi is None:
        return finish("undecided", f"no change of outcome within {max_bracket_steps} steps "
                      f"from mu = {first.mu:.6g}")
    if check is not None:
        check(lo, hi)
    if side == "survival":
        lo, hi, settled = _settle_survival(run, lo, hi, tol, check, finish)
        if settled is not None:
            return settled
    widths = [hi.mu - lo.mu]
    bisect = False
    while hi.mu - lo.mu > tol and lo.mu < 0.5 * (lo.mu + hi.mu) < hi.mu:  # float resolution
        est = None if bisect else _estimate(side, lowers, uppers, lo, hi)
        margin = 0.05 * tol
        if est is None:
            x = 0.5 * (lo.mu + hi.mu)
        else:
            below, above = est - delta, est + delta
            if below <= lo.mu + margin:
                x = min(above, hi.mu - margin)
            elif above >= hi.mu - margin:
                x = max(below, lo.mu + margin)
            else:  # the probe that shrinks the bracket more if the estimate is right
                x = below if below - lo.mu >= hi.mu - above else above
        if not lo.mu < x < hi.mu:  # a probe rounded onto an end of the bracket
            x = 0.5 * (lo.mu + hi.mu)
        middle = _probe(run, x, tol, hi)
        if middle.outcome == "undecided":
            return finish("undecided", f"mu = {middle.mu:.6g}: {middle.reason}", lo, hi, hi)
        classified(middle)
        lo, hi = _narrowed(side, lo, hi, middle, check)
        widths.append(hi.mu - lo.mu)
        # safeguard: two steps that did not halve the bracket are followed by a bisection
        bisect = est is not None and len(widths) >= 3 and widths[-1] > 0.5 * widths[-3]
    return finish("converged", _converged_message(lo, hi, tol), lo, hi, hi)
