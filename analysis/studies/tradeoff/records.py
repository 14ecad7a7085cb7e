"""The typed results of the study, and their plain-JSON form.

Every stage passes these frozen dataclasses; plain dicts appear only at the edge, through
``to_dict`` / ``from_dict``: the checkpoint's JSON lines (one :class:`Measurement` each), and
the payload written by ``sizecontrol tradeoff --json`` / ``--save`` and read back by
``--from-json`` (:class:`Payload`). Their keys are those of the files in ``docs/tradeoff/``.

:class:`Measurement`
    one setting's row: status, timings, memory, evaluations, the values of its quantities, and
    (once assessed) their errors (:class:`ErrorParts`) and the fronts it lies on;
:class:`Reference`
    the reference of one :class:`~analysis.studies.tradeoff.grid.Quantity`: a Richardson
    extrapolation, the analytic value, or none;
:class:`FrontPoint`, :class:`PresetChoice`
    a point of a Pareto front; the cheapest point meeting each preset's target;
:class:`Payload`
    all of it for one grid, with the descriptions of how it was measured.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

from .grid import Quantity, Setting
from .numerics import Extrapolation

__all__ = ["ErrorParts", "FrontPoint", "Measurement", "Payload", "PresetChoice", "PresetPick",
           "Reference"]

_SETTING_FIELDS = tuple(f.name for f in fields(Setting))


@dataclass(frozen=True)
class ErrorParts:
    """The absolute errors of one quantity of one setting.

    Attributes
    ----------
    total : against the reference (what the Pareto front uses).
    grid : of the reference integrator at the reference tolerance on the same ``N``, against the
        reference (the discretisation error).
    integration : against the run of the reference integrator at the tightest tolerance
        measured on the same ``N`` (the time-integration error at fixed ``N``).
    integration_reference_rtol : that tightest tolerance.
    """

    total: float | None
    grid: float | None
    integration: float | None
    integration_reference_rtol: float | None

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, data: dict) -> ErrorParts:
        return cls(**{f.name: data[f.name] for f in fields(cls)})


@dataclass(frozen=True)
class Measurement:
    """What was measured on one setting (a row of the tables).

    Attributes
    ----------
    setting : the setting.
    status : ``"ok"``, ``"failed"`` (the run ended without the expected outcome), ``"error"``
        (an exception), ``"timeout"`` (stopped at the time limit) or ``"skipped"`` (a cheaper
        setting of the same integrator timed out).
    outcome, reason : what the workload reported (a run's outcome, a bisection's status...).
    seconds : median wall time of the timed runs (None if none finished).
    seconds_runs : every timed run.
    peak_bytes : tracemalloc peak (None if not measured); ``memory`` says what it is.
    nfev, steps : right-hand-side (residual) evaluations and steps, summed over the runs of a
        bisection or continuation.
    values : the value of each quantity, by its name (None where not finite).
    extra : workload-specific evidence (resorbed core, bisection runs and bracket, Newton
        iterations), plain data.
    errors : by quantity name, once assessed.
    on_front : the names of the quantities on whose Pareto front the setting lies.
    """

    setting: Setting
    status: str
    outcome: str | None = None
    reason: str = ""
    seconds: float | None = None
    seconds_runs: tuple[float, ...] = ()
    repeats: int = 0
    peak_bytes: int | None = None
    memory: str = "not measured"
    nfev: int | None = None
    steps: int | None = None
    values: Mapping[str, float | None] = field(default_factory=dict)
    extra: Mapping[str, Any] = field(default_factory=dict)
    errors: Mapping[str, ErrorParts] = field(default_factory=dict)
    on_front: tuple[str, ...] = ()

    @classmethod
    def empty(cls, setting: Setting, status: str, reason: str) -> Measurement:
        """The row of a setting that gave no numbers (stopped, skipped, or an error)."""
        return cls(setting, status, reason=reason,
                   values={q.name: None for q in setting.quantities})

    def value(self, quantity: str) -> float | None:
        """The value of a quantity if the setting is ``ok``, else None."""
        return self.values.get(quantity) if self.status == "ok" else None

    def assessed(self, errors: Mapping[str, ErrorParts], on_front=()) -> Measurement:
        return replace(self, errors=dict(errors), on_front=tuple(on_front))

    def to_dict(self) -> dict:
        """One JSON object: the setting's fields, ``atol``, then the measurement's; ``errors``
        and ``on_front`` only when there are any."""
        out = {name: getattr(self.setting, name) for name in _SETTING_FIELDS}
        out.update(atol=self.setting.atol, status=self.status, outcome=self.outcome,
                   reason=self.reason, seconds=self.seconds,
                   seconds_runs=list(self.seconds_runs), repeats=self.repeats,
                   peak_bytes=self.peak_bytes, memory=self.memory, nfev=self.nfev,
                   steps=self.steps, values=dict(self.values), extra=dict(self.extra))
        if self.errors:
            out["errors"] = {q: e.to_dict() for q, e in self.errors.items()}
        if self.on_front:
            out["on_front"] = list(self.on_front)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Measurement:
        """Inverse of :meth:`to_dict`."""
        return cls(Setting(**{name: data[name] for name in _SETTING_FIELDS}), data["status"],
                   outcome=data["outcome"], reason=data["reason"], seconds=data["seconds"],
                   seconds_runs=tuple(data["seconds_runs"]), repeats=data["repeats"],
                   peak_bytes=data["peak_bytes"], memory=data["memory"], nfev=data["nfev"],
                   steps=data["steps"], values=dict(data["values"]),
                   extra=dict(data["extra"]),
                   errors={q: ErrorParts.from_dict(e)
                           for q, e in data.get("errors", {}).items()},
                   on_front=tuple(data.get("on_front", ())))


@dataclass(frozen=True)
class Reference:
    """The reference value of one quantity.

    Attributes
    ----------
    quantity : what it is the reference of.
    method, rtol : the integrator and tolerance of the runs it is made of.
    ladder_n : the grid sizes of the extrapolation ladder.
    kind : ``"richardson"`` (extrapolated in ``N``), ``"analytic"`` (the exact value) or
        ``"none"`` (fewer than two ladder grids finished; ``message`` says which did).
    value, error_estimate, trusted : the value, its error estimate (for a bisection at least
        the half bracket), and whether the extrapolation can be trusted.
    extrapolation : the Richardson extrapolation (for ``"analytic"``: of the ladder, shown
        beside the exact value, when there is one).
    core_radius_on_ladder : the Fig. 6 workloads: the resorbed core's initial radius on each
        ladder grid (does the centre move with ``N``?).
    bisection_resolution : the boundary: the largest half bracket on the ladder.
    """

    quantity: Quantity
    method: str
    rtol: float
    ladder_n: tuple[int, ...]
    kind: str
    value: float | None
    error_estimate: float | None
    trusted: bool
    extrapolation: Extrapolation | None = None
    message: str = ""
    core_radius_on_ladder: tuple[float | None, ...] | None = None
    bisection_resolution: float | None = None

    def to_dict(self) -> dict:
        out = {"workload": self.quantity.workload, "quantity": self.quantity.name,
               "method": self.method, "rtol": self.rtol, "ladder_n": list(self.ladder_n),
               "kind": self.kind}
        if self.kind == "richardson":
            out.update(self.extrapolation.to_dict())
            out["error_estimate"] = self.error_estimate
            if self.core_radius_on_ladder is not None:
                out["core_radius_on_ladder"] = list(self.core_radius_on_ladder)
            if self.bisection_resolution is not None:
                out["bisection_resolution"] = self.bisection_resolution
            return out
        out.update(value=self.value, error_estimate=self.error_estimate, trusted=self.trusted)
        if self.kind == "none":
            out["message"] = self.message
        elif self.extrapolation is not None:
            out["richardson"] = self.extrapolation.to_dict()
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Reference:
        kind = data["kind"]
        extrapolation = None
        if kind == "richardson":
            extrapolation = Extrapolation.from_dict(data)
        elif data.get("richardson") is not None:
            extrapolation = Extrapolation.from_dict(data["richardson"])
        radii = data.get("core_radius_on_ladder")
        return cls(Quantity(data["workload"], data["quantity"]), data["method"], data["rtol"],
                   tuple(data["ladder_n"]), kind, data["value"], data["error_estimate"],
                   data["trusted"], extrapolation, data.get("message", ""),
                   None if radii is None else tuple(radii), data.get("bisection_resolution"))


@dataclass(frozen=True)
class FrontPoint:
    """A setting on a Pareto front: its ``N``, integrator, tolerance, time and total error."""

    n: int
    method: str
    rtol: float
    seconds: float
    error: float

    @classmethod
    def of(cls, row: Measurement, quantity: str) -> FrontPoint:
        s = row.setting
        return cls(s.n, s.method, s.rtol, row.seconds, row.errors[quantity].total)

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, data: dict) -> FrontPoint:
        return cls(**{f.name: data[f.name] for f in fields(cls)})


@dataclass(frozen=True)
class PresetPick:
    """The point chosen for a preset's error ``target``; ``resolvable`` is False if the target
    is below the reference's own error estimate."""

    point: FrontPoint
    target: float
    resolvable: bool

    def to_dict(self) -> dict:
        return {**self.point.to_dict(), "target": self.target, "resolvable": self.resolvable}

    @classmethod
    def from_dict(cls, data: dict) -> PresetPick:
        return cls(FrontPoint.from_dict(data), data["target"], data["resolvable"])


