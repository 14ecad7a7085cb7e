"""The cost of the gradient regularisation in the compiled kernels: regenerates docs/gradient_kernels.md.

    python -m analysis.studies.gradient_speed [--baseline CHECKOUT] [--repeats 3] [--out docs/gradient_kernels.md]

Times, in one interleaved run (each variant in its own subprocess, timed around ``simulate``
after a warm-up run that loads numba's disk cache; the best of ``--repeats``):

* the paper's model, Fig. 6 at N = 400 (``simulate(SpheroidParameters(), n=400, t_end=500)``)
  on numba's kernels of this checkout and, with ``--baseline``, of an earlier checkout (the
  kernels before the gradient regularisation was added to them): the cost of the new term for
  the model that does not use it, and whether both give the same states bit for bit;
* the same two checkouts' compiled residual and Jacobian alone, per call, at the state of
  Fig. 6 at ``t = 50`` (N = 400; the best of 7 rounds of 3000 and 1000 calls): the kernels'
  own cost without the integrator around them;
* the regularised model ``simulate(SpheroidParameters(mu=1).well_posed(0.1), n=200,
  t_end=2000)`` on the numpy reference path and on numba's kernels of this checkout.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

_CHILD = """
import hashlib, json, sys, time
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
case, kernels = sys.argv[1], sys.argv[2]
simulate(n=8, t_end=1e-3, kernels=kernels)  # loads the compiled kernels
if case == "paper":
    params, kw = SpheroidParameters(), dict(n=400, t_end=500.0)
else:
    params, kw = SpheroidParameters(mu=1.0).well_posed(0.1), dict(n=200, t_end=2000.0)
start = time.perf_counter()
run = simulate(params, kernels=kernels, **kw)
seconds = time.perf_counter() - start
print(json.dumps({"seconds": seconds, "steps": run.stats.steps, "outcome": run.outcome,
                  "t_final": float(run.t[-1]), "volume_ratio": float(run.volume_ratio[-1]),
                  "y_final": run.y[-1].tolist(),
                  "sha256": hashlib.sha256(run.y.tobytes()).hexdigest()}))
"""

_KERNELS = """
import json, time
import numpy as np
from spheroid.kernels import compiled
from spheroid.model.discretization import Discretization, Grid
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
run = simulate(SpheroidParameters(), n=400, t_end=50.0, kernels="numba")
disc = Discretization(Grid(400), SpheroidParameters())
per_cell, par = compiled.model_arrays(disc)
x = disc.combine(run.y[-1], run.z[-1])
w, phi, scale, ab = np.empty((400, 12)), np.empty(1600), np.empty(1600), np.empty((11, 1600))
residual, jacobian = [], []
for _ in range(7):
    start = time.perf_counter()
    for _ in range(3000):
        compiled.dae_residual(x, per_cell, par, w, phi, scale)
    residual.append((time.perf_counter() - start) / 3000)
    start = time.perf_counter()
    for _ in range(1000):
        compiled.dae_jacobian(x, per_cell, par, w, ab)
    jacobian.append((time.perf_counter() - start) / 1000)
