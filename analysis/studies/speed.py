"""Speed of the spheroid solver, before and after the compiled kernels, measured in one run.

:func:`speed_table` times the Fig. 6 scenario (``SpheroidParameters()``, ``t_end = 500``) with the
numpy reference path (``kernels="numpy"``, the "before" of every ratio), the compiled kernels
(``kernels="numba"``, after one warm-up run that loads the disk cache), SUNDIALS IDA
(``method="IDA"``) when asked for and scikit-sundae is installed, and optionally a checkout of an
earlier commit (``baseline``), timed around ``simulate`` inside a subprocess of that checkout
(its own interpreter, :func:`analysis.studies.end_to_end.python_of`, in its folder so that its
packages come first on ``sys.path``; import time excluded, as in the in-process rows). The runs
are interleaved, so that the load of a shared machine falls on all of them alike.

It also times the compiled BDF-DAE alone over more grid sizes (the cost per step against
``N``), the whole ``sizecontrol simulate --n 50 --json`` process of this checkout (and of the
baseline), with ``PYTHONDONTWRITEBYTECODE=1`` and with bytecode cached in a
``PYTHONPYCACHEPREFIX`` folder of its own (written by an untimed first run; no measured process
writes into a checkout), and what such a process spends its time on (imports, loading the
compiled cache, the run).

:func:`document` writes ``docs/speed.md``, which holds the measurements; regenerate it with
``sizecontrol bench speed --baseline BASELINE --out docs/speed.md`` or
``python -m analysis.studies.speed [BASELINE]``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from .end_to_end import ROOT
from .end_to_end import _run as _run_in

__all__ = ["speed_table", "whole_process", "document", "GOALS"]

_FIG6_T_END = 500.0
#: the speed-ups asked for: Fig. 6 at N = 400 in-process, and the whole N = 50 process
GOALS = {"n400": 10.0, "process": 4.0}

# runs in the measured checkout, which may be an earlier one (SpheroidParameters lived in
# spheroid/parameters.py, and before that in spheroid/discretization.py)
_CHILD = """
import json, os, sys, time
import spheroid
_here = os.path.dirname(spheroid.__file__)
if os.path.exists(os.path.join(_here, "model", "parameters.py")):
    from spheroid.model.parameters import SpheroidParameters
elif os.path.exists(os.path.join(_here, "parameters.py")):
    from spheroid.parameters import SpheroidParameters
else:  # by the checkout's files: an import error could be answered by another installation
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

# the phases of a ``sizecontrol simulate --n 50`` process, each timed once in a fresh interpreter
_PHASES = """
import json, time
marks = [("start", time.perf_counter())]
import numpy
marks.append(("import numpy", time.perf_counter()))
import analysis.cli, analysis.cli.simulate, spheroid.solver
marks.append(("import analysis.cli, analysis.cli.simulate, spheroid.solver", time.perf_counter()))
from spheroid.kernels import aot
aot.kernels("auto")
marks.append(("load the compiled kernels (" + aot.status() + ")", time.perf_counter()))
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
run = simulate(SpheroidParameters(), n=50, t_end=500)
marks.append(("simulate(n=50, t_end=500)", time.perf_counter()))
run.as_dict()
marks.append(("run.as_dict() (the JSON output)", time.perf_counter()))
print(json.dumps([(name, t - marks[i][1]) for i, (name, t) in enumerate(marks[1:])]))
"""


def _env(kernels: str | None = None, bytecode: str | None = None) -> dict:
    """The environment of a measured process (added to this one's): ``kernels`` the folder of
    its ahead-of-time kernels (:func:`spheroid.kernels.aot.cache_folder`); bytecode written to and read
    from the folder ``bytecode``, or (None) not written at all."""
    env = ({"PYTHONDONTWRITEBYTECODE": "1", "PYTHONPYCACHEPREFIX": ""} if bytecode is None
           else {"PYTHONDONTWRITEBYTECODE": "", "PYTHONPYCACHEPREFIX": bytecode})
    if kernels is not None:
        env["SIZECONTROL_KERNELS"] = kernels
    return env


def _last_json(stdout: str):
    return json.loads(stdout.strip().splitlines()[-1])


