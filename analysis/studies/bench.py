"""Benchmarks, run on demand (``sizecontrol bench ...``), never as timed tests.

Each benchmark returns a plain dict; times are medians over repeated runs on this machine.
"""

from __future__ import annotations

import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from symbolic.errors import ParameterError
from symbolic.files import write_text

__all__ = ["bench_reduced", "bench_simulate", "bench_boundary", "bench_presets",
           "bench_continuation", "bench_fold", "bench_speed", "bench_end_to_end",
           "console_command"]


def console_command() -> list[str]:
    """The ``sizecontrol`` executable of this environment, or ``python -m analysis.cli``."""
    script = Path(sys.executable).with_name("sizecontrol")
    if script.exists():
        return [str(script)]
    found = shutil.which("sizecontrol")
    return [found] if found else [sys.executable, "-m", "analysis.cli"]


def _median_seconds(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def bench_reduced(repeat: int = 7) -> dict:
    """Whole-process time of ``sizecontrol regions ... --json`` and in-Python ``regions`` for
    10^6 values of chi (the goals: under 1.5 s and under 0.5 s)."""
    from analysis.reduced.model import ReducedModel
    from analysis.reduced.regions import regions

    argv = console_command() + ["regions", "--model", "bar", "--kappa", "1", "--load", "-1",
                                "--chi", "0", "1", "5", "--json"]
    process = _median_seconds(lambda: subprocess.run(argv, check=True, capture_output=True), repeat)
    chi = np.linspace(0.0, 10.0, 10**6)
    model = ReducedModel("sphere", kappa=1.0, load=-1.0)
    in_python = _median_seconds(lambda: regions(model, chi), repeat)
    construct = _median_seconds(lambda: ReducedModel("bar", kappa=1.0, load=-1.0), repeat)
    return {
        "benchmark": "reduced",
        "repeat": repeat,
        "command": " ".join(argv),
        "process_seconds": process,
        "regions_1e6_chi_seconds": in_python,
        "bar_model_construction_seconds": construct,
        "goals": {"process_seconds": 1.5, "regions_1e6_chi_seconds": 0.5},
    }


def bench_simulate(repeat: int = 3, sizes=(25, 50, 100, 200),
                   methods=("BDF-DAE", "BDF")) -> dict:
    """The Fig. 6 scenario (uniform start) at several grid sizes, for each integrator in
    ``methods``, in one run: wall time, right-hand-side evaluations, steps and Newton
    iterations, the speed ratio of the first method over the others, and the whole
    ``sizecontrol simulate`` process at ``N = 50`` (the goals: under 1 s, and growth no faster
    than linear in ``N``)."""
    from spheroid.model.parameters import SpheroidParameters
    from spheroid.solver import simulate

    rows = []
    for method in methods:
        for n in sizes:
            runs = []
            seconds = _median_seconds(lambda: runs.append(simulate(
                SpheroidParameters(), n=n, t_end=2000, method=method)), repeat)
            run = runs[-1]
            stats = run.stats
            rows.append({"method": method, "n": n, "seconds": seconds, "outcome": run.outcome,
                         "steps": stats.steps, "rhs_evaluations": stats.nfev,
                         "jacobian_evaluations": stats.njev,
                         "newton_iterations": stats.newton_iterations,
                         "newton_per_step": stats.newton_per_step,
                         "t_final": run.t_final, "volume_ratio": float(run.volume_ratio[-1])})
    first = [r for r in rows if r["method"] == methods[0]]
    ratios = {m: {r["n"]: r["seconds"] / f["seconds"]
                  for r, f in zip([r for r in rows if r["method"] == m], first)}
              for m in methods[1:]}
    argv = console_command() + ["simulate", "--n", "50", "--json"]
    process = _median_seconds(lambda: subprocess.run(argv, check=True, capture_output=True), repeat)
    scaling = np.polyfit(np.log([r["n"] for r in first]), np.log([r["seconds"] for r in first]),
                         1)[0]
    return {"benchmark": "simulate", "repeat": repeat, "rows": rows,
            "speedup_of_" + methods[0]: ratios,
            "process_seconds_n50": process, "time_exponent_in_n": float(scaling),
            "goals": {"process_seconds_n50": 1.0, "time_exponent_in_n": 1.0}}


def bench_boundary(repeat: int = 1, *, chi_count: int = 21, sigma: float = 0.15, n: int = 50,
                   tol: float = 1e-3, workers=(1, 2)) -> dict:
    """The Fig. 7B sweep (``chi_count`` values of chi in [0, 10], both boundaries) by bisection
    with 1 and 2 worker processes, each on a fresh cache (nothing reused), and the same collapse
    boundaries by steady-state continuation (the goals: the sweep in under 3 minutes with 2
    workers; continuation at least 20 times faster than bisection at equal accuracy).

    Continuation is also timed at ``sigma* = 0``, where its fold is exact, against bisection at
    the same points: there the ratio compares a 1e-11-accurate fold with a ``tol`` bracket
    (:func:`bench_continuation` compares them at equal tolerance).

    ``repeat`` must be 1: each sweep takes minutes and runs once.
    """
    if repeat != 1:
        raise ParameterError(f"`repeat` must be 1 for the boundary benchmark (each sweep takes "
                             f"minutes), got {repeat}")
    import tempfile

    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.continuation import continuation_rows
    from analysis.phase.sweep import boundary_sweep
    from analysis.runtime.cache import ResultCache

    chi = np.linspace(0.0, 10.0, chi_count)
    problem = BoundaryProblem.of(chi=0.0, sigma=sigma, n=n)
    out = {"benchmark": "boundary", "sigma": sigma, "n": n, "tol": tol, "chi": chi.tolist(),
           "bisection": []}
    for jobs in workers:
        with tempfile.TemporaryDirectory() as root:
            start = time.perf_counter()
            sweep = boundary_sweep(problem, chi, tol=tol, cache=ResultCache(root), jobs=jobs)
            seconds = time.perf_counter() - start
        rows = sweep.rows()
        points = [p for p in sweep.points.values()]
        out["bisection"].append({
            "jobs": jobs, "seconds": seconds,
            "runs_per_point": float(np.mean([p.runs for p in points])),
            "undecided_points": sum(p.status != "converged" for p in points),
            "rows": [{k: r[k] for k in ("chi", "mu_collapse", "mu_unbounded", "runs")}
                     for r in rows]})
    for label, sig in (("continuation", sigma), ("continuation_sigma0", 0.0)):
        start = time.perf_counter()
        rows = continuation_rows(BoundaryProblem.of(chi=0.0, sigma=sig, n=n), chi)
        out[label] = {"sigma": sig, "seconds": time.perf_counter() - start,
                      "found": sum(r["mu_collapse"] is not None for r in rows),
                      "statuses": sorted({r["status"] for r in rows})}
    with tempfile.TemporaryDirectory() as root:
        start = time.perf_counter()
        zero = boundary_sweep(BoundaryProblem.of(chi=0.0, sigma=0.0, n=n), chi, tol=tol,
                              cache=ResultCache(root), jobs=1)
        collapse_seconds = sum(p.seconds for (c, side), p in zero.points.items()
                               if side == "collapse")
        out["bisection_sigma0_collapse_seconds"] = collapse_seconds
        out["bisection_sigma0_seconds"] = time.perf_counter() - start
    out["continuation_speedup_sigma0"] = (out["bisection_sigma0_collapse_seconds"]
                                          / max(out["continuation_sigma0"]["seconds"], 1e-9))
    out["goals"] = {"two_worker_seconds": 180.0, "continuation_speedup": 20.0}
    return out


def bench_presets(repeat: int = 3, out: str | None = None) -> dict:
    """Each accuracy preset (:mod:`spheroid.integrate.presets`) on the Fig. 6 scenario (uniform start) and
    on its regularised variant (``core_radius = 0.1``): median in-Python time, the whole
    ``sizecontrol simulate --accuracy ...`` process, and the error against references computed
    here by Richardson extrapolation (order 2) of BDF-DAE runs at ``rtol = 1e-10`` on
    ``N = 100, 200, 400``: the edge hoop stress of the paper model (its volume has no clean limit,
    the resorbed core changes with N) and the volume ratio of the regularised model."""
    from analysis.studies.tradeoff import richardson
    from spheroid.integrate.presets import PRESETS
    from spheroid.model.parameters import SpheroidParameters
    from spheroid.solver import simulate

    workloads = {"fig6": (SpheroidParameters(), "hoop_stress_edge"),
                 "fig6-core": (SpheroidParameters(core_radius=0.1), "volume_ratio")}

    def value(run, quantity):
        if quantity == "hoop_stress_edge":
            return float(run.profiles().hoop_stress_edge)
        return float(run.volume_ratio[-1])

    references = {}
    for label, (params, quantity) in workloads.items():
        ladder = (100, 200, 400)
        values = [value(simulate(params, n=n, rtol=1e-10, atol=1e-13, t_end=2000), quantity)
                  for n in ladder]
        ref = richardson(ladder, values, order=2.0)
        references[label] = {"quantity": quantity, "n": list(ladder), "values": values,
                             "value": ref.value, "error_estimate": ref.error_estimate}
    rows = []
    for name, preset in PRESETS.items():
        row = {"preset": name, "n": preset.n, "rtol": preset.rtol, "atol": preset.atol,
               "steady_rate": preset.steady_rate, "boundary_tol": preset.boundary_tol}
        for label, (params, quantity) in workloads.items():
            runs = []
            seconds = _median_seconds(lambda: runs.append(simulate(params, accuracy=name,
                                                                   t_end=2000)), repeat)
            run = runs[-1]
            got = value(run, quantity)
            row[label] = {"seconds": seconds, "outcome": run.outcome, quantity: got,
                          "volume_ratio": float(run.volume_ratio[-1]), "nfev": run.stats.nfev,
                          "error": abs(got - references[label]["value"])}
        argv = console_command() + ["simulate", "--accuracy", name, "--json"]
        row["process_seconds"] = _median_seconds(
            lambda: subprocess.run(argv, check=True, capture_output=True), repeat)
        rows.append(row)
    result = {"benchmark": "presets", "repeat": repeat, "references": references, "rows": rows}
    result["markdown"] = presets_markdown(result)
    if out is not None:
        with open(out, "w", encoding="utf-8") as handle:
            handle.write(result["markdown"])
    return result


def presets_markdown(result: dict) -> str:
    """docs/presets.md: the accuracy presets' errors and times (:func:`bench_presets`)."""
    refs = result["references"]
    lines = ["# Accuracy presets: error and time",
             "",
             "Generated by `sizecontrol bench presets --out docs/presets.md` (median of "
             f"{result['repeat']} runs on this machine; times move with its load).",
             "",
             "Errors are those of the Fig. 6 workload: the paper model's edge hoop stress, and the "
             "volume ratio of the regularised model (`core_radius = 0.1`; the paper model's volume "
             "has no clean limit, its resorbed core changes with N). The references are "
             "Richardson extrapolations (order 2) of BDF-DAE at `rtol = 1e-10` on N = 100, 200, "
             "400:", ""]
    for label, ref in refs.items():
        lines.append(f"* `{label}` ({ref['quantity']}): {ref['value']:.10g} "
                     f"(error estimate {ref['error_estimate']:.2g}; values "
                     + ", ".join(f"{v:.10g}" for v in ref["values"]) + ")")
    lines += ["", "| preset | N | rtol / atol | steady rate | boundary tol | Fig. 6 edge hoop "
              "stress error | time | Fig. 6 core V/V0 error | time | whole process |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for row in result["rows"]:
        a, b = row["fig6"], row["fig6-core"]
        lines.append(f"| `{row['preset']}` | {row['n']} | {row['rtol']:g} / {row['atol']:g} | "
                     f"{row['steady_rate']:g} | {row['boundary_tol']:g} | {a['error']:.2g} | "
                     f"{a['seconds']:.3g} s | {b['error']:.2g} | {b['seconds']:.3g} s | "
                     f"{row['process_seconds']:.3g} s |")
    return "\n".join(lines) + "\n"


def bench_continuation(repeat: int = 1, *, chi=(2.0, 4.0, 6.5, 8.0, 10.0), n: int = 50,
                       tols=(1e-3, 1e-6)) -> dict:
    """The collapse boundary at ``sigma* = 0`` by continuation against bisection at equal
    tolerance, with both errors against the analytic line (the goal: continuation at least 20
    times faster at equal accuracy). Bisection below ``tol = 2 steady_rate`` is
    resolution-limited (:mod:`analysis.phase.boundary`, Resolution): its warning is recorded, not
    shown."""
    import warnings

    from analysis.phase.boundary import BoundaryProblem, find_boundary
    from analysis.phase.fold import collapse_fold

    rows = []
    for c in chi:
        problem = BoundaryProblem.of(chi=float(c), sigma=0.0, n=n)
        exact, upper = problem.analytic()
        start = exact + 0.5 * (upper - exact)
        for tol in tols:
            folds = []
            t_cont = _median_seconds(lambda: folds.append(collapse_fold(
                problem.params_at(start), n, mu_start=start, tol_mu=tol)), repeat)
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                points = []
                t_bis = _median_seconds(lambda: points.append(
                    find_boundary(problem, "collapse", tol=tol)), repeat)
            fold, point = folds[-1], points[-1]
            rows.append({"chi": float(c), "tol": tol, "analytic": exact,
                         "continuation_seconds": t_cont, "continuation_status": fold.status,
                         "continuation_error": (None if fold.mu_collapse is None
                                                else abs(fold.mu_collapse - exact)),
                         "bisection_seconds": t_bis, "bisection_runs": point.runs,
                         "bisection_error": None if point.mu is None else abs(point.mu - exact),
                         "bisection_resolution_warning": bool(caught),
                         "speedup": t_bis / max(t_cont, 1e-9)})
    return {"benchmark": "continuation", "repeat": repeat, "sigma": 0.0, "n": n, "rows": rows,
            "goals": {"speedup": 20.0}}


def bench_fold(repeat: int = 1, **kwargs) -> dict:
    """The well-posed collapse line by its witnessed fold (one point, and along a fold curve)
    against the secant search, interleaved (:mod:`analysis.studies.fold_bench`)."""
    from analysis.studies.fold_bench import bench_fold as run

    return run(repeat, **kwargs)


def _write_document(out: str | None, text: str) -> None:
    """Write a generated document to ``out`` (nothing when ``out`` is None)."""
    if out is None:
        return
    try:
        write_text(out, text)
    except OSError as exc:
        raise ParameterError(f"`out`: cannot write {out} ({exc})") from None


def bench_speed(repeat: int = 3, *, baseline: str | None = None, out: str | None = None,
                ida: bool = False) -> dict:
    """Before and after the compiled kernels (:func:`analysis.studies.speed.speed_table`): the
    Fig. 6 scenario at N = 50 and 400 on the numpy reference path and the compiled kernels
    (and on a ``baseline`` checkout when given), the cost per step against ``N``, and the whole
    ``sizecontrol simulate --n 50`` process; ``out`` receives the generated ``docs/speed.md``."""
    from analysis.studies import speed as benchmarks

    if baseline is not None and not Path(baseline).is_dir():
        raise ParameterError(f"`baseline` must be a checkout directory, got {baseline!r}")
    table = benchmarks.speed_table(baseline, repeats=repeat, ida=ida)
    command = "sizecontrol bench speed" + (f" --baseline {baseline}" if baseline else "") + \
        (" --ida" if ida else "") + (f" --out {out}" if out else "")
    text = benchmarks.document(table, command)
    _write_document(out, text)
    return {"benchmark": "speed", "repeat": repeat, **table, "markdown": text, "out": out,
            "goals": benchmarks.GOALS}


def bench_end_to_end(repeat: int = 1, *, baseline: str, out: str | None = None,
                     paper: bool = False) -> dict:
    """The Fig. 7B sweep and the ``sizecontrol figures`` builds (draft; paper too with
    ``paper``) here and in the ``baseline`` checkout, from empty caches, one after the other
    (:mod:`analysis.studies.end_to_end`); ``out`` receives the generated Markdown."""
    from analysis.studies import end_to_end

    if repeat != 1:
        raise ParameterError(f"`repeat` must be 1 for the end-to-end benchmark (each workload "
                             f"takes minutes), got {repeat}")
    result = end_to_end.end_to_end(baseline, qualities=("draft", "paper") if paper else ("draft",))
    command = f"sizecontrol bench end-to-end --baseline {baseline}" + \
        (" --paper" if paper else "") + (f" --out {out}" if out else "")
    text = end_to_end.document(result, command)
    _write_document(out, text)
    return {"benchmark": "end-to-end", **result, "markdown": text, "out": out}
