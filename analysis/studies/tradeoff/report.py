"""Rendering a :class:`~analysis.studies.tradeoff.records.Payload`: Markdown tables, notes, and
the plot of error against time with the Pareto fronts."""

from __future__ import annotations

import math

import numpy as np

from .evaluate import PRESET_TARGETS
from .grid import BOUNDARY_CHI, BOUNDARY_SIGMA, QUANTITIES, Quantity
from .records import Measurement, Payload

__all__ = ["notes", "plot", "to_markdown"]


def _num(value, fmt=".3g") -> str:
    if value is None:
        return "–"
    if isinstance(value, float) and value == 0.0:
        return "0"
    return format(value, fmt)


def _mib(value) -> str:
    return "–" if value is None else f"{value / 2**20:.2f}"


def notes(payload: Payload) -> list[str]:
    """What a reader must know: each reference (and why it is not trustworthy), the runs that
    ended at ``t_end`` without meeting the steady-state test, and every problem."""
    out = []
    for ref in payload.references:
        if ref.kind == "richardson":
            out.append(_reference_note(ref))
    lingering = [r for r in payload.rows if r.status == "ok" and r.outcome == "undecided"]
    if lingering:
        out.append("ran to t_end without meeting the steady-state test (rates left above the "
                   "threshold by the integrator; final values used as they are): "
                   + "; ".join(f"N={r.setting.n} {r.setting.method} rtol={r.setting.rtol:g} "
                               f"({r.setting.workload}, {_num(r.seconds)} s)"
                               for r in lingering))
    for r in payload.rows:
        if r.status != "ok" and r.setting.role != "status":
            outcome = "" if r.outcome is None else f" ({r.outcome})"
            out.append(f"problem: {r.setting.label()}: {r.status}{outcome}: {r.reason}")
    return out


def _reference_note(ref) -> str:
    x = ref.extrapolation
    order = x.order_observed
    text = (f"{ref.quantity.key}: extrapolated {ref.value:.10g} from N = {list(x.n)} (order "
            f"used {x.order_used:g}, observed {'none' if order is None else format(order, '.3g')}"
            f"), error estimate {ref.error_estimate:.2e}")
    radii = ref.core_radius_on_ladder
    if radii and None not in radii and len(set(radii)) > 1:
        text += (f"; the resorbed core's initial radius changes along the ladder "
                 f"({', '.join(format(r, '.4g') for r in radii)}): the centre depends on N")
    if ref.bisection_resolution is not None:
        text += f" (including the bisection's half bracket {ref.bisection_resolution:.1e})"
    if not ref.trusted:
        diffs = ", ".join(format(d, ".2e") for d in x.differences)
        why = (f"the differences change sign (non-monotone: {diffs})" if x.monotone is False
               else "fewer than three grids" if x.monotone is None
               else f"the differences do not shrink ({diffs})" if order is None
               else "the observed order is not confirmed by the grids before"
               if x.order_assumed is None
               else "the observed order differs from the one used")
        text += f"; NOT TRUSTWORTHY: {why}"
    return text