def _baseline_run(baseline: str, n: int) -> dict:
    _, out = _run_in(Path(baseline), ["-c", _CHILD.format(t_end=_FIG6_T_END), str(n)], _env())
    return _last_json(out)


def _run(n: int, **kwargs) -> dict:
    from spheroid.model.parameters import SpheroidParameters
    from spheroid.solver import simulate

    start = time.perf_counter()
    run = simulate(SpheroidParameters(), n=n, t_end=_FIG6_T_END, **kwargs)
    seconds = time.perf_counter() - start
    return {"seconds": seconds, "volume_ratio": float(run.volume_ratio[-1]),
            "hoop_stress_edge": run.as_dict()["hoop_stress_edge"], "steps": run.stats.steps}


# a whole ``sizecontrol simulate`` process that says, after the command's JSON, which kernels
# it ran on
_PROCESS = """
import json, sys
from analysis.cli import main
code = main()
aot = sys.modules.get("spheroid.kernels.aot") or sys.modules.get("spheroid.aot")
kernels = ("aot" if aot is not None and getattr(aot, "loaded", lambda: None)() is not None
           else "numba (jit)" if "numba" in sys.modules else "numpy")
print(json.dumps({"kernels": kernels, "scipy": "scipy" in sys.modules,
                  "numba": "numba" in sys.modules}))
sys.exit(code)
"""


def _process_seconds(checkout: Path, cache: str | None = None,
                     bytecode: str | None = None) -> tuple[float, dict]:
    """Wall time of a whole ``sizecontrol simulate --n 50 --json`` process of ``checkout``, and
    which kernels it used (``{"kernels": ..., "scipy": imported?, "numba": imported?}``);
    ``cache`` and ``bytecode`` as in :func:`_env`."""
    seconds, out = _run_in(checkout, ["-c", _PROCESS, "simulate", "--n", "50", "--json"],
                           _env(cache, bytecode))
    return seconds, _last_json(out)


def _phases(cache: str | None = None, repeats: int = 5) -> list:
    """What a ``sizecontrol simulate`` process of this checkout spends its time on (no bytecode
    written): the start of the interpreter (``python -c pass``, best of ``repeats``), then the
    phases of one process."""
    start = min(_run_in(ROOT, ["-c", "pass"], _env(cache))[0] for _ in range(repeats))
    return [("start the interpreter (python -c pass, with site)", start),
            *_last_json(_run_in(ROOT, ["-c", _PHASES], _env(cache))[1])]


def _best(variants: dict, repeats: int) -> dict:
    best: dict[str, dict] = {}
    for _ in range(repeats):
        for name, func in variants.items():  # interleaved
            result = func()
            if name not in best or result["seconds"] < best[name]["seconds"]:
                best[name] = result
    return best


def whole_process(baseline: str | None = None, *, repeats: int = 5) -> tuple[dict, list]:
    """The whole ``sizecontrol simulate --n 50 --json`` processes of this checkout (and of
    ``baseline``): the first run, which builds the ahead-of-time kernels into an empty cache,
    then the best of ``repeats`` interleaved later runs, with modules compiled and with bytecode
    cached (module docstring); and :func:`_phases`. Returns ``(process, phases)``."""
    import os
    import tempfile

    with tempfile.TemporaryDirectory(prefix="sizecontrol-bench-") as folder:
        cache = os.path.join(folder, "kernels")
        # the first process builds the ahead-of-time kernels into an empty cache
        first, first_kernels = _process_seconds(ROOT, cache)
        checkouts = {"new": (ROOT, cache)}
        if baseline is not None:
            checkouts = {"baseline": (Path(baseline), None), **checkouts}
        bytecode = {name: os.path.join(folder, f"bytecode-{name}") for name in checkouts}
        for name, (checkout, kernels) in checkouts.items():  # writes the bytecode, untimed
            _process_seconds(checkout, kernels, bytecode[name])
        times = {(name, cached): [] for cached in (False, True) for name in checkouts}
        used = {}
        for _ in range(repeats):
            for name, cached in times:  # interleaved
                checkout, kernels = checkouts[name]
                seconds, used[name] = _process_seconds(checkout, kernels,
                                                       bytecode[name] if cached else None)
                times[name, cached].append(seconds)
        phases = _phases(cache)
    whole = {name: min(times[name, False]) for name in checkouts}
    whole["cached"] = {name: min(times[name, True]) for name in checkouts}
    whole.update(first=first, first_kernels=first_kernels, kernels=used, repeats=repeats)
    if baseline is not None:
        whole["speedup"] = whole["baseline"] / whole["new"]
        whole["cached"]["speedup"] = whole["cached"]["baseline"] / whole["cached"]["new"]
    return whole, phases


