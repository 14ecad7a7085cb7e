"""Folds of the elastic equilibrium in a run, and an independent check of the state past them.

A run of :func:`spheroid.solver.simulate` follows a branch of elastic equilibria ``z(y)`` of the
stress balance ``eq:full-sphere-stress-balance``. Where the branch folds (a saddle-node: the
Jacobian of the force balances becomes singular), BDF-DAE's step collapses, the run detours on
the nested formulation (``run.stats.fallback_at``) and the elastic solve relaxes to the state
the body snaps to (:meth:`spheroid.model.elastic.EquilibriumSolver._relax`).
:func:`first_fold` examines the first such point of a run: the branch's smallest singular value,
the state past it reached independently by plain Newton, whether that state is a strict local
minimum of the discrete energy ``Pi``, whether it is off the physical branch
(:class:`~spheroid.model.elastic.TensionLimitPassed`), and what moved.

The checks in full: docs/numerics.md, "Elastic folds: what `first_fold` checks
(`analysis/studies/elastic_folds.py`)". ``python -m analysis.studies.elastic_folds`` prints the
tables for the stability-map cells of docs/stability_map.md, "Folds of the elastic equilibrium".
"""

from __future__ import annotations

import math

import numpy as np

from spheroid.model.discretization import LOG3, Discretization, Grid
from spheroid.model.elastic import EquilibriumSolver, TensionLimitPassed
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic.errors import SolverError

__all__ = ["CORE_STARTS", "energy_gradient", "first_fold", "former_failures"]

#: the ``log|A|`` of the resorbed cells in the independent Newton starts
CORE_STARTS = (-20.0, -10.0, -5.0, -2.0, 0.0)
#: how far past the fold the growth state is taken: ``y + PAST F(y)``
PAST = 1e-3


def _z_from_q(disc: Discretization, y: np.ndarray, q: np.ndarray) -> np.ndarray:
    log_v = q + y[: disc.n] + 2.0 * y[disc.n:] + disc.log_volumes
    z = np.empty(2 * disc.n)
    z[0::2], z[1::2] = q, np.logaddexp.accumulate(LOG3 + log_v) / 3.0
    return z


