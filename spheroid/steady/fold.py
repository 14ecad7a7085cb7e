"""A fold of the steady states in ``mu*`` solved directly: the minimally augmented system.

A fold (limit point) of the branch ``Phi(x; mu) = 0`` (S1) is a zero of

.. math:: \\Phi(x, \\mu) = 0, \\qquad g(x, \\mu) = 0, \\qquad
          \\begin{pmatrix} J & b \\\\ c^T & 0 \\end{pmatrix}
          \\begin{pmatrix} v \\\\ g \\end{pmatrix} = \\begin{pmatrix} 0 \\\\ 1 \\end{pmatrix},
          \\tag{S6}

``J = dPhi/dx``: ``g`` vanishes exactly where ``J`` is singular, ``v`` is then its null vector
(Govaerts, *Numerical methods for bifurcations of dynamical equilibria*, SIAM 2000, ch. 4).
Newton's method on (S6) needs ``g_x = -w^T J_x v`` and ``g_mu = -w^T J_mu v`` with ``w`` from
the transposed bordered system; both are differences of ``J^T w`` and of ``dPhi/dmu`` along
``v`` (one extra evaluation of (S1) and of ``J`` per iteration). Every linear solve is a block
elimination on the banded LU of ``J`` with one step of refinement, as in (S4). The bordering
vectors ``b, c`` are replaced by the latest ``w, v`` after every iteration. The fold is found
in a few iterations from a branch point near it (:func:`spheroid.steady.continuation
.continue_branch`) or from the fold at a neighbouring parameter value (the fold curves of
:mod:`analysis.phase.fold_curve`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg.lapack import dgbtrs

from symbolic.errors import SolverError, check_int, check_real

from ..model.discretization import Discretization
from ..model.layout import LR, LT, SLOTS
from .newton import check_state, newton_solve
from .system import SteadySystem

__all__ = ["FoldPoint", "find_fold", "solve_fold"]

_LOWER, _UPPER = Discretization.DAE_LOWER, Discretization.DAE_UPPER


@dataclass(frozen=True)
class FoldPoint:
    """The result of :func:`solve_fold`.

    Attributes
    ----------
    x, mu : the fold (the last iterate if not converged).
    converged : ``residual <= tol`` and the last ``mu`` step below ``tol_mu``.
    residual : ``max |Phi| / scale`` (S1) at ``(x, mu)``.
    test : the test function ``g`` of (S6) there (scaled by ``|J^{-1} b|``: 0 at a fold).
    null : the null vector ``v`` (max-norm 1).
    mode_radius, participation : where the null vector's growth part lives (as
        :class:`spheroid.steady.continuation.Branch` reports them).
    volume : ``V / V_ref`` at the fold.
    transversality : ``|w . dPhi/dmu| / (|w| |dPhi/dmu|)`` with ``w`` the left null vector:
        nonzero at a fold, zero at a branch point (where ``J`` is singular too).
    iterations, seconds : work.
    message : what happened.
    """

    x: np.ndarray = field(repr=False)
    mu: float
    converged: bool
    residual: float
    test: float
    null: np.ndarray = field(repr=False)
    mode_radius: float
    participation: float
    volume: float
    iterations: int
    seconds: float
    message: str
    transversality: float = math.nan

    @property
    def success(self) -> bool:
        return self.converged


class _Linear:
    """Banded solves with ``J`` and ``J^T`` and the bordered systems built on them."""

    def __init__(self, system: SteadySystem, ab: np.ndarray):
        self.system, self.ab = system, ab
        self.lu = system.factor(ab)

    def solve(self, rhs: np.ndarray, trans: int = 0) -> np.ndarray:
        lu, piv = self.lu
        out, info = dgbtrs(lu, _LOWER, _UPPER, rhs, piv, trans=trans)
        if info != 0:
            raise SolverError(f"fold: LAPACK dgbtrs info {info}")
        return out

    def matvec(self, v: np.ndarray, trans: bool = False) -> np.ndarray:
        return _band_matvec(self.ab, v, trans)

    def bordered(self, p, c, d, f, g, trans: int = 0):
        """Solve ``[[A, p], [c^T, d]] (u, s) = (f, g)`` with ``A = J`` or ``J^T``, by block
        elimination plus one refinement step (the residual is not at round-off near a fold)."""
        def eliminate(f_, g_):
            w = self.solve(np.column_stack((p, f_)), trans)
            w1, w2 = w[:, 0], w[:, 1]
            s_ = (g_ - c @ w2) / (d - c @ w1)
            return w2 - s_ * w1, s_

        u, s = eliminate(f, g)
        for _ in range(2):
            r_f = f - self.matvec(u, bool(trans)) - p * s
            r_g = g - c @ u - d * s
            size = np.max(np.abs(f)) + abs(g) + np.finfo(float).tiny
            if max(np.max(np.abs(r_f)), abs(r_g)) <= 1e-13 * size:
                break
            du, ds = eliminate(r_f, r_g)
            u, s = u + du, s + ds
        return u, s


def _band_matvec(ab: np.ndarray, v: np.ndarray, trans: bool) -> np.ndarray:
    """``J v`` (or ``J^T v``) from band storage ``(l, u)``."""
    size = v.size
    out = np.zeros(size)
    for row in range(ab.shape[0]):
        offset = _UPPER - row  # column - row of this diagonal
        if offset >= 0:  # entries J[i, i + offset] = ab[row, i + offset]
            if trans:
                out[offset:] += ab[row, offset:] * v[: size - offset]
            else:
                out[: size - offset] += ab[row, offset:] * v[offset:]
        else:
            k = -offset  # entries J[i + k, i] = ab[row, i]
            if trans:
                out[: size - k] += ab[row, : size - k] * v[k:]
            else:
                out[k:] += ab[row, : size - k] * v[: size - k]
    return out


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(float(np.max(np.abs(v))), np.finfo(float).tiny)


def _mode(disc: Discretization, v: np.ndarray) -> tuple[float, float]:
    w = v[LR::SLOTS] ** 2 + v[LT::SLOTS] ** 2
    w = w / max(float(np.sum(w)), np.finfo(float).tiny)
    return float(np.sum(w * disc.grid.centroids)), float(1.0 / (disc.n * np.sum(w * w)))


def solve_fold(disc: Discretization, x0, mu0: float, *, null=None, tol: float = 1e-10,
               tol_mu: float = 1e-10, maxiter: int = 25, max_step: float = 0.5,
               min_transversality: float = 1e-6,
               system: SteadySystem | None = None) -> FoldPoint:
    """The fold (S6) of the steady states (S1) near ``(x0, mu0)`` by Newton's method.

    Parameters
    ----------
    disc : the discretisation (its ``params.mu`` is not used).
    x0, mu0 : a start near the fold: a branch point next to it, or the fold at a neighbouring
        value of another parameter.
    null : a guess of the null vector (the branch's tangent there, or the neighbouring fold's
        null vector); default: the tangent ``-J^{-1} dPhi/dmu`` at the start, which turns into
        the null vector as the start approaches the fold.
    tol : bound on ``max |Phi| / scale`` (S1) at the fold.
    tol_mu : bound on the last Newton step in ``mu``.
    maxiter : Newton iterations.
    max_step : largest change of any (logarithmic) unknown per iteration; a longer Newton step
        is shortened to it.
    min_transversality : a converged singular point is a fold only above this
        transversality (``FoldPoint.transversality``); below it, a branch point, reported as not
        converged (the values measured at both: docs/boundary_search.md).
    system : the :class:`SteadySystem` of ``disc`` to evaluate with (its work counters go on).

    Returns
    -------
    FoldPoint
    """
    clock = time.perf_counter()
    x = check_state(disc, x0).copy()
    mu = check_real("mu0", mu0)
    tol = check_real("tol", tol, lower=0.0, lower_open=True)
    tol_mu = check_real("tol_mu", tol_mu, lower=0.0, lower_open=True)
    maxiter = check_int("maxiter", maxiter, lower=1)
    max_step = check_real("max_step", max_step, lower=0.0, lower_open=True)
    system = SteadySystem(disc) if system is None else system
    c = None if null is None else _unit(check_state(disc, null))
    b = None
    ev = system.evaluate(x, mu)
    message, converged, test, v = "", False, math.nan, np.zeros(x.size)
    transversality = math.nan
    step_mu = previous = math.inf
    iteration = growing = 0
    for iteration in range(maxiter + 1):
        if ev is None:
            message = "the state became non-finite"
            break
        lin = _Linear(system, system.jacobian(ev))
        if lin.lu is None:
            message = "the Jacobian is exactly singular"
            break
        p = system.dphi_dmu(ev)
        if c is None:
            c = _unit(lin.solve(-p))
        if b is None:
            b = _unit(lin.solve(c, trans=1))
        v, g = lin.bordered(b, c, 0.0, np.zeros(x.size), 1.0)
        scale = float(np.max(np.abs(v)))
        test = g * scale
        if ev.residual <= tol and abs(step_mu) <= tol_mu:
            # a fold, not a branch point: dPhi/dmu is off the range of J (w . p != 0)
            w, _ = lin.bordered(c, b, 0.0, np.zeros(x.size), 1.0, trans=1)
            transversality = abs(float(w @ p)) / max(float(np.linalg.norm(w) *
                                                          np.linalg.norm(p)),
                                                    np.finfo(float).tiny)
            converged = transversality >= min_transversality
            message = (f"fold in {iteration} Newton iterations: residual {ev.residual:.2g}, "
                       f"last mu step {abs(step_mu):.2g}, transversality "
                       f"{transversality:.2g}" if converged else
                       f"a singular point that is not a fold: dPhi/dmu lies in the range of J "
                       f"(transversality {transversality:.2g} < {min_transversality:g}), a "
                       f"branch point at mu = {mu:.10g}")
            break
        if iteration == maxiter:
            message = (f"no convergence in {maxiter} Newton iterations (residual "
                       f"{ev.residual:.3g}, last mu step {abs(step_mu):.3g})")
            break
        w, _ = lin.bordered(c, b, 0.0, np.zeros(x.size), 1.0, trans=1)
        eps = 1e-7 * (1.0 + float(np.max(np.abs(x)))) / max(scale, np.finfo(float).tiny)
        shifted = system.evaluate(x + eps * v, mu)
        if shifted is None:
            message = "the state along the null vector became non-finite"
            break
        jt_w = lin.matvec(w, trans=True)
        g_x = -(_band_matvec(system.jacobian(shifted), w, True) - jt_w) / eps
        g_mu = -float(w @ (system.dphi_dmu(shifted) - p)) / eps
        dx, dmu = lin.bordered(p, g_x, g_mu, -ev.phi, -g)
        if not (np.all(np.isfinite(dx)) and math.isfinite(dmu)):
            message = "the Newton step is not finite"
            break
        biggest = max(float(np.max(np.abs(dx))), abs(dmu))
        # Newton's method near a regular zero of (S6) shrinks its steps: two growing steps in a
        # row (above round-off) mean the start is outside the basin
        growing = growing + 1 if iteration >= 2 and previous < biggest > 1e-6 else 0
        previous = biggest
        if growing == 2:
            message = (f"the Newton steps grow (to {biggest:.3g}): the start is too far from "
                       "the fold")
            break
        if biggest > max_step:
            dx, dmu = dx * (max_step / biggest), dmu * (max_step / biggest)
        x, mu, step_mu = x + dx, mu + dmu, dmu
        c, b = _unit(v), _unit(w)
        ev = system.evaluate(x, mu)
    residual = math.inf if ev is None else ev.residual
    radius, participation = _mode(disc, v)
    volume = float(np.exp(3.0 * x[-1]))
    return FoldPoint(x=x, mu=float(mu), converged=converged, residual=residual, test=test,
                     null=_unit(v) if np.any(v) else v, mode_radius=radius,
                     participation=participation, volume=volume, iterations=iteration,
                     transversality=transversality, seconds=time.perf_counter() - clock,
                     message=message)


def find_fold(disc: Discretization, x0, mu0: float, mu_stop: float, *, ds: float = 0.5,
              ds_max: float = 4.0, max_points: int = 60, tol: float = 1e-10,
              tol_mu: float = 1e-10, switch_mu: float = 1e-3,
              approach_tol: float = 1e-6, early: float = 0.6,
              min_transversality: float = 1e-6) -> FoldPoint:
    """The first fold below (or above) ``mu0`` on the branch through a steady state near
    ``(x0, mu0)``: pseudo-arclength steps (S3)-(S4) until the tangent's ``mu`` component
    changes sign (S5), a few regula falsi steps on it to within about ``switch_mu`` of the fold,
    then :func:`solve_fold` from there, with the tangent as the null vector's guess.

    The steps are long (``ds`` growing to ``ds_max`` in the weighted norm of (S3)): the fold is
    not located by the steps, only bracketed, and their corrector stops at ``approach_tol``
    (the fold solve goes to ``tol``). ``mu_stop`` gives the direction and the end of the
    search. Once the tangent's ``|t_mu|`` falls below ``early`` the fold solve is tried from
    the last point of the branch before the next step, and kept if the fold lies ahead within that step
    and is a fold, not a branch point (``min_transversality`` of :func:`solve_fold`).
    Returns a :class:`FoldPoint` (``converged = False`` with the reason when no fold was
    bracketed).
    """
    from .continuation import _Continuation

    clock = time.perf_counter()
    x = check_state(disc, x0)
    mu0 = check_real("mu0", mu0)
    mu_stop = check_real("mu_stop", mu_stop)
    system = SteadySystem(disc)
    # the steps only bracket the fold: their corrector stops at approach_tol, (S6) goes to tol
    cont = _Continuation(system, max(tol, approach_tol), 8, 0.5, False)

    def failed(message, x_=x, mu_=mu0):
        return FoldPoint(x=x_, mu=float(mu_), converged=False, residual=math.inf,
                         test=math.nan, null=np.zeros(x.size), mode_radius=math.nan,
                         participation=math.nan, volume=float(np.exp(3.0 * x_[-1])),
                         iterations=0, seconds=time.perf_counter() - clock, message=message)

    ev, _, status, message, _ = newton_solve(system, x, mu0, max(tol, approach_tol), 1e-12, 60,
                                             1.0)
    if status != "converged":
        return failed(f"the start is not a steady state: {message}")
    direction = 1.0 if mu_stop > mu0 else -1.0
    t = cont.tangent(ev, None, direction)
    if t is None:
        return failed("the Jacobian is exactly singular at the start")
    lo, hi = min(mu0, mu_stop), max(mu0, mu_stop)
    steps = 0
    while steps < max_points:
        new, _ = cont.correct(ev.x + ds * t[0], ev.mu + ds * t[1], t)
        t_new = None if new is None else cont.tangent(new, t)
        if t_new is None:
            ds *= 0.5
            if ds < 1e-7:
                return failed(f"the arclength step fell below 1e-7 at mu = {ev.mu:.8g}",
                              ev.x, ev.mu)
            continue
        steps += 1
        if t[1] * t_new[1] < 0:
            # bracketed: a regula falsi step or two on t_mu to about switch_mu of the fold (S5),
            # then Newton on (S6) with the tangent there as the null vector's guess
            near, t_near, _, _, _ = cont.locate_fold((ev, t, 0.0), (new, t_new, ds),
                                                     switch_mu, maxiter=4)
            fold = solve_fold(disc, near.x, near.mu, null=t_near[0], tol=tol,
                              tol_mu=tol_mu, min_transversality=min_transversality,
                              system=system)
            if not lo <= fold.mu <= hi or not min(ev.mu, new.mu) - ds <= fold.mu:
                return failed(f"the fold Newton left the bracket (mu = {fold.mu:.8g}): "
                              f"{fold.message}", near.x, near.mu)
            return replace(fold, seconds=time.perf_counter() - clock,
                           message=f"{fold.message} after {steps} branch steps")
        ev, t = new, t_new
        if not lo <= ev.mu <= hi:
            return failed(f"no fold in [{lo:g}, {hi:g}]: the branch left it at "
                          f"mu = {ev.mu:.8g}", ev.x, ev.mu)
        if abs(t[1]) < early:
            # the branch bends towards the fold: try (S6) from here before stepping on; the
            # fold must lie ahead, within the next step (else it is another fold)
            fold = solve_fold(disc, ev.x, ev.mu, null=t[0], tol=tol, tol_mu=tol_mu,
                              maxiter=10, min_transversality=min_transversality,
                              system=system)
            if fold.converged and 0.0 <= direction * (fold.mu - ev.mu) <= 2.0 * ds:
                return replace(fold, seconds=time.perf_counter() - clock,
                               message=f"{fold.message} after {steps} branch steps")
        ds = min(1.5 * ds, ds_max)
    return failed(f"no fold within {max_points} branch steps (at mu = {ev.mu:.8g})", ev.x,
                  ev.mu)