def to_markdown(payload: Payload) -> str:
    """The payload as Markdown: references, one table per workload, fronts, presets, notes."""
    out = [f"# Accuracy/cost trade-off of the spheroid solver (grid `{payload.grid}`)", ""]
    load = payload.load_average or {}
    out.append(f"Total wall time {_num(payload.seconds, '.4g')} s with {payload.jobs} worker(s) "
               f"on {payload.cpu_count} CPUs (load average before {load.get('before')}, "
               f"after {load.get('after')}). Times: {payload.timing}. Memory: "
               f"{payload.memory}. Errors are absolute; `atol = 1e-3 rtol`. For "
               f"`continuation` the tolerance column is the fold tolerance `tol_mu`.")
    out += _references_table(payload)
    by_workload: dict[str, list] = {}
    for r in payload.rows:
        by_workload.setdefault(r.setting.workload, []).append(r)
    for workload, rows in by_workload.items():
        rows = sorted(rows, key=lambda r: (r.setting.side, r.setting.n, r.setting.method,
                                           -r.setting.rtol))
        out += ["", f"## {workload}", ""]
        if workload == "continuation-sigma":
            out += _status_table(rows)
        else:
            out += _workload_table(workload, rows)
    out += ["", "## Pareto fronts (time against total error)", ""]
    for quantity, front in payload.fronts.items():
        items = "; ".join(f"N={p.n} {p.method} {p.rtol:g}: {p.seconds:.3g} s, {p.error:.2e}"
                          for p in front)
        out.append(f"* `{quantity.key}`: {items or 'empty'}")
    if payload.presets:
        out += ["", "## Presets (cheapest setting on the front meeting the target)", ""]
        for quantity, choice in payload.presets.items():
            out.append(f"* on `{quantity.key}` (reference error estimate "
                       f"{choice.reference_error_estimate:.1e}):")
            for name, pick in choice.picks.items():
                target = PRESET_TARGETS[name]
                if pick is None:
                    out.append(f"  * {name} (error <= {target:g}): no setting")
                else:
                    p = pick.point
                    flag = "" if pick.resolvable else " (below the reference's resolution)"
                    out.append(f"  * {name} (error <= {target:g}): N={p.n} {p.method} "
                               f"rtol={p.rtol:g}: {p.seconds:.3g} s, error {p.error:.2e}{flag}")
    if payload.notes:
        out += ["", "## Notes and problems", ""] + [f"* {n}" for n in payload.notes]
    return "\n".join(out) + "\n"


def _references_table(payload: Payload) -> list[str]:
    out = ["", ("## References (Richardson extrapolation in N of BDF-DAE at the reference "
                "tolerance)"), "",
           ("| workload | quantity | ladder N | ladder values | order used / observed | "
            "monotone | reference | diff. of two extrapolations | finest - reference | "
            "trusted |"),
           "|---|---|---|---|---|---|---|---|---|---|"]
    for ref in payload.references:
        head = f"| {ref.quantity.workload} | {ref.quantity.name} |"
        if ref.kind == "richardson":
            x = ref.extrapolation
            out.append(
                f"{head} {list(x.n)} | {', '.join(format(v, '.10g') for v in x.values)} | "
                f"{_num(x.order_used)} / {_num(x.order_observed)} | {x.monotone} | "
                f"{ref.value:.10g} | {_num(x.difference_of_extrapolations, '.2e')} | "
                f"{_num(x.finest_minus_extrapolate, '.2e')} | {ref.trusted} |")
        elif ref.kind == "analytic":
            out.append(f"{head} {list(ref.ladder_n)} | – | – | – | {ref.value:.12g} (analytic, "
                       f"sigma*=0) | – | – | True |")
        else:
            out.append(f"{head} {list(ref.ladder_n)} | – | – | – | none: {ref.message} | – | – "
                       f"| False |")
    return out


def _status_table(rows) -> list[str]:
    out = [(f"What `continuation_point` reports at sigma* = {BOUNDARY_SIGMA}, "
            f"chi = {BOUNDARY_CHI} (no boundary value: the centre is singular or the "
            "first fold is local)."), "",
           "| N | status | seconds | message |", "|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r.setting.n} | {r.outcome} | {_num(r.seconds)} | "
                   f"{(r.reason or '').replace('|', '/')[:160]} |")
    return out


def _workload_table(workload: str, rows) -> list[str]:
    quantities = QUANTITIES[workload]
    if workload == "boundary":
        quantities = tuple(f"mu_{s}" for s in sorted({r.setting.side for r in rows}))
    head = "| side | N | method | tol | status | outcome | s | reps | MiB | nfev | info |"
    rule = "|---|---|---|---|---|---|---|---|---|---|---|"
    for q in quantities:
        head += f" {q} | err total | err grid | err integ |"
        rule += "---|---|---|---|"
    out = [head + " front |", rule + "---|"]
    for r in rows:
        s = r.setting
        line = (f"| {s.side or '–'} | {s.n} | {s.method} | {s.rtol:g} | "
                f"{r.status}{'' if s.role == 'grid' else ' (ref)'} | "
                f"{r.outcome or '–'} | {_num(r.seconds)} | {r.repeats} | "
                f"{_mib(r.peak_bytes)} | {_num(r.nfev, 'd')} | {_info(r)} |")
        for q in quantities:
            e = r.errors.get(q)
            if e is None:
                line += " | | | |"
                continue
            line += (f" {_num(r.values.get(q), '.10g')} | {_num(e.total, '.2e')} | "
                     f"{_num(e.grid, '.2e')} | {_num(e.integration, '.2e')} |")
        line += f" {', '.join(r.on_front)} |"
        out.append(line)
    return out