def energy_gradient(disc: Discretization, y: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``dPi/dq`` at ``log|A| = q`` (radii from the kinematic recurrence): the force balances
    are ``E_j = dPi/dr_j`` and ``dr_j/dq_i = v_i / r_j^2`` for ``j >= i``."""
    lin = disc.linearize(y, _z_from_q(disc, y, q))
    force = disc.residual(lin)[0::2] / lin.r_sq
    return np.exp(lin.log_v) * np.cumsum(force[::-1])[::-1]


def _smallest_singular_value(disc, y, z) -> float:
    lin = disc.linearize(y, z)
    _, scale = disc.residual_and_scale(lin)
    return float(np.linalg.svd(disc.jacobian_dense(lin) / scale[:, None], compute_uv=False)[-1])


def _hessian_ratio(disc, y, q, step: float = 1e-6) -> float:
    n = disc.n
    hess = np.array([(energy_gradient(disc, y, q + step * e)
                      - energy_gradient(disc, y, q - step * e)) / (2 * step)
                     for e in np.eye(n)]).T
    mass = np.sqrt(np.exp(y[:n] + 2.0 * y[n:] + disc.log_volumes))
    scaled = hess / np.outer(mass, mass)
    eig = np.linalg.eigvalsh(0.5 * (scaled + scaled.T))
    return float(eig.min() / eig.max())


def _homogeneous_roots(kappa: float, load: float) -> tuple[float, float]:
    """``|A|`` of the homogeneous sphere at ``p_ext = load``: the root on the physical branch
    (below the fold of the load curve) and the far root beyond it (``eq:detA-positive-root``)."""
    from scipy.optimize import brentq

    from spheroid.model.limits import sphere_fold_stretch
    from symbolic import _generated as gen

    fold = sphere_fold_stretch(kappa)
    f = lambda a: gen.sphere_pressure(a, kappa) - load
    # beyond the fold the load falls to a minimum below ``load`` and rises again for good
    grid = fold * 2.0 ** (np.arange(1, 400) / 8.0)
    values = np.array([f(a) for a in grid])
    below = int(np.argmax(values < 0))
    above = below + int(np.argmax(values[below:] > 0))
    return brentq(f, 1.0, fold) ** 3, brentq(f, grid[above - 1], grid[above]) ** 3


def first_fold(params: SpheroidParameters, n: int = 25, t_end: float = 1e4) -> dict:
    """The first fold of the run at ``params`` on ``n`` cells (module docstring), as plain data;
    ``{"fold": False, ...}`` if the run meets none."""
    run = simulate(params, n=n, t_end=t_end, max_steps=max(20_000, 100 * n))
    out = {"outcome": run.outcome, "reason": run.reason, "t_final": run.t_final,
           "fold": run.stats.fallback_at is not None}
    if not out["fold"]:
        return out
    t_star = float(run.stats.fallback_at)
    for margin in (1e-6, 1e-5, 1e-4, 1e-3):  # the last state on the branch, before the detour
        branch = simulate(params, n=n, t_end=t_star * (1.0 - margin))
        if branch.stats.fallback_at is None:
            break
    earlier = simulate(params, n=n, t_end=0.98 * t_star)
    disc = Discretization(Grid(n), params)
    y, z = branch.y[-1], branch.z[-1]
    y_past = y + PAST * disc.rates(disc.linearize(y, z))
    try:
        EquilibriumSolver(disc)._newton(y_past, z)
        newton_fails = False
    except SolverError:
        newton_fails = True
    solver = EquilibriumSolver(disc)
    try:
        snapped = solver.solve(y_past, z, y)
    except TensionLimitPassed as exc:  # the state past the fold is off the physical branch
        out.update(t_fold=t_star, branch_ends=branch.stats.fallback_at is None,
                   newton_fails_past_it=newton_fails, tension_limit_passed=str(exc),
                   max_det_a=float(np.exp(np.max(exc.state.lin.q))),
                   volume_jump=float(math.expm1(3.0 * (exc.state.z[-1] - z[-1]))),
                   homogeneous_roots=_homogeneous_roots(params.kappa, disc.load),
                   hessian_ratio=_hessian_ratio(disc, y_past, exc.state.z[0::2]))
        return out
    resorbed = snapped.lin.log_g < math.log(disc.resorbed_size)
    agree = []
    for start in CORE_STARTS:
        q = z[0::2].copy()
        q[resorbed] = start
        try:
            eq = EquilibriumSolver(disc)._newton(y_past, _z_from_q(disc, y_past, q))
            agree.append(bool(np.max(np.abs(eq.z - snapped.z)) < 1e-7))
        except SolverError:
            agree.append(None)  # no convergence from this start
    dq = np.abs(snapped.z[0::2] - z[0::2])
    out.update(
        t_fold=t_star, t_branch=float(branch.t_final),
        branch_ends=branch.stats.fallback_at is None,
        singular_value=_smallest_singular_value(disc, y, z),
        singular_value_earlier=_smallest_singular_value(disc, earlier.y[-1], earlier.z[-1]),
        newton_fails_past_it=newton_fails, resorbed_cells=int(resorbed.sum()),
        core_log_det_a=(float(np.mean(z[0::2][resorbed])), float(np.mean(snapped.lin.q[resorbed])))
        if resorbed.any() else None,
        max_dq_resorbed=float(dq[resorbed].max()) if resorbed.any() else 0.0,
        max_dq_living=float(dq[~resorbed].max()),
        volume_jump=float(math.expm1(3.0 * (snapped.z[-1] - z[-1]))),
        independent_starts=agree, hessian_ratio=_hessian_ratio(disc, y_past, snapped.z[0::2]))
    return out


def former_failures(*, new_cells: bool = False) -> list[tuple[str, SpheroidParameters]]:
    """The seven cells of the quick stability map that ended in a solver failure before the
    relaxation past folds (N = 25; docs/stability_map.md); with ``new_cells``, the four cells
    added to the map since that failed too."""
    from analysis.phase.stability_cells import place_mu

    base = {"mu": 2.0, "chi": 6.5, "sigma": 0.15, "kappa": 1.0, "load": -1.0}
    cases = [("kappa 100, sigma* 0.3", {"kappa": 100.0, "sigma": 0.3}),
             ("kappa 100, sigma* 0.6", {"kappa": 100.0, "sigma": 0.6}),
             ("kappa 1000, sigma* 0.3", {"kappa": 1e3, "sigma": 0.3}),
             ("kappa 1000, sigma* 0.6", {"kappa": 1e3, "sigma": 0.6}),
             ("kappa 1000, sigma* 0.6, mu inside",
              {"kappa": 1e3, "sigma": 0.6, "mu": place_mu("inside", 6.5, 1e3, -1.0)}),
             ("chi 0, p_ext -10, kappa 1000, sigma* 0.6",
              {"chi": 0.0, "load": -10.0, "kappa": 1e3, "sigma": 0.6,
               "mu": place_mu("inside", 0.0, 1e3, -10.0)}),
             ("chi 0, p_ext 0.3, kappa 1000, sigma* 0.6",
              {"chi": 0.0, "load": 0.3, "kappa": 1e3, "sigma": 0.6,
               "mu": place_mu("inside", 0.0, 1e3, 0.3)})]
    if new_cells:
        from analysis.phase.stability_cells import tension_limit

        cases = [("kappa 1e-3, p_ext 0.99 x limit, sigma* 0.15",
                  {"kappa": 1e-3, "load": 0.99 * tension_limit(1e-3)}),
                 ("kappa 1e4, sigma* 0.15", {"kappa": 1e4}),
                 ("kappa 1e4, sigma* 0.6", {"kappa": 1e4, "sigma": 0.6}),
                 ("floor 1e-6, kappa 1000, sigma* 0.6",
                  {"kappa": 1e3, "sigma": 0.6, "necrotic_floor": 1e-6})]
    return [(name, SpheroidParameters(**{**base, **changes})) for name, changes in cases]


def _main() -> None:
    for new_cells in (False, True):
        _table(former_failures(new_cells=new_cells))
        print()


def _table(cells) -> None:
    print("| cell | outcome | t* | s_min at t* / at 0.98 t* | Newton past t* | resorbed cells: "
          "log\\|A\\| before -> after | max change of log\\|A\\| in living cells | V jump | "
          "independent starts -20/-10/-5/-2/0 | Hessian min/max |")
    print("|" + "---|" * 10)
    mark = {True: "same", False: "other", None: "none"}
    for name, params in cells:
        f = first_fold(params)
        if "tension_limit_passed" in f:
            near, far = f["homogeneous_roots"]
            print(f"| {name} | undecided (tension limit passed) | {f['t_fold']:.6g} | | "
                  f"{'fails' if f['newton_fails_past_it'] else 'converges'} | none resorbed; "
                  f"largest \\|A\\| after: {f['max_det_a']:.4g} (homogeneous sphere at this "
                  f"load: {near:.3g} on the physical branch, {far:.4g} on the far one) | | "
                  f"{f['volume_jump']:.3g} | | {f['hessian_ratio']:.2g} |", flush=True)
            continue
        if not f["fold"] or not f["branch_ends"]:
            print(f"| {name} | {f['outcome']} | no fold | | | | | | | |")
            continue
        core = ("" if f["core_log_det_a"] is None else
                f"{f['resorbed_cells']}: {f['core_log_det_a'][0]:.3g} -> "
                f"{f['core_log_det_a'][1]:.3g}")
        print(f"| {name} | {f['outcome']} | {f['t_fold']:.6g} | {f['singular_value']:.2g} / "
              f"{f['singular_value_earlier']:.2g} | "
              f"{'fails' if f['newton_fails_past_it'] else 'converges'} | {core} | "
              f"{f['max_dq_living']:.2g} | {f['volume_jump']:.2g} | "
              f"{'/'.join(mark[a] for a in f['independent_starts'])} | "
              f"{f['hessian_ratio']:.2g} |", flush=True)


if __name__ == "__main__":
    _main()