def speed_table(baseline: str | None = None, ns=(50, 400), *, repeats: int = 3,
                exponent_ns=(25, 50, 100, 200, 400), ida: bool = False) -> dict:
    """Measure and return the rows of the speed table (see the module docstring).

    Parameters
    ----------
    baseline : path of a checkout of the previous implementation, or ``None``.
    ns : grid sizes of the Fig. 6 runs of every variant.
    repeats : repetitions of every measurement (the minimum is reported).
    exponent_ns : grid sizes of the compiled runs whose cost per step is fitted to ``N^p``.
    ida : include ``method="IDA"`` (needs scikit-sundae).
    """
    baseline = None if baseline is None else str(Path(baseline).resolve())
    _run(min(ns), kernels="numba")  # load the compiled kernels from the disk cache
    rows = []
    for n in ns:
        variants = {"numpy": lambda: _run(n, kernels="numpy"),
                    "numba": lambda: _run(n, kernels="numba")}
        if baseline is not None:
            variants = {"baseline": lambda: _baseline_run(baseline, n), **variants}
        if ida:
            variants["IDA"] = lambda: _run(n, method="IDA", kernels="numba")
        best = _best(variants, repeats)
        ref = best["baseline" if baseline is not None else "numpy"]
        for name, result in best.items():
            row = {"n": n, "variant": name, **result,
                   "speedup_vs_numpy": best["numpy"]["seconds"] / result["seconds"],
                   "dV": abs(result["volume_ratio"] / ref["volume_ratio"] - 1.0),
                   "dhoop": abs(result["hoop_stress_edge"] / ref["hoop_stress_edge"] - 1.0)}
            if baseline is not None:
                row["speedup_vs_baseline"] = best["baseline"]["seconds"] / result["seconds"]
            rows.append(row)
    compiled = _best({n: (lambda n=n: _run(n, kernels="numba")) for n in exponent_ns}, repeats)
    per_step = [(n, compiled[n]["seconds"] / compiled[n]["steps"]) for n in exponent_ns]
    exponent = float("nan")
    if len(per_step) >= 2:
        exponent = float(np.polyfit(np.log([s[0] for s in per_step]),
                                    np.log([s[1] for s in per_step]), 1)[0])
    whole, phases = whole_process(baseline, repeats=max(repeats, 5))
    return {"rows": rows, "baseline": baseline, "repeats": repeats, "process": whole,
            "per_step": per_step, "cost_per_step_exponent": exponent, "phases": phases}


def _speedup(row, key):
    return f"{row[key]:.1f}x" if key in row else "-"


