"""Grid convergence of the outcomes of a spheroid run: ``sizecontrol convergence``.

The same parameter point is simulated on grids ``n = (n_1, n_2, ...)`` (each twice the previous
one is the intended use) and every quantity of the final state is reported with its successive
differences ``d_i = v_{i+1} - v_i``, the observed order ``p`` through the last three grids
(``v(N) = v_inf + C N^-p``), the Richardson estimate of ``v_inf`` (both from
:mod:`analysis.studies.tradeoff.numerics`) and a verdict, one of :data:`VERDICTS`; the JSON
``"converged"`` is true only for ``converged``.

The quantities are :data:`QUANTITIES` (long time, runs to ``t_end``) and
:data:`HORIZON_QUANTITIES` (runs with ``observe_at=T``, :mod:`spheroid.results.horizon`); with
``boundary`` the finite-horizon boundary is judged too, as ``mu_resorbed``.

The verdict rule (``not_applicable``, ``not_converged``, ``converged`` exactly, ``unresolved``
with its floor ``atol + rtol |v_last|``, ``converged`` with ``RATIO = 3``) and the list of
quantities: docs/numerics.md, "Verdict rule and quantities
(`analysis/studies/convergence.py`)".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from spheroid.results.display import RecordsDisplay

from .tradeoff.numerics import observed_order, richardson

__all__ = ["QUANTITIES", "HORIZON_QUANTITIES", "RATIO", "VERDICTS", "ConvergenceResult",
           "QuantityConvergence", "convergence", "verdict", "judge"]

#: the verdicts of the rule (module docstring)
VERDICTS = ("converged", "not_converged", "unresolved", "not_applicable")
#: the quantities that keep a meaning for a completely collapsed body
_COLLAPSE_QUANTITIES = ("resorbed_fraction", "resorbed_fraction_cells")

#: the reported quantities and how each is read from a run
QUANTITIES = {
    "volume_ratio": lambda run, prof: float(run.volume_ratio[-1]),
    "hoop_stress_edge": lambda run, prof: prof.hoop_stress_edge,
    "radial_stress_centre": lambda run, prof: prof.radial_stress_centre,
    "resorbed_fraction": lambda run, prof: prof.resorbed_fraction,
    "front_radius": lambda run, prof: prof.resorbed_core_radius,
    "unloaded_hoop_stress_edge": lambda run, prof: run.unloaded().hoop_stress_edge,
    "unloaded_hoop_stress_centre": lambda run, prof: run.unloaded().hoop_stress_centre,
}

#: the finite-horizon quantities (module docstring), read from ``run.horizon()``
HORIZON_QUANTITIES = {
    "volume_ratio": lambda run, state: state.volume_ratio,
    "hoop_stress_edge": lambda run, state: run.profiles().hoop_stress_edge,
    "resorbed_fraction": lambda run, state: state.resorbed_fraction,
    "resorbed_fraction_cells": lambda run, state: state.resorbed_fraction_cells,
    "front_radius": lambda run, state: state.front_radius,
    "radius": lambda run, state: run.profiles().radius,
    "necrotic_radius": lambda run, state: _necrotic_radius(run.profiles()),
}


def _necrotic_radius(profiles) -> float:
    """The current outer radius of the necrotic core (:func:`spheroid.results.run.necrotic_radius`,
    the shrinking region around the centre, with its default threshold)."""
    from spheroid.results.run import necrotic_radius

    return necrotic_radius(profiles)

#: smallest ratio of successive differences per doubling of ``N`` for ``converged``
RATIO = 3.0


def judge(n, values, *, atol: float = 1e-9, rtol: float = 1e-7,
          resolution: float | None = None, applicable: bool = True) -> str:
    """The verdict of the module docstring's rule, one of :data:`VERDICTS`.

    ``resolution`` is the resolution of a phase line's values (its widest bracket; None for a
    run quantity, whose resolution is ``atol + rtol |v_last|``); ``applicable`` is False for a
    quantity of a living body when a run collapsed."""
    if not applicable:
        return "not_applicable"
    v = np.asarray(values, dtype=float)
    if v.size < 2 or not np.all(np.isfinite(v)):
        return "not_converged"
    d = np.diff(v)
    if resolution is None and np.all(d == 0.0):
        return "converged"
    floor = atol + rtol * abs(v[-1])
    if resolution is not None:
        floor = max(floor, float(resolution))
    if abs(d[-1]) <= floor:
        return "unresolved"
    if d.size < 2 or np.any(d == 0.0) or np.any(np.sign(d) != np.sign(d[-1])):
        return "not_converged"
    for i in range(max(0, d.size - 3), d.size - 1):
        needed = RATIO ** math.log2(float(n[i + 2]) / float(n[i + 1]))
        if abs(d[i]) / abs(d[i + 1]) < needed:
            return "not_converged"
    return "converged"


def verdict(n, values, *, atol: float = 1e-9, rtol: float = 1e-7,
            resolution: float | None = None) -> bool:
    """True if :func:`judge` says ``converged``."""
    return judge(n, values, atol=atol, rtol=rtol, resolution=resolution) == "converged"


@dataclass(frozen=True)
class QuantityConvergence:
    """One quantity on the grids: values, differences, observed order, Richardson estimate and
    verdict."""

    name: str
    values: tuple
    differences: tuple
    observed_order: float | None
    richardson: float | None
    verdict: str

    @property
    def converged(self) -> bool:
        """True only for the verdict ``converged``."""
        return self.verdict == "converged"

    def as_dict(self) -> dict:
        """JSON form; a value that is not finite (an undecided line) is None."""
        def plain(values):
            return [v if math.isfinite(v) else None for v in values]

        return {"values": plain(self.values), "differences": plain(self.differences),
                "observed_order": self.observed_order, "richardson": self.richardson,
                "converged": self.converged, "verdict": self.verdict}


@dataclass(frozen=True, repr=False)
class ConvergenceResult(RecordsDisplay):
    """The study: grids, the runs' outcomes and one :class:`QuantityConvergence` per quantity.

    ``observe_at`` is the observation time of a finite-horizon study (None: long-time), and
    ``boundaries`` the boundary points per grid if asked for: the finite-horizon ones
    (``as_dict`` form), or the long-time ``lines`` (``side``, ``n``, ``status``, ``mu``,
    ``bracket``, ``reason``, ``runs``). ``params`` are the parameters of the study (None if not
    given), named by :meth:`to_records`.
    """

    n: tuple
    outcomes: tuple
    quantities: dict
    observe_at: float | None = None
    t_end: float | None = None
    boundaries: tuple = ()
    params: object = None

    #: the columns a repr shows
    SHOWN = ("quantity", "n", "value", "observed_order", "converged")

    def _title(self) -> str:
        from spheroid.results.provenance import model_label

        model = "" if self.params is None else f"{model_label(self.params)}, "
        return (f"ConvergenceResult({model}N = {', '.join(map(str, self.n))}; outcomes "
                f"{', '.join(self.outcomes)})")

    def to_records(self) -> list[dict]:
        """One flat dict per quantity and grid (``quantity``, ``n``, ``outcome``, ``value``,
        then the quantity's ``observed_order``, ``richardson`` and ``converged``, the
        parameters ``mu`` ... ``load`` and the provenance of
        :func:`spheroid.results.provenance.provenance`): scalars only (``None`` for a value that is
        not finite), ready for ``pandas.DataFrame(records)`` or a CSV writer."""
        from spheroid.results.provenance import provenance

        p = self.params
        fixed = {name: getattr(p, name, None) for name in ("mu", "chi", "sigma", "kappa",
                                                            "load")}
        fixed.update(provenance(p) if p is not None else provenance())
        out = []
        for name, q in self.quantities.items():
            for k, value in zip(self.n, q.values):
                out.append({"quantity": name, "n": k, "value": value if math.isfinite(value)
                            else None, "observed_order": q.observed_order,
                            "richardson": q.richardson, "converged": q.converged,
                            "observe_at": self.observe_at, "t_end": self.t_end, **fixed})
        return out

    def as_dict(self) -> dict:
        data = {"quantities": {k: q.as_dict() for k, q in self.quantities.items()},
                "n": list(self.n), "outcomes": list(self.outcomes),
                "observe_at": self.observe_at, "t_end": self.t_end}
        if self.boundaries:
            data["boundaries"] = list(self.boundaries)
        return data


def _study(name, n, values, atol, rtol, *, resolution=None,
           applicable=True) -> QuantityConvergence:
    finite = all(math.isfinite(v) for v in values)
    judged = judge(n, values, atol=atol, rtol=rtol, resolution=resolution,
                   applicable=applicable)
    order = estimate = None
    if len(n) >= 3 and finite and judged != "not_applicable":
        order = observed_order(n[-3:], values[-3:])
    if order is not None:
        estimate = float(richardson(n, values, order=order).value)
    return QuantityConvergence(name=name, values=tuple(values),
                               differences=tuple(float(d) for d in np.diff(values)),
                               observed_order=order, richardson=estimate, verdict=judged)


def _widest(points) -> float:
    """The widest bracket of a line's points (0 where one is undecided: the values say it)."""
    widths = [point.bracket[1] - point.bracket[0] for point in points
              if point.bracket[0] is not None]
    return max(widths, default=0.0)


