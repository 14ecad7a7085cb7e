"""``sizecontrol bench fold``: the well-posed model's collapse line by its witnessed fold against
the secant search, per point, interleaved on one machine.

Three ways to one line point at each ``chi``, timed in turn within every repetition (so that a
change of the machine's load falls on all of them):

* ``point`` -- :func:`analysis.phase.continuation.continuation_point` for that ``chi`` alone
  (Newton start from ``g0``, the fold solved directly, one witness run);
* ``curve`` -- :func:`analysis.phase.fold_curve.fold_curve` over all the ``chi`` at once, per
  point (the folds followed along the curve, one witness run each);
* ``secant`` -- :func:`analysis.phase.boundary.find_boundary` at ``tol`` (a verified bracket),
  and at the witness offset, the width of the witnessed fold's bracket
  ``[mu_fold - offset, mu_fold]`` (the other, equal, accuracy).

CPU seconds are medians over the repetitions (wall seconds are reported too); the goals are the
issue's: at least 10x faster per point and within ``tol`` of the secant's line.
"""

from __future__ import annotations

import statistics
import time

__all__ = ["bench_fold", "markdown"]


def _clock():
    return time.perf_counter(), time.process_time()


def _since(start):
    return time.perf_counter() - start[0], time.process_time() - start[1]


def bench_fold(repeat: int = 1, *, chi=(2.0, 4.0, 6.5), sigma: float = 0.15, n: int = 100,
               length: float = 0.1, tol: float = 1e-3) -> dict:
    """The benchmark's payload: one row per ``chi`` (lines, runs, median seconds of each way,
    speed-ups against the secant, the point's split into the fold and its witness run) and
    ``markdown``, the table of docs/boundary_search.md."""
    from analysis.phase.boundary import BoundaryProblem, find_boundary
    from analysis.phase.continuation import continuation_point
    from analysis.phase.fold_curve import WITNESS_OFFSET, fold_curve
    from spheroid.integrate.options import RunOptions
    from spheroid.model.parameters import SpheroidParameters

    chi = [float(c) for c in chi]
    base = BoundaryProblem(SpheroidParameters(chi=chi[0], sigma=sigma).well_posed(length),
                           RunOptions(n=n))
    problems = [base.varied(chi=c) for c in chi]
    fine = WITNESS_OFFSET  # the width of the witnessed fold's bracket [mu_fold - offset, mu_fold]
    times = {way: [[] for _ in chi] for way in ("point", "curve", "secant", "secant_fine")}
    parts = [[] for _ in chi]  # wall seconds of the point's (fold, witness)
    results = {"point": [None] * len(chi), "secant": [None] * len(chi),
               "secant_fine": [None] * len(chi), "curve": None}
    continuation_point(problems[0])  # compiled kernels loaded before any clock runs
    for _ in range(repeat):
        for k, problem in enumerate(problems):
            start = _clock()
            results["point"][k] = row = continuation_point(problem)
            times["point"][k].append(_since(start))
            seen = row.get("witness", {}).get("seconds", 0.0)
            parts[k].append((row["seconds"] - seen, seen))
            start = _clock()
            results["secant"][k] = find_boundary(problem, "collapse", tol=tol)
            times["secant"][k].append(_since(start))
            start = _clock()
            results["secant_fine"][k] = find_boundary(problem, "collapse", tol=fine)
            times["secant_fine"][k].append(_since(start))
        start = _clock()
        results["curve"] = fold_curve(base, "chi", chi)
        wall, cpu = _since(start)
        for k in range(len(chi)):
            times["curve"][k].append((wall / len(chi), cpu / len(chi)))
    rows = []
    for k, c in enumerate(chi):
        med = {way: (statistics.median(t[0] for t in times[way][k]),
                     statistics.median(t[1] for t in times[way][k])) for way in times}
        point, secant = results["point"][k], results["secant"][k]
        curve = results["curve"][k]

        def diff(mu, line=secant.mu):
            return None if mu is None or line is None else mu - line

        rows.append({
            "chi": c, "point_status": point["status"], "point_mu": point["mu_collapse"],
            "point_runs": point["runs"], "curve_status": curve["status"],
            "curve_mu": curve["mu_collapse"], "secant_mu": secant.mu,
            "secant_bracket": list(secant.bracket), "secant_runs": secant.runs,
            "point_difference": diff(point["mu_collapse"]),
            "curve_difference": diff(curve["mu_collapse"]),
            "point_fold_seconds": statistics.median(p[0] for p in parts[k]),
            "point_witness_seconds": statistics.median(p[1] for p in parts[k]),
            "point_cpu_seconds": med["point"][1], "curve_cpu_seconds": med["curve"][1],
            "secant_cpu_seconds": med["secant"][1], "point_seconds": med["point"][0],
            "curve_seconds": med["curve"][0], "secant_seconds": med["secant"][0],
            "speedup_point": med["secant"][1] / max(med["point"][1], 1e-9),
            "speedup_curve": med["secant"][1] / max(med["curve"][1], 1e-9),
            "secant_fine_mu": results["secant_fine"][k].mu,
            "secant_fine_runs": results["secant_fine"][k].runs,
            "secant_fine_cpu_seconds": med["secant_fine"][1],
            "point_fine_difference": diff(point["mu_collapse"], results["secant_fine"][k].mu),
            "speedup_point_fine": med["secant_fine"][1] / max(med["point"][1], 1e-9)})
    payload = {"benchmark": "fold", "repeat": repeat, "sigma": sigma, "n": n, "length": length,
               "tol": tol, "fine_tol": fine, "rows": rows, "goals": {"speedup": 10.0, "difference": tol}}
    payload["markdown"] = markdown(payload)
    return payload


