"""Pseudo-arclength continuation of steady states in ``mu*`` and the folds of a branch.

With ``X = (x, mu)``, the unit tangent ``t`` at the last point and the predictor
``X_p = X_0 + ds t``, the corrector solves

.. math:: \\Phi(x, \\mu) = 0, \\qquad \\langle t, X - X_p \\rangle = 0 \\tag{S3}

by Newton's method with bordering on the banded LU of ``J = dPhi/dx``,

.. math:: J w_1 = p, \\quad J w_2 = f, \\quad
          \\delta\\mu = \\frac{g - c \\cdot w_2}{d - c \\cdot w_1}, \\quad
          \\delta x = w_2 - \\delta\\mu\\, w_1 , \\tag{S4}

and a fold (limit point) in ``mu`` is where

.. math:: t_\\mu(s_f) = 0 . \\tag{S5}

The scalar product, the refinement, the tangent, the step control, the fold search and the
global/local test: docs/numerics.md, "Pseudo-arclength continuation and fold location
(`spheroid/steady/continuation.py`)".
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from symbolic.errors import ParameterError, SolverError, check_int, check_real

from ..model.discretization import Discretization
from ..model.layout import LR, LT, SLOTS
from .newton import check_state, diagnose, frozen_system, newton_solve
from .system import Evaluation, SteadySystem, linear_stability

__all__ = ["Branch", "BranchPoint", "continue_branch"]

@dataclass(frozen=True)
class BranchPoint:
    """One steady state on a branch.

    Attributes
    ----------
    s : accumulated pseudo-arclength (weighted norm of the module docstring).
    mu : ``mu*``.
    volume : current volume over that of the stress-free initial ball, ``r_N^3``.
    mean_log_g : volume-weighted mean ``log|G|`` over the initial cells.
    max_real : largest real part of the eigenvalues of (S2) (the growth rate of the fastest
        perturbation); ``stable`` iff ``< 0`` (None when not computed).
    t_mu : ``mu`` component of the unit tangent (``0`` at a fold).
    residual, iterations : of the corrector.
    x : the state.
    """

    s: float
    mu: float
    volume: float
    mean_log_g: float
    max_real: float | None
    stable: bool | None
    t_mu: float
    residual: float
    iterations: int
    x: np.ndarray = field(repr=False)


@dataclass(frozen=True)
class Branch:
    """A branch of steady states computed by pseudo-arclength continuation in ``mu*``.

    Attributes
    ----------
    points : the branch points in order (the located fold included, flagged by ``fold_index``).
    fold_found : a fold (S5) was bracketed and located; ``mu_fold`` its ``mu*`` (None if not).
    fold_index : index of the fold in ``points``.
    fold_mode_radius : initial radius ``sum_k w_k R_k`` weighted by the fold's null vector in
        the growth variables (``w`` normalised to 1): about 1/2 for the uniform mode, small for a
        fold localised at the centre. The null vector is taken as the secant ``x_b - x_a`` of the
        two branch points that bracket the fold (``x(s) = x_fold + phi (s - s_fold) + O(ds^2)``),
        not as the tangent at the located fold: there ``J`` is singular to round-off, and at
        ``sigma* = 0`` several other modes are within 1e-10 of singular too (measured, N = 50,
        chi = 9), so the tangent's direction is round-off (participation 0.04 instead of 1).
    fold_participation : ``1 / (N sum w_k^2)`` (1 for a uniform mode, ``1/N`` for one cell).
    status : ``"fold"``, ``"mu_stop"``, ``"max_points"``, ``"step_too_small"``,
        ``"singular"`` or ``"start_failed"``; ``message`` says more.
    newton_iterations, factorizations, solves, rejected_steps, seconds : work.
    frozen : mask of cells whose growth was frozen (``freeze_resorbed``).
    """

    points: tuple[BranchPoint, ...]
    fold_found: bool
    mu_fold: float | None
    fold_index: int | None
    fold_mode_radius: float | None
    fold_participation: float | None
    status: str
    message: str
    newton_iterations: int
    factorizations: int
    solves: int
    rejected_steps: int
    seconds: float
    frozen: np.ndarray

    @property
    def success(self) -> bool:
        return self.status in ("fold", "mu_stop", "max_points")

    def _array(self, name):
        return np.array([np.nan if getattr(p, name) is None else getattr(p, name)
                         for p in self.points], dtype=float)

    mu = property(lambda self: self._array("mu"))
    volume = property(lambda self: self._array("volume"))
    max_real = property(lambda self: self._array("max_real"))
    t_mu = property(lambda self: self._array("t_mu"))

    @property
    def stable(self) -> np.ndarray:
        return np.array([bool(p.stable) for p in self.points])

    def plot(self, ax=None):
        """``V`` against ``mu*``, stable points solid, unstable dashed, the fold marked;
        returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(4.5, 3.5))
        mu, vol, stable = self.mu, self.volume, self.stable
        ax.plot(np.where(stable, mu, np.nan), np.where(stable, vol, np.nan), "k-", label="stable")
        ax.plot(np.where(~stable, mu, np.nan), np.where(~stable, vol, np.nan), "k--",
                label="unstable")
        if self.fold_index is not None:
            fold = self.points[self.fold_index]
            ax.plot([fold.mu], [fold.volume], "ro", ms=5, label="fold")
        ax.set_xlabel(r"$\hat\mu^*$")
        ax.set_ylabel(r"$V / V_{ref}$")
        ax.legend(fontsize=7)
        return ax


