"""From measurements to errors: the references, the error of every setting against them, the
Pareto fronts and the preset choices.

All errors are absolute. For every workload and quantity the *reference* is a Richardson
extrapolation in ``N`` (:func:`~analysis.studies.tradeoff.numerics.richardson`) of the runs with
the reference integrator (``BDF-DAE``) at the reference tolerance on the finest grids (the
*ladder*), or, for the ``sigma* = 0`` continuation, the analytic fold. Three errors are given per
setting (:class:`~analysis.studies.tradeoff.records.ErrorParts`):

* ``total``: against the reference (what the Pareto front uses);
* ``grid``: of the ``BDF-DAE`` run at the reference tolerance on the same ``N``, against the
  reference (the discretisation error);
* ``integration``: against the run with ``BDF-DAE`` at the tightest tolerance measured on the same
  ``N`` (the time-integration error at fixed ``N``; None if no run at or below the reference
  tolerance finished there). The setting that is its own integration reference has 0.

The paper's model has a resorbed core at the centre that grows with ``N`` (``docs/design.md``,
point 5), so its volume ratio converges only to a few digits and not monotonically; the
extrapolation reports ``monotone = False`` / ``trusted = False`` there, and the regularised
workload ``fig6-core`` is the one on which the volume's error means something.
"""

from __future__ import annotations

from dataclasses import dataclass

from .grid import ASSUMED_ORDER, BOUNDARY_CHI, QUANTITIES, Quantity, grid_spec, reference_method
from .numerics import pareto_front, richardson
from .records import ErrorParts, FrontPoint, Measurement, PresetChoice, PresetPick, Reference

__all__ = ["PRESET_FRONTS", "PRESET_TARGETS", "Assessment", "analyse", "presets"]

#: error targets of the presets (absolute)
PRESET_TARGETS = {"fast": 1e-3, "default": 1e-5, "accurate": 1e-7}
#: the fronts the presets are chosen on: the quantities whose references converge
PRESET_FRONTS = (Quantity("fig6-core", "volume_ratio"), Quantity("fig6", "hoop_stress_edge"))


@dataclass(frozen=True)
class Assessment:
    """The result of :func:`analyse`: the rows with their errors and fronts, the references,
    and the Pareto front of each quantity (cheapest first)."""

    rows: tuple[Measurement, ...]
    references: tuple[Reference, ...]
    fronts: dict[Quantity, tuple[FrontPoint, ...]]


def _find(rows, workload, side, n, method, rtol) -> Measurement | None:
    for r in rows:
        s = r.setting
        if (s.workload, s.side, s.n, s.method, s.rtol) == (workload, side, n, method, rtol):
            return r
    return None


def _value(row: Measurement | None, quantity: str):
    return None if row is None else row.value(quantity)


def _reference(rows, quantity: Quantity, w: dict) -> Reference:
    """The reference of one quantity from the ladder runs among ``rows``."""
    workload, side, name = quantity.workload, quantity.side, quantity.name
    method, rtol = reference_method(workload), float(w["ref_rtol"])
    runs = {n: _find(rows, workload, side, n, method, rtol) for n in w["ref_n"]}
    ladder = [(n, _value(runs[n], name)) for n in w["ref_n"]]
    ladder = [(n, v) for n, v in ladder if v is not None]
    head = {"quantity": quantity, "method": method, "rtol": rtol, "ladder_n": tuple(w["ref_n"])}
    if workload == "continuation":  # sigma* = 0: the fold is the analytic line
        from analysis.phase.boundary import BoundaryProblem

        exact = BoundaryProblem.of(chi=BOUNDARY_CHI, sigma=0.0).analytic()[0]
        extrapolation = richardson(*zip(*ladder), order=None) if len(ladder) >= 2 else None
        return Reference(**head, kind="analytic", value=exact, error_estimate=0.0, trusted=True,
                         extrapolation=extrapolation)
    if len(ladder) < 2:
        return Reference(**head, kind="none", value=None, error_estimate=None, trusted=False,
                         message=f"fewer than two ladder grids finished: {ladder}")
    extrapolation = richardson(*zip(*ladder), order=ASSUMED_ORDER[name])
    radii, resolution = None, None
    estimate = extrapolation.error_estimate
    if workload in ("fig6", "fig6-core"):  # does the resorbed centre move with N?
        radii = tuple(runs[n].extra.get("resorbed_core_radius") for n, _ in ladder)
    if workload == "boundary":  # a bisection knows its point to its bracket only
        resolution = max(runs[n].extra["bracket_half_width"] for n, _ in ladder)
        estimate = max(estimate, resolution)
    return Reference(**head, kind="richardson", value=extrapolation.value,
                     error_estimate=estimate, trusted=extrapolation.trusted,
                     extrapolation=extrapolation, core_radius_on_ladder=radii,
                     bisection_resolution=resolution)