@dataclass(frozen=True)
class PresetChoice:
    """The cheapest point of the ``front`` of a quantity meeting each preset's target (None where
    none does)."""

    front: Quantity
    reference_error_estimate: float
    picks: Mapping[str, PresetPick | None]

    def to_dict(self) -> dict:
        return {"front": self.front.key, "reference_error_estimate": self.reference_error_estimate,
                "presets": {name: None if p is None else p.to_dict()
                            for name, p in self.picks.items()}}

    @classmethod
    def from_dict(cls, data: dict) -> PresetChoice:
        return cls(Quantity.parse(data["front"]), data["reference_error_estimate"],
                   {name: None if p is None else PresetPick.from_dict(p)
                    for name, p in data["presets"].items()})


@dataclass(frozen=True)
class Payload:
    """Everything :func:`~analysis.studies.tradeoff.tradeoff` measured and derived on one grid.

    Attributes
    ----------
    grid : the grid's name (``"custom"`` for a dict).
    spec : the grid as plain data (:func:`~analysis.studies.tradeoff.grid.plain_spec`).
    repeat, jobs, timeouts, cpu_count : how it was run (``jobs`` None when rebuilt from rows).
    timing, memory, error : what the times, the memory and the errors are.
    rows, references : the measurements and the references.
    fronts : the Pareto front of each quantity, cheapest first.
    seconds : the total wall time (None when rebuilt from rows).
    presets : the preset choices, by the quantity of their front.
    notes : what a reader must know (untrustworthy references, problems).
    load_average : 1, 5 and 15 minute load averages ``{"before": ..., "after": ...}``.
    """

    grid: str
    spec: dict
    repeat: int | None
    jobs: int | None
    timeouts: Mapping[str, Any]
    cpu_count: int | None
    timing: str
    memory: str
    error: str
    rows: tuple[Measurement, ...]
    references: tuple[Reference, ...]
    fronts: Mapping[Quantity, tuple[FrontPoint, ...]]
    seconds: float | None
    presets: Mapping[Quantity, PresetChoice]
    notes: tuple[str, ...]
    load_average: Mapping[str, Any] | None = None

    def reference(self, quantity: Quantity) -> Reference | None:
        return next((r for r in self.references if r.quantity == quantity), None)

    def to_dict(self) -> dict:
        """The JSON payload (``allow_nan=False`` safe)."""
        out = {"grid": self.grid, "spec": self.spec, "repeat": self.repeat,
               "jobs": self.jobs, "timeouts": dict(self.timeouts), "cpu_count": self.cpu_count,
               "timing": self.timing, "memory": self.memory, "error": self.error,
               "rows": [r.to_dict() for r in self.rows],
               "references": [r.to_dict() for r in self.references],
               "fronts": {q.key: [p.to_dict() for p in front]
                          for q, front in self.fronts.items()},
               "seconds": self.seconds,
               "presets": {q.key: c.to_dict() for q, c in self.presets.items()},
               "notes": list(self.notes)}
        if self.load_average is not None:
            out["load_average"] = dict(self.load_average)
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Payload:
        """Inverse of :meth:`to_dict`; other keys (``out``, ``plot`` of the command line) are
        ignored."""
        return cls(data["grid"], data["spec"], data["repeat"], data["jobs"], data["timeouts"],
                   data["cpu_count"], data["timing"], data["memory"], data["error"],
                   tuple(Measurement.from_dict(r) for r in data["rows"]),
                   tuple(Reference.from_dict(r) for r in data["references"]),
                   {Quantity.parse(k): tuple(FrontPoint.from_dict(p) for p in front)
                    for k, front in data["fronts"].items()},
                   data["seconds"],
                   {Quantity.parse(k): PresetChoice.from_dict(c)
                    for k, c in data.get("presets", {}).items()},
                   tuple(data.get("notes", ())), data.get("load_average"))


def finite_or_none(value) -> float | None:
    """A quantity's value as stored: a float, or None if missing or not finite."""
    return None if value is None or not math.isfinite(value) else float(value)