def _cell(value, spec=".5f"):
    return "n/a" if value is None else format(value, spec)


def markdown(payload: dict) -> str:
    """The rows of :func:`bench_fold` as a Markdown table with its command and goals."""
    lines = [f"`sizecontrol bench fold --repeat {payload['repeat']}` (sigma* = "
             f"{payload['sigma']:g}, growth_gradient = {payload['length']:g}, "
             f"N = {payload['n']}, secant at tol = {payload['tol']:g}; CPU seconds, medians of "
             f"{payload['repeat']} interleaved repetitions):", "",
             "| chi | fold line (point / curve) | secant line (runs) | difference | "
             "CPU s point / curve / secant | speed-up point / curve | "
             "point: wall ms fold + witness |",
             "|---|---|---|---|---|---|---|"]
    for r in payload["rows"]:
        lines.append(
            f"| {r['chi']:g} | {_cell(r['point_mu'])} / {_cell(r['curve_mu'])} | "
            f"{_cell(r['secant_mu'])} ({r['secant_runs']}) | "
            f"{_cell(r['point_difference'], '.1e')} | "
            f"{r['point_cpu_seconds']:.3f} / {r['curve_cpu_seconds']:.3f} / "
            f"{r['secant_cpu_seconds']:.3f} | {r['speedup_point']:.1f}x / "
            f"{r['speedup_curve']:.1f}x | {1e3 * r['point_fold_seconds']:.0f} + "
            f"{1e3 * r['point_witness_seconds']:.0f} |")
    lines += ["", f"The secant search at tol = {payload['fine_tol']:g}, the width of the witnessed "
              "fold's bracket:", "",
              "| chi | secant line (runs) | fold - secant | CPU s point / secant | speed-up |",
              "|---|---|---|---|---|"]
    for r in payload["rows"]:
        lines.append(f"| {r['chi']:g} | {_cell(r['secant_fine_mu'])} ({r['secant_fine_runs']}) | "
                     f"{_cell(r['point_fine_difference'], '.1e')} | "
                     f"{r['point_cpu_seconds']:.3f} / {r['secant_fine_cpu_seconds']:.3f} | "
                     f"{r['speedup_point_fine']:.1f}x |")
    return "\n".join(lines)
