"""Whole workloads against an earlier checkout, measured in one run: the Fig. 7B sweep and the
``sizecontrol figures`` builds from an empty cache (``sizecontrol bench end-to-end``).

Each workload runs in a fresh process of the checkout it measures (its own interpreter,
``DIR/.venv/bin/python`` when the checkout has one, with the checkout first on ``sys.path``), so
the earlier implementation is timed as it was, on the same machine, in the same session. Every
run starts from an empty result cache. The sweep is compared point by point: the largest
difference between the two checkouts' boundaries must stay within the bracket width ``tol``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from symbolic.errors import ParameterError

__all__ = ["SWEEP", "python_of", "run_sweep", "run_figures", "end_to_end", "document"]

#: the Fig. 7B sweep: 21 chi in [0, 10], both boundaries, sigma* = 0.15, N = 50, tol 1e-3,
#: 2 worker processes
SWEEP = {"chi_count": 21, "sigma": 0.15, "n": 50, "tol": 1e-3, "jobs": 2}
ROOT = Path(__file__).resolve().parents[2]

# Runs in the measured checkout; it knows both layouts (analysis/phase/ and the earlier flat one).
_SWEEP_SCRIPT = """
import json, sys, tempfile, time
import numpy as np
try:
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.sweep import boundary_sweep
    from analysis.runtime.cache import ResultCache
except ImportError:
    from analysis.boundary import BoundaryProblem, boundary_sweep
    from analysis.cache import ResultCache
if __name__ == "__main__":
    spec = json.loads(sys.argv[1])
    chi = np.linspace(0.0, 10.0, spec["chi_count"])
    problem = BoundaryProblem.of(chi=0.0, sigma=spec["sigma"], n=spec["n"])
    with tempfile.TemporaryDirectory() as root:
        start = time.perf_counter()
        sweep = boundary_sweep(problem, chi, tol=spec["tol"], cache=ResultCache(root),
                               jobs=spec["jobs"])
        seconds = time.perf_counter() - start
    points = list(sweep.points.values())
    print(json.dumps({"seconds": seconds,
                      "runs_per_point": float(np.mean([p.runs for p in points])),
                      "undecided": sum(p.status != "converged" for p in points),
                      "rows": [{k: r[k] for k in ("chi", "mu_collapse", "mu_unbounded")}
                               for r in sweep.rows()]}))
"""


def python_of(checkout: Path) -> str:
    """The interpreter of ``checkout``: its ``.venv`` if it has one, else this one."""
    candidate = checkout / ".venv" / "bin" / "python"
    return str(candidate) if candidate.exists() else sys.executable


def _run(checkout: Path, argv: list[str], env: dict | None = None) -> tuple[float, str]:
    start = time.perf_counter()
    done = subprocess.run([python_of(checkout), *argv], cwd=checkout, capture_output=True,
                          text=True, env={**os.environ, **(env or {})})
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise ParameterError(f"`baseline`: the run in {checkout} failed ({tail})")
    return seconds, done.stdout


def run_sweep(checkout: Path) -> dict:
    """The Fig. 7B sweep (:data:`SWEEP`) in ``checkout``, from an empty cache."""
    _, out = _run(checkout, ["-c", _SWEEP_SCRIPT, json.dumps(SWEEP)])
    return json.loads(out.strip().splitlines()[-1])


def run_figures(checkout: Path, quality: str) -> float:
    """Seconds of the whole ``sizecontrol figures --quality QUALITY`` process in ``checkout``,
    from an empty cache, into a temporary folder."""
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        seconds, _ = _run(checkout, ["-m", "analysis.cli", "figures", "--quality", quality,
                                     "--out", out], env={"SIZECONTROL_CACHE": cache})
    return seconds


def _max_difference(a: list[dict], b: list[dict]) -> float | None:
    diffs = [abs(x[k] - y[k]) for x, y in zip(a, b) for k in ("mu_collapse", "mu_unbounded")
             if x[k] is not None and y[k] is not None]
    return max(diffs) if diffs else None


def end_to_end(baseline: str, *, qualities=("draft",)) -> dict:
    """The sweep and the figure builds here and in ``baseline``, with the ratios."""
    base = Path(baseline)
    if not base.is_dir():
        raise ParameterError(f"`baseline` must be a checkout directory, got {baseline!r}")
    new, old = run_sweep(ROOT), run_sweep(base)
    rows = [{"workload": "Fig. 7B sweep", "baseline_s": old["seconds"], "new_s": new["seconds"],
             "ratio": old["seconds"] / new["seconds"],
             "runs_per_point": f"{old['runs_per_point']:.2f} -> {new['runs_per_point']:.2f}",
             "max_boundary_difference": _max_difference(old["rows"], new["rows"]),
             "undecided": f"{old['undecided']} -> {new['undecided']}"}]
    for quality in qualities:
        t_new, t_old = run_figures(ROOT, quality), run_figures(base, quality)
        rows.append({"workload": f"sizecontrol figures --quality {quality}", "baseline_s": t_old,
                     "new_s": t_new, "ratio": t_old / t_new})
    return {"baseline": str(base), "sweep": SWEEP, "rows": rows}


def document(result: dict, command: str) -> str:
    """The Markdown of ``docs/speed_end_to_end.md``."""
    lines = ["# Whole workloads against an earlier checkout", "",
             "Generated by `analysis.studies.end_to_end` (do not edit by hand). Each workload "
             "runs in a fresh process of each checkout, from an empty result cache, one after "
             f"the other in one session. Baseline: `{result['baseline']}`. The sweep: "
             f"{SWEEP['chi_count']} chi in [0, 10], both boundaries, sigma* = {SWEEP['sigma']}, "
             f"N = {SWEEP['n']}, tol {SWEEP['tol']:g}, {SWEEP['jobs']} worker processes.", "",
             "| workload | baseline (s) | this checkout (s) | speed-up | notes |",
             "|---|---|---|---|---|"]
    for row in result["rows"]:
        notes = []
        if "runs_per_point" in row:
            notes.append(f"runs per point {row['runs_per_point']}")
            if row["max_boundary_difference"] is not None:
                notes.append(f"largest boundary difference {row['max_boundary_difference']:.2g} "
                             f"(tol {SWEEP['tol']:g})")
            notes.append(f"undecided points {row['undecided']}")
        lines.append(f"| {row['workload']} | {row['baseline_s']:.1f} | {row['new_s']:.1f} | "
                     f"{row['ratio']:.1f}x | {'; '.join(notes)} |")
    lines += ["", f"Regenerate: `{command}`", ""]
    return "\n".join(lines)
