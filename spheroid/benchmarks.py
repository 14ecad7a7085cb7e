"""Speed of the spheroid solver against a previous implementation, measured in one run.

:func:`speed_table` times the Fig. 6 scenario (``SpheroidParameters()``, ``t_end = 500``) with

* the previous implementation: a checkout of an earlier commit (``baseline``), run in a
  subprocess with that checkout first on ``sys.path``; the time is measured inside that process
  around ``simulate`` (so import time is excluded, as in the in-process rows);
* the numpy reference path of this checkout (``kernels="numpy"``);
* the compiled kernels (``kernels="numba"``, after one warm-up run that loads the disk cache);
* SUNDIALS IDA (``method="IDA"``) when scikit-sundae is installed;

interleaved, so that the load of a shared machine falls on all of them alike. It also times the
whole ``sizecontrol simulate --n 50 --json`` process of both checkouts. :func:`markdown` writes
the table of ``docs/speed.md``; regenerate it with ``python -m spheroid.benchmarks BASELINE``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

__all__ = ["speed_table", "markdown"]

_FIG6_T_END = 500.0

_CHILD = """
import json, sys, time
from spheroid.discretization import SpheroidParameters
from spheroid.solver import simulate
n = int(sys.argv[1])
start = time.perf_counter()
run = simulate(SpheroidParameters(), n=n, t_end={t_end})
seconds = time.perf_counter() - start
print(json.dumps({{"seconds": seconds, "volume_ratio": float(run.volume_ratio[-1]),
                  "hoop_stress_edge": run.as_dict()["hoop_stress_edge"],
                  "steps": run.stats.steps}}))
"""


def _env(path: str | None) -> dict:
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    if path is not None:
        env["PYTHONPATH"] = str(path)
    return env


def _baseline_run(baseline: str, n: int) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD.format(t_end=_FIG6_T_END), str(n)],
                         env=_env(baseline), cwd=baseline, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _run(n: int, **kwargs) -> dict:
    from .discretization import SpheroidParameters
    from .solver import simulate

    start = time.perf_counter()
    run = simulate(SpheroidParameters(), n=n, t_end=_FIG6_T_END, **kwargs)
    seconds = time.perf_counter() - start
    return {"seconds": seconds, "volume_ratio": float(run.volume_ratio[-1]),
            "hoop_stress_edge": run.as_dict()["hoop_stress_edge"], "steps": run.stats.steps}


def _process_seconds(path: str | None) -> float:
    """Wall time of a whole ``sizecontrol simulate --n 50 --json`` process."""
    code = "import sys; from analysis.cli import main; sys.exit(main())"
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code, "simulate", "--n", "50", "--json"],
                   env=_env(path), cwd=path or None, capture_output=True, check=True)
    return time.perf_counter() - start


def speed_table(baseline: str, ns=(50, 400), *, repeats: int = 3, ida: bool = True) -> dict:
    """Measure and return the rows of the speed table (see the module docstring).

    Parameters
    ----------
    baseline : path of a checkout of the previous implementation.
    ns : grid sizes of the Fig. 6 runs.
    repeats : repetitions of every measurement (the minimum is reported).
    ida : include ``method="IDA"`` (needs scikit-sundae).
    """
    baseline = str(Path(baseline).resolve())
    _run(min(ns), kernels="numba")  # load the compiled kernels from the disk cache
    rows = []
    for n in ns:
        variants = {"baseline": lambda: _baseline_run(baseline, n),
                    "numpy": lambda: _run(n, kernels="numpy"),
                    "numba": lambda: _run(n, kernels="numba")}
        if ida:
            variants["IDA"] = lambda: _run(n, method="IDA", kernels="numba")
        best: dict[str, dict] = {}
        for _ in range(repeats):
            for name, func in variants.items():  # interleaved
                result = func()
                if name not in best or result["seconds"] < best[name]["seconds"]:
                    best[name] = result
        base = best["baseline"]
        for name, result in best.items():
            rows.append({"n": n, "variant": name, **result,
                         "speedup": base["seconds"] / result["seconds"],
                         "dV": abs(result["volume_ratio"] / base["volume_ratio"] - 1.0),
                         "dhoop": abs(result["hoop_stress_edge"] / base["hoop_stress_edge"] - 1)})
    process = {"baseline": [], "new": []}
    for _ in range(repeats):
        process["baseline"].append(_process_seconds(baseline))
        process["new"].append(_process_seconds(None))
    whole = {name: min(times) for name, times in process.items()}
    whole["speedup"] = whole["baseline"] / whole["new"]
    steps = [(r["n"], r["seconds"] / r["steps"]) for r in rows if r["variant"] == "numba"]
    exponent = float("nan")
    if len(steps) >= 2:
        exponent = float(np.polyfit(np.log([s[0] for s in steps]), np.log([s[1] for s in steps]),
                                    1)[0])
    return {"rows": rows, "process": whole, "cost_per_step_exponent": exponent}


def markdown(table: dict, command: str) -> str:
    """The measured table as markdown."""
    lines = ["| N | variant | seconds | steps | speed-up vs baseline | V/V0 rel. diff | "
             "edge hoop rel. diff |", "|---|---|---|---|---|---|---|"]
    for r in table["rows"]:
        lines.append(f"| {r['n']} | {r['variant']} | {r['seconds']:.4f} | {r['steps']} | "
                     f"{r['speedup']:.1f}x | {r['dV']:.1e} | {r['dhoop']:.1e} |")
    p = table["process"]
    lines += ["", "Whole process `sizecontrol simulate --n 50 --json` (compiled kernels cached): "
              f"baseline {p['baseline']:.2f} s, new {p['new']:.2f} s, {p['speedup']:.2f}x.", "",
              "Cost per step of the compiled BDF-DAE grows like N^"
              f"{table['cost_per_step_exponent']:.2f} (fit over the N above).", "",
              f"Regenerate: `{command}`"]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    base = sys.argv[1]
    result = speed_table(base)
    print(json.dumps(result, indent=1))
    print(markdown(result, f"python -m spheroid.benchmarks {base}"))