class _Continuation:
    """State and helpers of one continuation run (tangent, corrector, fold location)."""

    def __init__(self, system: SteadySystem, tol: float, maxiter: int, max_step: float,
                 stability: bool):
        self.system = system
        self.tol, self.maxiter, self.max_step = tol, maxiter, max_step
        self.stability = stability
        self.weight = 1.0 / system.size  # <a, b> = a_x . b_x / (4N) + a_mu b_mu
        self.newton_iterations = 0

    def dot(self, a_x, a_mu, b_x, b_mu) -> float:
        return float(np.dot(a_x, b_x) * self.weight + a_mu * b_mu)

    def bordered(self, lu, ab, p, c, d, f, g):
        """Solve ``[[J, p], [c^T, d]] (u, v) = (f, g)`` by block elimination (S4), with one step
        of iterative refinement if the bordered residual is not at round-off."""
        system = self.system

        def eliminate(f_, g_):
            w = system.solve(lu, np.column_stack((p, f_)))
            w1, w2 = w[:, 0], w[:, 1]
            v_ = (g_ - c @ w2) / (d - c @ w1)
            return w2 - v_ * w1, v_

        u, v = eliminate(f, g)
        r_f = f - system.matvec(ab, u) - p * v
        r_g = g - c @ u - d * v
        size = np.max(np.abs(f)) + abs(g) + np.finfo(float).tiny
        if max(np.max(np.abs(r_f)), abs(r_g)) > 1e-12 * size:
            du, dv = eliminate(r_f, r_g)
            u, v = u + du, v + dv
        return u, v

    def linear_parts(self, ev: Evaluation):
        system = self.system
        ab = system.jacobian(ev)
        lu = system.factor(ab)
        return ab, lu, system.dphi_dmu(ev)

    def tangent(self, ev: Evaluation, t_old=None, direction: float = 1.0):
        """Unit tangent at a converged point: ``J t_x + p t_mu = 0`` with ``<t_old, t> = 1``
        (or ``t_mu = direction`` before the first step); None if ``J`` is singular."""
        ab, lu, p = self.linear_parts(ev)
        if lu is None:
            return None
        if t_old is None:
            t_x, t_mu = -self.system.solve(lu, p) * direction, direction
        else:
            t_x, t_mu = self.bordered(lu, ab, p, t_old[0] * self.weight, t_old[1],
                                      np.zeros(self.system.size), 1.0)
        norm = math.sqrt(self.dot(t_x, t_mu, t_x, t_mu))
        return t_x / norm, t_mu / norm

    def correct(self, x_pred, mu_pred, t):
        """Newton on (S3) from the predictor; returns (evaluation, iterations) or (None, it)."""
        system = self.system
        c, d = t[0] * self.weight, t[1]
        x, mu = x_pred.copy(), float(mu_pred)
        previous = math.inf
        for iteration in range(self.maxiter + 1):
            ev = system.evaluate(x, mu)
            if ev is None:
                return None, iteration
            if ev.residual <= self.tol:
                return ev, iteration
            if iteration == self.maxiter or ev.residual > 0.5 * previous and iteration >= 2:
                return None, iteration  # slow or diverging: the caller shrinks the step
            previous = ev.residual
            ab, lu, p = self.linear_parts(ev)
            if lu is None:
                return None, iteration
            gap = self.dot(t[0], t[1], x - x_pred, mu - mu_pred)
            dx, dmu = self.bordered(lu, ab, p, c, d, -ev.phi, -gap)
            self.newton_iterations += 1
            if not (np.all(np.isfinite(dx)) and math.isfinite(dmu)):
                return None, iteration
            biggest = max(float(np.max(np.abs(dx))), abs(dmu))
            if biggest > self.max_step:
                return None, iteration  # the predictor was too far off: shrink the step
            x, mu = x + dx, mu + dmu
        return None, self.maxiter

    def point(self, ev: Evaluation, s: float, t_mu: float, iterations: int) -> BranchPoint:
        system = self.system
        max_real = stable = None
        if self.stability:
            _, max_real, stable = linear_stability(system.at(ev.mu), ev.lin, system.living)
        volumes = system.disc.grid.volumes
        mean = float(np.sum(ev.lin.log_g * volumes) / np.sum(volumes))
        return BranchPoint(s=s, mu=ev.mu, volume=float(np.exp(3.0 * ev.lin.rho[-1])),
                           mean_log_g=mean, max_real=max_real, stable=stable, t_mu=t_mu,
                           residual=ev.residual, iterations=iterations, x=ev.x.copy())

    # ------------------------------------------------------------------ fold (S5)
    def locate_fold(self, start: tuple, end: tuple, tol_mu: float, maxiter: int = 40):
        """Illinois regula falsi on ``t_mu(sigma)`` between two bracketing points.

        ``start = (ev, t, s)`` is the earlier point with its tangent and arclength, ``end =
        (ev, t, sigma)`` the later one with its step ``sigma`` along ``start``'s tangent. Returns
        ``(ev, t, sigma, mu_fold, converged)``, the point nearest the fold and the vertex
        estimate of the fold's ``mu`` (module docstring).
        """
        ev_a, t_a, _ = start
        ev_b, t_b, sigma_b = end

        def slope(t):  # d mu / d sigma along the branch, sigma the projection on t_a
            return t[1] / self.dot(t_a[0], t_a[1], t[0], t[1])

        lo = [0.0, slope(t_a), ev_a, t_a]
        hi = [sigma_b, slope(t_b), ev_b, t_b]
        side = 0
        best = min((lo, hi), key=lambda e: abs(e[1]))
        for _ in range(maxiter):
            curvature = (hi[1] - lo[1]) / (hi[0] - lo[0])
            sigma = hi[0] - hi[1] / curvature
            ev, _ = self.correct(ev_a.x + sigma * t_a[0], ev_a.mu + sigma * t_a[1], t_a)
            if ev is None:
                break
            t = self.tangent(ev, t_a)
            if t is None:
                break
            entry = [sigma, slope(t), ev, t]
            if abs(entry[1]) < abs(best[1]):
                best = entry
            error = entry[1] ** 2 / (2.0 * abs(curvature))
            if error < tol_mu:
                mu_fold = ev.mu - entry[1] ** 2 / (2.0 * curvature)
                return ev, t, sigma, mu_fold, True
            if (entry[1] > 0) == (hi[1] > 0):
                hi = entry
                if side == 1:
                    lo[1] *= 0.5  # Illinois: the retained end would stall regula falsi
                side = 1
            else:
                lo = entry
                if side == -1:
                    hi[1] *= 0.5
                side = -1
        curvature = (hi[1] - lo[1]) / (hi[0] - lo[0])
        return best[2], best[3], best[0], best[2].mu - best[1] ** 2 / (2 * curvature), False