def _errors(row: Measurement, mine, quantity: str, reference: Reference) -> ErrorParts:
    s = row.setting
    value, ref = row.value(quantity), reference.value
    grid_row = _find(mine, s.workload, s.side, s.n, reference.method, reference.rtol)
    tight = [x for x in mine if x.setting.n == s.n and x.setting.method == reference.method
             and x.setting.rtol <= reference.rtol and x.value(quantity) is not None]
    tight = min(tight, key=lambda x: x.setting.rtol) if tight else None
    g, t = _value(grid_row, quantity), _value(tight, quantity)
    return ErrorParts(total=None if value is None or ref is None else abs(value - ref),
                      grid=None if g is None or ref is None else abs(g - ref),
                      integration=None if value is None or t is None else abs(value - t),
                      integration_reference_rtol=None if tight is None else tight.setting.rtol)


def analyse(rows, grid) -> Assessment:
    """References, errors and Pareto fronts of measured rows.

    Parameters
    ----------
    rows : the :class:`~analysis.studies.tradeoff.records.Measurement` of the settings.
    grid : a name of :data:`~analysis.studies.tradeoff.grid.GRIDS` or a dict of that form (its
        reference tolerances and ladders).

    Returns
    -------
    Assessment
        the rows (in the same order) with their ``errors`` and ``on_front``, the references and
        the fronts.
    """
    spec = grid_spec(grid)
    rows = list(rows)
    errors: list[dict] = [dict(r.errors) for r in rows]
    on_front: list[list] = [list(r.on_front) for r in rows]
    references, fronts = [], {}
    for workload, w in spec["workloads"].items():
        for name in QUANTITIES[workload]:
            quantity = Quantity(workload, name)
            if workload == "boundary" and quantity.side not in w.get("sides", ()):
                continue
            reference = _reference(rows, quantity, w)
            references.append(reference)
            mine = [i for i, r in enumerate(rows)
                    if r.setting.workload == workload and r.setting.side == quantity.side]
            for i in mine:
                errors[i][name] = _errors(rows[i], [rows[j] for j in mine], name, reference)
            candidates = [i for i in mine if rows[i].seconds is not None
                          and errors[i][name].total is not None]
            points = [(rows[i].seconds, errors[i][name].total) for i in candidates]
            front = [candidates[k] for k in pareto_front(points)]
            for i in front:
                on_front[i].append(name)
            fronts[quantity] = front
    rows = tuple(r.assessed(e, f) for r, e, f in zip(rows, errors, on_front))
    fronts = {q: tuple(FrontPoint.of(rows[i], q.name) for i in front)
              for q, front in fronts.items()}
    return Assessment(rows, tuple(references), fronts)


def presets(references, fronts, front: Quantity = PRESET_FRONTS[0]) -> PresetChoice:
    """The cheapest setting on the Pareto front of ``front`` meeting each target of
    :data:`PRESET_TARGETS` (None if none does); a choice whose target is below the reference's
    own error estimate is marked not ``resolvable``."""
    points = fronts.get(front, ())
    ref = next((r for r in references if r.quantity == front), None)
    floor = 0.0 if ref is None or ref.error_estimate is None else ref.error_estimate
    picks = {}
    for name, target in PRESET_TARGETS.items():
        ok = [p for p in points if p.error <= target]
        picks[name] = (PresetPick(min(ok, key=lambda p: p.seconds), target, target >= floor)
                       if ok else None)
    return PresetChoice(front, floor, picks)