def convergence(params=None, n=(25, 50, 100), quantities=None, t_end: float | None = None, *,
                observe_at: float | None = None, boundary: dict | None = None,
                lines: tuple = (), line_tol: float = 1e-3, steady_rate: float | None = None,
                unbounded_volume: float | None = None, solver_rtol: float | None = None,
                cache=None, atol: float = 1e-9, rtol: float = 1e-7, **simulate_options) -> ConvergenceResult:
    """Run :func:`spheroid.solver.simulate` on each grid of ``n`` and judge each quantity.

    Parameters
    ----------
    params : :class:`~spheroid.model.parameters.SpheroidParameters` (default: Fig. 6).
    n : grid sizes, increasing (at least two; three for an observed order).
    quantities : names from :data:`QUANTITIES`, or :data:`HORIZON_QUANTITIES` with
        ``observe_at`` (default: all).
    t_end : end time of every long-time run; quantities are read at the run's end. Not with
        ``observe_at``. Default: the long-time rule of the boundaries
        (:func:`spheroid.solver.simulate_to_outcome`): ``RunOptions.t_end``, repeated with 4x
        the end time up to ``RunOptions.max_t_end`` while the run is undecided.
    observe_at : observation time ``T`` of a finite-horizon study: every run ends at ``T``
        (``simulate(observe_at=T)``) and the quantities are those of its
        :class:`~spheroid.results.horizon.HorizonState`.
    boundary : with ``observe_at``, also the finite-horizon boundary in ``mu*`` at each grid:
        keyword arguments of :func:`analysis.phase.horizon.find_horizon_boundary` (``tol``,
        ``share``, ``cache``; ``params`` gives ``chi``, ``sigma`` and the rest of the problem);
        reported as the quantity ``mu_resorbed`` (the regula-falsi root inside each verified
        bracket, more accurate than its midpoint; choose ``tol`` well below the differences).
    lines : long-time phase lines to judge too, any of ``"collapse"``, ``"survival"``,
        ``"unbounded"`` (:func:`analysis.phase.boundary.find_boundary` at each grid, bracket
        width ``line_tol``; ``params`` gives everything but ``mu*``); reported as the quantities
        ``mu_collapse``, ... (the midpoint of each verified bracket; an undecided point is not
        finite, hence ``not_converged``). Choose ``line_tol`` well below the differences.
    steady_rate, unbounded_volume : thresholds of the outcome test
        (:class:`~spheroid.integrate.outcome.OutcomeOptions`) for the runs and the lines (None: the
        defaults). The default steady threshold ``1e-6`` leaves a steady ``V/V0`` about
        ``1e-6 / lambda`` from the steady state, which is the size of the grid differences of a
        converging model at ``N = 400``; the volume cap ``1e4 V0`` decides ``unbounded``.
    solver_rtol : relative tolerance of the integrator in every run and line (None: that of
        :func:`~spheroid.solver.simulate`'s preset for the runs, of
        :class:`~analysis.phase.boundary.BoundaryProblem` for the lines).
    cache : result cache of the lines (:class:`analysis.runtime.cache.ResultCache` or None).
    atol, rtol : the absolute floor of the verdict (module docstring).
    **simulate_options : passed to :func:`~spheroid.solver.simulate`.
    """
    from spheroid.model.parameters import SpheroidParameters
    from spheroid.solver import simulate, simulate_to_outcome
    from symbolic.errors import ParameterError, check_real

    grids = tuple(int(k) for k in n)
    if len(grids) < 2 or any(b <= a for a, b in zip(grids, grids[1:])):
        raise ParameterError(f"`n` must hold at least two increasing grid sizes, got {list(n)}")
    if observe_at is not None:
        if t_end is not None:
            raise ParameterError("`observe_at` and `t_end`: give one (a finite-horizon study "
                                 "ends every run at observe_at)")
        observe_at = check_real("observe_at", observe_at, lower=0.0, lower_open=True)
        table = HORIZON_QUANTITIES
    else:
        if boundary is not None:
            raise ParameterError("`boundary` is the finite-horizon boundary: it needs "
                                 "`observe_at`")
        table = QUANTITIES
    names = tuple(table) if quantities is None else tuple(quantities)
    unknown = [q for q in names if q not in table]
    if unknown:
        raise ParameterError(f"`quantities`: unknown {unknown[0]!r}; choose from "
                             f"{', '.join(table)}")
    lines = tuple(lines)
    from analysis.phase.boundary import ALL_SIDES

    unknown = [side for side in lines if side not in ALL_SIDES]
    if unknown:
        raise ParameterError(f"`lines`: unknown {unknown[0]!r}; choose from "
                             f"{', '.join(ALL_SIDES)}")
    if lines and observe_at is not None:
        raise ParameterError("`lines` are long-time phase lines; with `observe_at` ask for the "
                             "finite-horizon `boundary`")
    p = SpheroidParameters() if params is None else params
    outcome = _outcome_options(p, grids[0], steady_rate, unbounded_volume)
    if outcome is not None:
        if "outcome" in simulate_options:
            raise ParameterError("`outcome` and `steady_rate`/`unbounded_volume`: give one")
        simulate_options["outcome"] = outcome
    if solver_rtol is not None:
        simulate_options["rtol"] = solver_rtol
    values = {q: [] for q in names}
    outcomes = []
    for k in grids:
        if observe_at is None and t_end is None:
            run = simulate_to_outcome(params, n=k, **simulate_options)
            read = run.profiles()
        elif observe_at is None:
            run = simulate(params, n=k, t_end=t_end, **simulate_options)
            read = run.profiles()
        else:
            run = simulate(params, n=k, observe_at=observe_at, **simulate_options)
            read = run.horizon()
        outcomes.append(run.outcome)
        for q in names:
            values[q].append(float(table[q](run, read)))
    collapsed = "collapse" in outcomes
    studies = {q: _study(q, grids, values[q], atol, rtol,
                         applicable=not collapsed or q in _COLLAPSE_QUANTITIES) for q in names}
    points = ()
    if boundary is not None:
        from analysis.phase.horizon import find_horizon_boundary

        options = dict(boundary)
        found = []
        for k in grids:
            problem = _boundary_problem(p, k, outcome, solver_rtol)
            found.append(find_horizon_boundary(problem, observe_at, **options))
        points = tuple(point.as_dict() for point in found)
        if all(point.mu is not None for point in found):
            studies["mu_resorbed"] = _study("mu_resorbed", grids,
                                            [point.mu_interpolated for point in found], atol,
                                            rtol, resolution=_widest(found))
    if lines:
        from analysis.phase.boundary import find_boundary

        found = {side: [] for side in lines}
        for k in grids:
            problem = _boundary_problem(p, k, outcome, solver_rtol)
            for side in lines:
                found[side].append(find_boundary(problem, side, tol=line_tol, cache=cache))
        for side, side_points in found.items():
            name = f"mu_{side}"
            mus = [math.nan if point.mu is None else float(point.mu) for point in side_points]
            studies[name] = _study(name, grids, mus, atol, rtol,
                                   resolution=_widest(side_points))
        points = points + tuple({"side": side, "n": k, **_point_summary(point)}
                                for side, side_points in found.items()
                                for k, point in zip(grids, side_points))
    return ConvergenceResult(n=grids, outcomes=tuple(outcomes), quantities=studies,
                             observe_at=observe_at, t_end=t_end, boundaries=points,
                             params=p)