def markdown(table: dict) -> str:
    """The measured tables of :func:`speed_table` as markdown."""
    lines = ["| N | variant | seconds | steps | speed-up vs numpy | speed-up vs baseline | "
             "V/V0 rel. diff | edge hoop rel. diff |", "|---|---|---|---|---|---|---|---|"]
    for r in table["rows"]:
        lines.append(f"| {r['n']} | {r['variant']} | {r['seconds']:.4f} | {r['steps']} | "
                     f"{_speedup(r, 'speedup_vs_numpy')} | {_speedup(r, 'speedup_vs_baseline')} | "
                     f"{r['dV']:.1e} | {r['dhoop']:.1e} |")
    lines += ["", "Cost per step of the compiled BDF-DAE:", "", "| N | ms per step |",
              "|---|---|"]
    lines += [f"| {n} | {1e3 * s:.4f} |" for n, s in table["per_step"]]
    lines += ["", f"Fitted exponent: cost per step ~ N^{table['cost_per_step_exponent']:.2f}."]
    p = table["process"]

    def used(name):
        k = p.get("kernels", {}).get(name)
        if not k:
            return "-"
        loaded = [m for m in ("numba", "scipy") if k.get(m)]
        return f"{k['kernels']}; imports {', '.join(loaded) if loaded else 'neither numba nor scipy'}"

    lines += ["", f"Whole process `sizecontrol simulate --n 50 --json` (best of "
              f"{p.get('repeats', table['repeats'])}, interleaved; the first run of this "
              "checkout builds the ahead-of-time kernels into an empty cache; bytecode "
              "\"compiled\": `PYTHONDONTWRITEBYTECODE=1`, every module of a checkout compiled in "
              "every process; \"cached\": as after a first run, in a folder of its own):", "",
              "| process | bytecode | seconds | kernels | speed-up vs baseline |",
              "|---|---|---|---|---|"]
    if "baseline" in p:
        lines.append(f"| baseline | compiled | {p['baseline']:.3f} | {used('baseline')} | 1.0x |")
    if "first" in p:
        k = p["first_kernels"]
        lines.append(f"| new, first run (build) | compiled | {p['first']:.2f} | {k['kernels']} | "
                     + (f"{p['baseline'] / p['first']:.2f}x |" if "baseline" in p else "- |"))
    lines.append(f"| new, later runs | compiled | {p['new']:.3f} | {used('new')} | "
                 + (f"{p['speedup']:.2f}x |" if "baseline" in p else "- |"))
    cached = p.get("cached", {})
    if "baseline" in cached:
        lines.append(f"| baseline | cached | {cached['baseline']:.3f} | {used('baseline')} | "
                     "1.0x |")
    if "new" in cached:
        lines.append(f"| new, later runs | cached | {cached['new']:.3f} | {used('new')} | "
                     + (f"{cached['speedup']:.2f}x |" if "speedup" in cached else "- |"))
    lines += ["", "Where such a process spends its time (this checkout, modules compiled; one "
              "fresh interpreter, cumulative imports):", "", "| phase | seconds |", "|---|---|"]
    lines += [f"| {name} | {seconds:.3f} |" for name, seconds in table["phases"]]
    return "\n".join(lines) + "\n"


def _goals(table: dict) -> list[str]:
    out = []
    row = next((r for r in table["rows"] if r["n"] == 400 and r["variant"] == "numba"), None)
    key = "speedup_vs_baseline" if table["baseline"] else "speedup_vs_numpy"
    if row is not None:
        met = "reached" if row[key] >= GOALS["n400"] else "not reached"
        out.append(f"* Fig. 6 at N = 400, >= {GOALS['n400']:g}x: {met}, {row[key]:.1f}x "
                   f"({key.replace('_', ' ')}).")
    if "speedup" in table["process"]:
        for label, s in (("modules compiled in every process", table["process"]["speedup"]),
                         ("bytecode cached", table["process"].get("cached", {}).get("speedup"))):
            if s is not None:
                met = "reached" if s >= GOALS["process"] else "not reached"
                out.append(f"* Whole N = 50 process ({label}), >= {GOALS['process']:g}x: "
                           f"{met}, {s:.2f}x.")
    return out


def document(table: dict, command: str) -> str:
    """The whole of ``docs/speed.md`` from a :func:`speed_table` result."""
    base = (f"a checkout of an earlier commit ({table['baseline']}), run in a subprocess of its "
            "own interpreter (its `.venv` when it has one) and timed around `simulate`, "
            if table["baseline"] else "")
    head = ["# Speed of the spheroid solver", "",
            "Generated by `analysis.studies.speed` (do not edit by hand). One run interleaves "
            f"{base}the numpy reference path of this checkout (`kernels=\"numpy\"`, the "
            "\"before\") and the compiled kernels (`kernels=\"numba\"`, loaded from the disk "
            "cache). Workload: the Fig. 6 scenario, `simulate(SpheroidParameters(), n=N, "
            f"t_end=500)`. Each time is the best of {table['repeats']} runs. The differences are "
            "relative to the baseline's (else the numpy path's) final `V/V0` and edge hoop "
            "stress.", ""]
    tail = ["", "## Goals", ""] + _goals(table) + ["", f"Regenerate: `{command}`"]
    return "\n".join(head) + "\n" + markdown(table) + "\n".join(tail) + "\n"


if __name__ == "__main__":
    base = sys.argv[1] if len(sys.argv) > 1 else None
    result = speed_table(base)
    print(json.dumps(result, indent=1))
    print(document(result, "python -m analysis.studies.speed" + (f" {base}" if base else "")))