print(json.dumps({"residual": min(residual), "jacobian": min(jacobian)}))
"""

ROOT = Path(__file__).resolve().parents[2]


def _run(checkout: Path, case: str, kernels: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(checkout), SIZECONTROL_AOT="0",
               PYTHONDONTWRITEBYTECODE="1")
    code, args = (_KERNELS, []) if case == "kernels" else (_CHILD, [case, kernels])
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                          text=True, env=env, cwd=str(checkout), check=True)
    return json.loads(done.stdout.splitlines()[-1])


def measure(baseline: Path | None, repeats: int) -> dict:
    variants = [("paper", "this checkout, numba", ROOT, "numba")]
    if baseline is not None:
        variants.append(("paper", "baseline, numba", baseline, "numba"))
    variants.append(("kernels", "this checkout", ROOT, "numba"))
    if baseline is not None:
        variants.append(("kernels", "baseline", baseline, "numba"))
    variants += [("gradient", "this checkout, numpy", ROOT, "numpy"),
                 ("gradient", "this checkout, numba", ROOT, "numba")]
    best: dict[str, dict] = {}
    kernels_best: dict[str, dict] = {}
    for _ in range(repeats):
        for case, name, checkout, kernels in variants:
            out = _run(checkout, case, kernels)
            if case == "kernels":
                old = kernels_best.setdefault(name, out)
                kernels_best[name] = {k: min(old[k], out[k]) for k in out}
            elif name + case not in best or out["seconds"] < best[name + case]["seconds"]:
                best[name + case] = dict(out, case=case, name=name)
    return {"rows": list(best.values()), "kernels": kernels_best, "repeats": repeats,
            "baseline": None if baseline is None else _commit(baseline)}


def _commit(checkout: Path) -> str:
    """The commit of a checkout (its path if it is not a git checkout)."""
    done = subprocess.run(["git", "-C", str(checkout), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True)
    return done.stdout.strip() if done.returncode == 0 else str(checkout)


def _table(rows, reference):
    ref = next(r for r in rows if r["name"] == reference)
    lines = ["| variant | seconds | speed-up | steps | outcome | V/V0 | V/V0 rel. diff | "
             "max abs diff of the final y | states bit-identical |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        diff = abs(r["volume_ratio"] / ref["volume_ratio"] - 1.0)
        same = len(r["y_final"]) == len(ref["y_final"])
        ydiff = (max(abs(a - b) for a, b in zip(r["y_final"], ref["y_final"])) if same
                 else float("nan"))
        lines.append(f"| {r['name']} | {r['seconds']:.4f} | {ref['seconds'] / r['seconds']:.2f}x "
                     f"| {r['steps']} | {r['outcome']} | {r['volume_ratio']:.12g} | {diff:.1e} "
                     f"| {ydiff:.1e} | {'yes' if r['sha256'] == ref['sha256'] else 'no'} |")
    return lines


def document(result: dict) -> str:
    rows = result["rows"]
    paper = [r for r in rows if r["case"] == "paper"]
    gradient = [r for r in rows if r["case"] == "gradient"]
    ref_paper = "baseline, numba" if result["baseline"] else "this checkout, numba"
    lines = ["# The gradient regularisation in the compiled kernels: timings", "",
             "Generated by `python -m analysis.studies.gradient_speed"
             + (" --baseline BASELINE" if result["baseline"] else "")
             + f" --repeats {result['repeats']}` (do not edit by hand). Each variant runs in "
             "its own subprocess, timed around `simulate` after a warm-up run that loads "
             "numba's disk cache; the variants are interleaved and each time is the best of "
             f"{result['repeats']} runs. Speed-ups and differences are relative to the first "
             "row of each table; \"bit-identical\" compares every stored state.", "",
             "## The paper's model: Fig. 6 at N = 400",
             "", "`simulate(SpheroidParameters(), n=400, t_end=500, kernels=\"numba\")`"
             + (f"; baseline: commit {result['baseline']} (the kernels without the "
                "gradient term)." if result["baseline"] else "."), ""]
    lines += _table(sorted(paper, key=lambda r: r["name"] != ref_paper), ref_paper)
    ref = result["kernels"].get("baseline", result["kernels"]["this checkout"])
    lines += ["", "The compiled residual and Jacobian alone, per call (microseconds), at the "
              "state of Fig. 6 at t = 50, N = 400 (best of 7 rounds, and of the runs above):", "",
              "| kernels | residual | Jacobian | residual vs first row | Jacobian vs first row |",
              "|---|---|---|---|---|"]
    for name in sorted(result["kernels"], key=lambda k: k != "baseline"):
        r = result["kernels"][name]
        lines.append(f"| {name} | {1e6 * r['residual']:.2f} | {1e6 * r['jacobian']:.2f} | "
                     f"{r['residual'] / ref['residual']:.3f} | "
                     f"{r['jacobian'] / ref['jacobian']:.3f} |")
    lines += ["", "## The regularised model",
              "", "`simulate(SpheroidParameters(mu=1).well_posed(0.1), n=200, "
              "t_end=2000)` on the numpy reference path and on the compiled kernels.", ""]
    lines += _table(sorted(gradient, key=lambda r: r["name"] != "this checkout, numpy"),
                    "this checkout, numpy")
    return "\n".join(lines) + "\n"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", type=Path, default=None,
                        help="an earlier checkout, for the paper model's timing")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "gradient_kernels.md")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    result = measure(args.baseline, args.repeats)
    from symbolic.files import write_text

    write_text(args.out, document(result))
    print(args.out)


if __name__ == "__main__":
    main()