def _outcome_options(params, n: int, steady_rate, unbounded_volume):
    """The outcome test with the thresholds asked for (None if none is), its ``resorbed_size``
    at the top of the floor's damping band (as :func:`spheroid.solver.simulate` chooses it)."""
    if steady_rate is None and unbounded_volume is None:
        return None
    from spheroid.model.discretization import resorbed_size_for
    from spheroid.integrate.outcome import OutcomeOptions

    chosen = {}
    if steady_rate is not None:
        chosen["steady_rate"] = steady_rate
    if unbounded_volume is not None:
        chosen["unbounded_volume"] = unbounded_volume
    resorbed = resorbed_size_for(params.necrotic_floor)
    return OutcomeOptions(resorbed_size=resorbed, **chosen)


def _boundary_problem(params, n: int, outcome, solver_rtol):
    """The boundary problem of ``params`` (all but ``mu*``) on ``n`` cells."""
    from analysis.phase.boundary import BoundaryProblem
    from spheroid.integrate.options import RunOptions

    return BoundaryProblem(params, RunOptions(n=n, rtol=solver_rtol), outcome=outcome)


def _point_summary(point) -> dict:
    """The JSON form of a long-time boundary point, as ``sizecontrol boundary`` reports it."""
    return {"status": point.status, "mu": point.mu, "bracket": list(point.bracket),
            "reason": point.reason, "runs": point.runs}