def _info(row: Measurement) -> str:
    """Workload-specific evidence: resorbed core cells, bisection runs and half bracket,
    continuation Newton iterations."""
    extra, workload = row.extra, row.setting.workload
    if workload in ("fig6", "fig6-core") and "resorbed_cells" in extra:
        return f"core {extra['resorbed_cells']} cells"
    if workload == "boundary" and "runs" in extra:
        return f"{extra['runs']} runs, ±{_num(extra['bracket_half_width'], '.1e')}"
    if workload == "continuation" and "newton_iterations" in extra:
        return f"{extra['newton_iterations']} Newton"
    return ""


_MARKERS = {"BDF-DAE": "o", "BDF": "s", "Radau": "D", "LSODA": "^", "RK45": "v", "DOP853": "P",
            "RK23": "X", "continuation": "o"}
#: an error of exactly 0 (a setting that is its own reference) is drawn at this height
_FLOOR = 1e-17


def plot(payload: Payload, axes=None):
    """Total error against wall time, one panel per workload and quantity, the Pareto front
    marked (black line, ringed points); returns the array of Axes."""
    import matplotlib.pyplot as plt

    quantities = list(payload.fronts)
    if axes is None:
        ncols = min(3, max(len(quantities), 1))
        nrows = max(1, math.ceil(len(quantities) / ncols))
        _, axes = plt.subplots(nrows, ncols, figsize=(4.3 * ncols, 3.4 * nrows),
                               constrained_layout=True, squeeze=False)
    axes = np.asarray(axes).ravel()
    for ax, quantity in zip(axes, quantities):
        _panel(ax, payload, quantity)
    for ax in axes[len(quantities):]:
        ax.set_visible(False)
    return axes


def _panel(ax, payload: Payload, quantity: Quantity) -> None:
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    name = quantity.name
    rows = [r for r in payload.rows if r.setting.workload == quantity.workload
            and r.setting.side == quantity.side and r.seconds is not None
            and name in r.errors and r.errors[name].total is not None]
    methods = sorted({r.setting.method for r in rows}, key=list(_MARKERS).index)
    colors = plt.cm.tab10(np.linspace(0, 1, 10))
    for i, method in enumerate(methods):
        mine = [r for r in rows if r.setting.method == method]
        ax.scatter([r.seconds for r in mine],
                   [max(r.errors[name].total, _FLOOR) for r in mine],
                   s=[12 + 10 * math.log2(r.setting.n / 12 + 1) for r in mine],
                   marker=_MARKERS.get(method, "o"), color=colors[i % 10], alpha=0.75,
                   label=method, lw=0)
    front = payload.fronts[quantity]
    if front:
        fx = [p.seconds for p in front]
        fy = [max(p.error, _FLOOR) for p in front]
        ax.step(fx, fy, where="post", color="k", lw=0.9)
        ax.scatter(fx, fy, s=60, facecolors="none", edgecolors="k", lw=1.0, label="Pareto front")
    ref = payload.reference(quantity)
    if ref is not None and ref.error_estimate:
        ax.axhline(ref.error_estimate, color="0.5", ls=":", lw=0.9,
                   label="reference error estimate")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    if any(r.errors[name].total == 0.0 for r in rows):
        ax.text(0.02, 0.02, f"error 0 drawn at {_FLOOR:g}", transform=ax.transAxes, fontsize=6)
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel(f"|error| of {name}")
    trust = "" if ref is None or ref.trusted else " (reference NOT trustworthy)"
    model = {"fig6": "Fig. 6, paper model", "fig6-core": "Fig. 6, core_radius 0.1",
             "boundary": f"sigma*={BOUNDARY_SIGMA} bisection",
             "continuation": "sigma*=0 continuation"}.get(quantity.workload, quantity.workload)
    ax.set_title(f"{model}: {name}{trust}", fontsize=8)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=6, loc="best")