def _fold_mode(disc: Discretization, t_x: np.ndarray) -> tuple[float, float]:
    """Radius and participation of the null vector's growth part (see :class:`Branch`)."""
    w = t_x[LR::SLOTS] ** 2 + t_x[LT::SLOTS] ** 2
    w = w / max(float(np.sum(w)), np.finfo(float).tiny)
    return float(np.sum(w * disc.grid.centroids)), float(1.0 / (disc.n * np.sum(w * w)))


def continue_branch(disc: Discretization, x0, mu0: float, mu_stop: float, *, ds: float = 0.05,
                    ds_min: float = 1e-7, ds_max: float = 0.5, max_points: int = 400,
                    tol: float = 1e-10, tol_mu: float = 1e-9, corrector_maxiter: int = 8,
                    max_step: float = 0.5, stop_at_fold: bool = True, steps_after_fold: int = 0,
                    freeze_resorbed: bool = False, resorbed_size: float = 1e-6,
                    stability: bool = True, raise_on_failure: bool = False) -> Branch:
    """Pseudo-arclength continuation of steady states in ``mu*`` (S3)-(S5) from ``(x0, mu0)``.

    Parameters
    ----------
    disc : the discretisation (its ``params.mu`` is not used).
    x0 : a steady state at ``mu0`` or a guess of one (refined by Newton's method first).
    mu0, mu_stop : start and the end of the ``mu`` interval to follow (the direction of the first
        step points from ``mu0`` to ``mu_stop``); the run stops when the branch leaves the
        interval between them.
    ds, ds_min, ds_max : first, smallest and largest arclength step (weighted norm).
    max_points : largest number of branch points.
    tol : corrector tolerance on ``max |Phi| / scale``.
    tol_mu : accuracy of the fold's ``mu``.
    corrector_maxiter : Newton iterations per corrector before the step is halved.
    max_step : a corrector step larger than this (max-norm, log units) rejects the step.
    stop_at_fold : stop after the first fold, plus ``steps_after_fold`` further steps (on the
        other branch).
    freeze_resorbed, resorbed_size : treatment of resorbed cells (:func:`solve_steady`).
    stability : compute the eigenvalues of (S2) at every point.
    raise_on_failure : raise :class:`SolverError` if the start fails or the step becomes too
        small.

    Returns
    -------
    Branch
    """
    clock = time.perf_counter()
    x0 = check_state(disc, x0)
    mu0, mu_stop = check_real("mu0", mu0), check_real("mu_stop", mu_stop)
    if mu_stop == mu0:
        raise ParameterError("`mu_stop` must differ from `mu0`")
    for name, value in (("ds", ds), ("ds_min", ds_min), ("ds_max", ds_max), ("tol", tol),
                        ("tol_mu", tol_mu), ("max_step", max_step)):
        check_real(name, value, lower=0.0, lower_open=True)
    max_points = check_int("max_points", max_points, lower=2)
    system, x, resorbed = frozen_system(disc, x0, freeze_resorbed, resorbed_size)
    cont = _Continuation(system, tol, corrector_maxiter, max_step, stability)
    ev, iterations, status, message, pivot = newton_solve(system, x, mu0, tol, 1e-12, 60, 1.0)
    cont.newton_iterations += iterations
    status, message = diagnose(system, status, message, pivot, resorbed, freeze_resorbed)
    points: list[BranchPoint] = []
    record = {"fold_found": False, "mu_fold": None, "fold_index": None,
              "fold_mode_radius": None, "fold_participation": None, "rejected": 0, "note": ""}

    def finish(status_, message_):
        if raise_on_failure and status_ in ("start_failed", "singular", "step_too_small",
                                            "frozen_regrows"):
            raise SolverError(f"continuation: {message_}")
        return Branch(points=tuple(points), fold_found=record["fold_found"],
                      mu_fold=record["mu_fold"], fold_index=record["fold_index"],
                      fold_mode_radius=record["fold_mode_radius"],
                      fold_participation=record["fold_participation"], status=status_,
                      message=message_ + record["note"], newton_iterations=cont.newton_iterations,
                      factorizations=system.factorizations, solves=system.solves,
                      rejected_steps=record["rejected"], seconds=time.perf_counter() - clock,
                      frozen=system.frozen.copy())

    if status != "converged":
        return finish("singular" if status == "singular" else "start_failed",
                      f"the starting steady state was not found: {message}")
    direction = 1.0 if mu_stop > mu0 else -1.0
    t = cont.tangent(ev, None, direction)
    if t is None:
        return finish("singular", "the Jacobian is exactly singular at the start")
    lo_mu, hi_mu = min(mu0, mu_stop), max(mu0, mu_stop)
    s, after = 0.0, None
    points.append(cont.point(ev, s, t[1], iterations))
    while len(points) < max_points:
        new, iterations = cont.correct(ev.x + ds * t[0], ev.mu + ds * t[1], t)
        t_new = None if new is None else cont.tangent(new, t)
        if t_new is None:
            record["rejected"] += 1
            ds *= 0.5
            if ds < ds_min:
                return finish("step_too_small", f"the arclength step fell below ds_min = "
                              f"{ds_min:g} at mu = {ev.mu:.8g} (the corrector does not converge: "
                              "the branch may end, or the Jacobian be singular there)")
            continue
        if np.any(system.frozen) and np.max(system.raw_rates(new)[system.frozen]) >= 0:
            points.append(cont.point(new, s + ds, t_new[1], iterations))
            return finish("frozen_regrows", f"at mu = {new.mu:.8g} a frozen (resorbed) cell "
                          "has a positive raw growth rate: it would regrow, so the frozen branch "
                          "ends there")
        if not record["fold_found"] and t[1] * t_new[1] < 0:
            fold = cont.locate_fold((ev, t, s), (new, t_new, ds), tol_mu)
            ev_f, t_f, sigma_f, mu_fold, located = fold
            points.append(cont.point(ev_f, s + sigma_f, t_f[1], 0))
            radius, participation = _fold_mode(disc, new.x - ev.x)  # the bracket's secant
            record.update(fold_found=located, mu_fold=mu_fold, fold_index=len(points) - 1,
                          fold_mode_radius=radius, fold_participation=participation)
            if not located:
                record["note"] = (f"; the fold was bracketed but not located to tol_mu = "
                                  f"{tol_mu:g}")
            after = steps_after_fold if stop_at_fold else None
        s += ds
        ev, t = new, t_new
        points.append(cont.point(ev, s, t[1], iterations))
        if after is not None:
            if after == 0:
                return finish("fold", f"fold at mu = {record['mu_fold']:.10g} (mode radius "
                              f"{record['fold_mode_radius']:.3g}, participation "
                              f"{record['fold_participation']:.3g})")
            after -= 1
        if not lo_mu <= ev.mu <= hi_mu:
            return finish("mu_stop", f"the branch left [{lo_mu:g}, {hi_mu:g}] at mu = "
                          f"{ev.mu:.8g}")
        if iterations <= 2:
            ds = min(1.5 * ds, ds_max)
        elif iterations >= 5:
            ds *= 0.7
    return finish("max_points", f"max_points = {max_points} reached at mu = {ev.mu:.8g}")

