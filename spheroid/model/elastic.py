"""Elastic equilibrium of the spheroid for given growth fields (the "spatial problem").

Newton's method on the banded system of :mod:`spheroid.model.discretization` (the stress
balance ``eq:full-sphere-stress-balance``):
an analytic banded Jacobian (``O(N)`` per iteration), steps limited to ``max_step`` in the
logarithmic unknowns with an Armijo line search, a relative residual test (``residual_tol``,
``step_tol``), warm and cold starts with their fallbacks, and past a fold of the branch a
relaxation of the nodes to the state the body snaps to. A tension past the fold of the
homogeneous sphere's load curve raises :class:`TensionLimitPassed`.

The strategy in full, and why every growth state has an equilibrium though a branch can fold:
docs/numerics.md, "Elastic equilibrium: the Newton strategy, folds
(`spheroid/model/elastic.py`)"; the folds met on the stability map: docs/stability_map.md,
"Folds of the elastic equilibrium".

Failure is never silent: :class:`~symbolic.errors.SolverError` says what happened and what to try.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from symbolic.errors import SolverError

from .discretization import Discretization, Linearization
from .limits import homogeneous_det_a, sphere_fold_stretch

__all__ = ["Equilibrium", "EquilibriumSolver", "TensionLimitPassed"]


class TensionLimitPassed(SolverError):
    """The branch of equilibria folded under tension and the body snapped off the physical
    branch: a cell is stretched beyond the fold of the homogeneous sphere's load curve
    (:func:`spheroid.model.limits.sphere_fold_stretch`), where a tension beyond the limit load has
    no equilibrium on the physical branch. ``state`` is the :class:`Equilibrium` it snapped to."""

    def __init__(self, message: str, state: Equilibrium | None = None):
        super().__init__(message)
        self.state = state


@dataclass
class Equilibrium:
    """A converged elastic state: unknowns ``z``, cell data ``lin`` and Newton iterations used."""

    z: np.ndarray
    lin: Linearization
    iterations: int


class EquilibriumSolver:
    """Solves the elastic equilibrium of one :class:`Discretization` for any growth state.

    Parameters
    ----------
    disc : the discretisation (grid, parameters, load).
    step_tol : convergence threshold on the max-norm of a full Newton step (log units).
    residual_tol : acceptance threshold on the residual after convergence, relative to the size
        of the terms of each equation (:meth:`Discretization.residual_and_scale`).
    maxiter : Newton iterations per solve.
    max_step : largest change of any logarithmic unknown in one iteration.
    kernels : compiled kernels (:class:`spheroid.kernels.aot.Kernels`) whose banded LU solves the
        Newton systems; None (the default): ``scipy.linalg.solve_banded``.
    """

    def __init__(self, disc: Discretization, *, step_tol: float = 1e-10,
                 residual_tol: float = 1e-11, maxiter: int = 100, max_step: float = 1.0,
                 kernels=None):
        self.disc = disc
        self.kernels = kernels
        self.step_tol = step_tol
        self.residual_tol = residual_tol
        self.maxiter = maxiter
        self.max_step = max_step
        self.total_iterations = 0
        self.solves = 0
        self._fold_log_det = None  # log|A| at the fold of the sphere's load curve

    # ------------------------------------------------------------------ internals
    def _solve_banded(self, ab: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """``A^{-1} rhs`` for the band matrix ``ab`` (overwritten)."""
        lower, upper = self.disc.LOWER, self.disc.UPPER
        if self.kernels is None:
            from scipy.linalg import solve_banded

            try:
                return solve_banded((lower, upper), ab, rhs, overwrite_ab=True,
                                    check_finite=False)
            except (np.linalg.LinAlgError, ValueError) as exc:
                raise SolverError(f"elastic solve: singular Jacobian ({exc})") from None
        lu = np.zeros((2 * lower + upper + 1, ab.shape[1]))
        lu[lower:] = ab
        piv = np.zeros(ab.shape[1], dtype=np.int64)
        info = self.kernels.band_factor(lu, piv, lower, upper)
        if info != 0:
            raise SolverError(f"elastic solve: singular Jacobian (zero pivot {info} in the "
                              "banded LU)")
        out = np.array(rhs, dtype=float)
        self.kernels.band_solve(lu, piv, lower, upper, out)
        return out

    def _evaluate(self, y, z, drag=None):
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            lin = self.disc.linearize(y, z)
            res, scale = self.disc.residual_and_scale(lin)
        if drag is not None:  # the pseudo-time term of _relax on the force rows
            weight, anchor = drag
            res = res.copy()
            res[0::2] += weight * (z[1::2] - anchor)
        if not (np.all(np.isfinite(res)) and np.all(np.isfinite(scale))):
            return None, None, None
        return lin, res, scale

    def _newton(self, y: np.ndarray, z: np.ndarray, drag=None, maxiter: int | None = None,
                backtracks: int = 40) -> Equilibrium:
        maxiter = self.maxiter if maxiter is None else maxiter
        lin, res, scale = self._evaluate(y, z, drag)
        if lin is None:
            raise SolverError("elastic solve: the starting state has a non-finite residual")
        for iteration in range(maxiter + 1):
            relative = np.abs(res / scale)
            if float(np.max(relative)) <= self.residual_tol:
                return Equilibrium(z, lin, iteration)
            if iteration == maxiter:
                break
            # the merit uses the term sizes of the current iterate for current and trial states
            merit = float(np.dot(relative, relative))
            with np.errstate(over="ignore", invalid="ignore"):
                ab = self.disc.jacobian_banded(lin)
            if drag is not None:  # d(force_j)/d(rho_j): band row UPPER - 1
                ab[self.disc.UPPER - 1, 1::2] += drag[0]
            if not np.all(np.isfinite(ab)):
                raise SolverError("elastic solve: the Jacobian overflowed (a cell is stretched or "
                                  "crushed beyond floating-point range)")
            step = -self._solve_banded(ab, res)
            if not np.all(np.isfinite(step)):
                raise SolverError("elastic solve: the Newton step is not finite "
                                  "(the Jacobian is numerically singular)")
            biggest = float(np.max(np.abs(step)))
            if biggest <= self.step_tol:
                # the residual is at its round-off floor: accept this last step
                lin_t, res_t, scale_t = self._evaluate(y, z + step, drag)
                if lin_t is not None and np.max(np.abs(res_t / scale_t)) <= 1e3 * self.residual_tol:
                    return Equilibrium(z + step, lin_t, iteration + 1)
                raise SolverError(
                    f"elastic solve: Newton steps vanished but the relative residual is "
                    f"{np.max(relative):.3g}; the equilibrium may not exist for this growth state")
            if biggest > self.max_step:
                step *= self.max_step / biggest
            # Armijo backtracking on the scaled residual
            lam = 1.0
            for _ in range(backtracks):
                trial = z + lam * step
                lin_t, res_t, scale_t = self._evaluate(y, trial, drag)
                if lin_t is not None:
                    scaled = res_t / scale
                    merit_t = float(np.dot(scaled, scaled))
                    if merit_t <= (1.0 - 1e-4 * lam) * merit:
                        break
                lam *= 0.5
            else:
                raise SolverError("elastic solve: the line search failed to reduce the residual "
                                  f"(relative residual {np.max(relative):.3g}); the growth state "
                                  "may have no elastic equilibrium")
            z, lin, res, scale = trial, lin_t, res_t, scale_t
        raise SolverError(f"elastic solve: no convergence in {maxiter} Newton iterations "
                          f"(relative residual {np.max(np.abs(res / scale)):.3g}); try a smaller "
                          "time step or a finer grid")

    # ------------------------------------------------------------------ public
    def solve(self, y: np.ndarray, z0: np.ndarray | None = None,
              y_ref: np.ndarray | None = None, guess: np.ndarray | None = None) -> Equilibrium:
        """Elastic equilibrium for the growth state ``y``.

        Parameters
        ----------
        y : growth state.
        guess : a first Newton start that is not the equilibrium of any known state (an
            interpolation between two equilibria, say); if Newton fails from it, the solve goes
            on from ``z0`` as if it had not been given.
        z0 : warm start, the equilibrium of the growth state ``y_ref``.
        y_ref : growth state of ``z0``; if the warm start fails, the solver follows the straight
            path from ``y_ref`` to ``y`` in up to ``2^max_halvings`` sub-steps (the equilibrium
            depends continuously on the growth state along a branch), and if that fails too (the
            branch folds on the way), relaxes the elastic state from ``z0`` (:meth:`_relax`).

        Raises
        ------
        SolverError
            if Newton's method fails from the warm start, along the growth path and in the
            relaxation, or from a cold start and along a continuation in the load.
        """
        self.solves += 1
        if guess is not None:
            try:
                eq = self._newton(y, guess)
                self.total_iterations += eq.iterations
                return eq
            except SolverError:
                pass  # documented: the warm start below decides
        if z0 is not None:
            try:
                eq = self._newton(y, z0)
                self.total_iterations += eq.iterations
                return eq
            except SolverError as warm_failure:
                if y_ref is not None:
                    try:
                        eq = self._growth_path(y_ref, y, z0, warm_failure)
                    except SolverError as path_failure:
                        eq = self._relax(y, z0, path_failure)
                    self.total_iterations += eq.iterations
                    return eq
        try:
            eq = self._newton(y, self._cold_guess(y))
            self.total_iterations += eq.iterations
            return eq
        except SolverError as cold_failure:
            eq = self._from_uniform(y, cold_failure)
            self.total_iterations += eq.iterations
            return eq

    def _relax(self, y: np.ndarray, z_start: np.ndarray, cause: SolverError,
                max_steps: int = 2000) -> Equilibrium:
        """Pseudo-transient relaxation of the nodes from ``z_start`` to an equilibrium of ``y``.

        Each pseudo-time step solves the force balances with a drag on the node radii,
        ``E_j(z) + (S_j / tau) (rho_j - rho_j^old) = 0`` (``S_j`` the size of the terms of
        balance ``j``, :meth:`Discretization.residual_and_scale`), by Newton's method from the
        previous step; ``tau`` grows after a success and shrinks after a failure. Since
        ``E_j = dPi/dr_j`` (the discrete energy of :mod:`spheroid.model.discretization`), this
        is the implicit Euler scheme of an overdamped gradient flow of the elastic energy: it descends
        to a local minimum, so past a fold of the branch it was following it finds the state
        the body snaps to.
        """
        z, iterations, tau = np.array(z_start, dtype=float), 0, None
        for _ in range(max_steps):
            lin, res, scale = self._evaluate(y, z)
            if lin is None:
                break
            relative = float(np.max(np.abs(res / scale)))
            if relative <= self.residual_tol:
                return self._on_physical_branch(Equilibrium(z, lin, iterations), z_start)
            if tau is None:  # the first step moves the nodes by about a tenth in log r
                tau = 0.1 / relative
            if tau >= 1e6:  # the drag hardly matters any more: plain Newton finishes
                try:
                    eq = self._newton(y, z)
                except SolverError:
                    tau = 1e2
                else:
                    return self._on_physical_branch(
                        Equilibrium(eq.z, eq.lin, iterations + eq.iterations), z_start)
            try:
                eq = self._newton(y, z, (scale[0::2] / tau, z[1::2].copy()), maxiter=8,
                                  backtracks=4)
            except SolverError:
                tau *= 0.25
                if tau < 1e-12:
                    break
                continue
            z, iterations = eq.z, iterations + eq.iterations
            tau *= 2.0
        raise SolverError(f"{cause}; relaxing the elastic state from the last equilibrium "
                          f"(a gradient flow of the elastic energy) found no equilibrium either")

    def _on_physical_branch(self, eq: Equilibrium, z_start: np.ndarray) -> Equilibrium:
        """``eq``, unless the body snapped to it in tension past the fold of the homogeneous
        sphere's load curve (then :class:`TensionLimitPassed`)."""
        if self.disc.load <= 0:
            return eq
        if self._fold_log_det is None:
            self._fold_log_det = 3.0 * math.log(sphere_fold_stretch(self.disc.params.kappa))
        worst = int(np.argmax(eq.lin.q))
        if eq.lin.q[worst] <= self._fold_log_det:
            return eq
        raise TensionLimitPassed(
            f"under the tension p_ext = {self.disc.load:g} the equilibrium folded and the body "
            f"snapped off its physical branch: cell {worst + 1} has |A| = "
            f"{math.exp(eq.lin.q[worst]):.4g}, beyond the fold |A| = "
            f"{math.exp(self._fold_log_det):.4g} of the homogeneous sphere (kappa = "
            f"{self.disc.params.kappa:g}), and the volume jumps by a factor "
            f"{math.exp(3.0 * (eq.z[-1] - z_start[-1])):.3g}", eq)

    def _from_uniform(self, y: np.ndarray, cause: SolverError) -> Equilibrium:
        """Cold start for a strongly non-uniform growth state (a resorbed core, say): solve the
        uniform isotropic state with the same mean ``log|G|`` (its equilibrium is homogeneous and
        found by continuation in the load), then follow the growth path to ``y``."""
        n = self.disc.n
        mean = float(np.sum((y[:n] + 2.0 * y[n:]) * self.disc.grid.volumes) * 3.0) / 3.0
        uniform = np.full(2 * n, mean)
        start = self._continuation(uniform, cause)
        return self._growth_path(uniform, y, start.z, cause)

    def _growth_path(self, y_ref, y, z_ref, cause: SolverError, max_halvings: int = 12):
        """Follow ``y_ref -> y`` in sub-steps, halving a sub-step whenever Newton fails."""
        done, step, z, iterations = 0.0, 0.5, z_ref, 0
        halvings = 1
        while done < 1.0:
            step = min(step, 1.0 - done)
            target = y_ref + (done + step) * (y - y_ref)
            try:
                eq = self._newton(target, z, maxiter=25, backtracks=12)
            except SolverError:
                halvings += 1
                if halvings > max_halvings:
                    raise SolverError(f"{cause}; following the growth path from the last "
                                      f"equilibrium also failed after {done:.3g} of the way"
                                      ) from None
                step *= 0.5
                continue
            z, done, iterations = eq.z, done + step, iterations + eq.iterations
            step *= 2.0  # grow the sub-step again after a success
        return Equilibrium(eq.z, eq.lin, iterations)

    def _cold_guess(self, y: np.ndarray) -> np.ndarray:
        """The uniform state with the homogeneous sphere's ``|A|`` under the current load."""
        key = (self.disc.params.kappa, self.disc.load)
        if getattr(self, "_det_a_key", None) != key:
            self._det_a_key, self._det_a = key, homogeneous_det_a(*key)
        return self.disc.uniform_guess(y, self._det_a)

    def _continuation(self, y: np.ndarray, cause: SolverError,
                      max_halvings: int = 20) -> Equilibrium:
        """Ramp the load from 0 to its value, warm-starting each stage from the last one (or
        from the homogeneous state under the stage's load, if that does better); a stage that
        fails is halved, a stage that succeeds doubles the next."""
        target = self.disc.load
        saved, done, step, halvings, iterations = target, 0.0, 0.125, 0, 0
        try:
            self.disc.load = 0.0
            eq = self._newton(y, self.disc.uniform_guess(y))
            while done < 1.0:
                step = min(step, 1.0 - done)
                self.disc.load = (done + step) * target
                try:
                    try:
                        trial = self._newton(y, eq.z)
                    except SolverError:
                        trial = self._newton(y, self._cold_guess(y))
                except SolverError:
                    halvings += 1
                    if halvings > max_halvings:
                        raise
                    step *= 0.5
                    continue
                eq, done, iterations = trial, done + step, iterations + trial.iterations
                step *= 2.0
        except SolverError as exc:
            raise SolverError(f"{cause}; continuation in the load also failed: {exc}") from None
        finally:
            self.disc.load = saved
        return Equilibrium(eq.z, eq.lin, iterations)
