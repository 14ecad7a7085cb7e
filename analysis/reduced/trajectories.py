"""Trajectories of the reduced scalar models from several initial sizes.

The state is ``u = log g``, so that neither collapse (``u -> -inf``) nor unbounded growth
(``u -> +inf``) overflows: ``du/dt = n f(u)`` with ``f`` bounded between ``mu + c_hat - chi/2``
and ``mu + c_hat + 5 chi/54``. Every run ends in one of

* ``"collapse"``: ``g`` fell below ``g_min`` (terminal event);
* ``"unbounded"``: ``g`` rose above ``g_max`` (terminal event);
* ``"size_control"``: ``|d log g/dt| < steady_tol`` at a stable fixed point (terminal event);
* ``"undecided"``: the end time came first, or the run rests on the unstable fixed point;
  ``reason`` says which.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.reduced.model import ReducedModel, log_slope, rate
from symbolic.errors import (
    ATOL_MIN,
    MAGNITUDE_MAX,
    ParameterError,
    SolverError,
    check_instance,
    check_real,
    short_repr,
)

__all__ = ["Trajectory", "Trajectories", "trajectories"]


@dataclass(frozen=True)
class Trajectory:
    """One run: times ``t``, sizes ``g``, the outcome and why it ended."""

    g0: float
    t: np.ndarray
    g: np.ndarray
    outcome: str
    reason: str

    @property
    def t_final(self) -> float:
        return float(self.t[-1])

    @property
    def g_final(self) -> float:
        return float(self.g[-1])


@dataclass(frozen=True)
class Trajectories:
    """Runs of one reduced model at one ``(chi, mu)`` from several initial sizes."""

    model: ReducedModel
    chi: float
    mu: float
    runs: tuple[Trajectory, ...]

    def plot(self, ax=None, *, log=True):
        """Draw ``|G|`` against time for every run; returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(4, 3))
        for run in self.runs:
            ax.plot(run.t, run.g, lw=1)
        if log:
            ax.set_yscale("log")
        ax.set_xlabel(r"$\hat t$")
        ax.set_ylabel(r"$|\mathbb{G}|$")
        return ax


def _one(model, chi, mu, g0, t_end, g_min, g_max, steady_tol, rtol, atol) -> Trajectory:
    from scipy.integrate import solve_ivp  # deferred: scipy.integrate is slow to import

    n = model.directions
    shifted = mu + model.c_hat
    u0 = math.log(g0)

    def rhs(t, u):
        return n * rate(u, chi, shifted)

    def jac(t, u):
        return np.atleast_2d(n * log_slope(u, chi))

    def low(t, u):
        return u[0] - math.log(g_min)

    def high(t, u):
        return u[0] - math.log(g_max)

    def steady(t, u):
        return abs(float(rhs(t, u[0]))) - steady_tol

    for event in (low, high, steady):
        event.terminal = True
    low.direction, high.direction, steady.direction = -1, 1, -1

    if abs(float(rhs(0.0, u0))) < steady_tol:
        t, u = np.array([0.0]), np.array([u0])
        status_event = 2
    else:
        sol = solve_ivp(rhs, (0.0, t_end), [u0], method="LSODA", jac=jac, rtol=rtol, atol=atol,
                        events=(low, high, steady))
        if sol.status < 0:
            raise SolverError(f"trajectory from g0 = {g0:g} failed: {sol.message}")
        t, u = sol.t, sol.y[0]
        hit = [k for k, times in enumerate(sol.t_events) if len(times)]
        status_event = hit[0] if hit else None
    if status_event == 0:
        outcome, reason = "collapse", f"|G| fell below g_min = {g_min:g}"
    elif status_event == 1:
        outcome, reason = "unbounded", f"|G| rose above g_max = {g_max:g}"
    elif status_event == 2:
        if log_slope(u[-1], chi) < 0:
            outcome, reason = "size_control", f"|d log|G|/dt| < {steady_tol:g} at a stable point"
        else:
            outcome, reason = "undecided", "at rest on an unstable fixed point"
    else:
        outcome, reason = "undecided", f"end time t_end = {t_end:g} reached"
    return Trajectory(g0, t, np.exp(u), outcome, reason)


def trajectories(model: ReducedModel, chi: float, mu: float, g0=(0.2, 0.5, 1.0, 2.0, 5.0), *,
                 t_end: float = 1e4, g_min: float = 1e-12, g_max: float = 1e12,
                 steady_tol: float = 1e-10, rtol: float = 1e-10, atol: float = 1e-12
                 ) -> Trajectories:
    """Integrate ``d log g/dt = n (mu + chi h(g) + c_hat)`` from each initial size in ``g0``.

    Parameters
    ----------
    model : the reduced model.
    chi, mu : growth penalty (``>= 0``) and chemical potential.
    g0 : initial sizes ``|G|(0) > 0``.
    t_end : end time (in the time of the tensor law, see :mod:`analysis.reduced.model`).
    g_min, g_max : collapse and unbounded-growth thresholds on ``|G|``.
    steady_tol : a run is steady when ``|d log g/dt|`` falls below this.
    rtol, atol : integrator tolerances (LSODA, analytic Jacobian).

    Returns
    -------
    Trajectories
    """
    check_instance("model", model, ReducedModel)
    chi = check_real("chi", chi, lower=0.0, upper=MAGNITUDE_MAX)
    mu = check_real("mu", mu, lower=-MAGNITUDE_MAX, upper=MAGNITUDE_MAX)
    t_end = check_real("t_end", t_end, lower=0.0, lower_open=True)
    g_min = check_real("g_min", g_min, lower=0.0, lower_open=True)
    g_max = check_real("g_max", g_max, lower=0.0, lower_open=True)
    if g_max <= g_min:
        raise ParameterError(f"`g_min` must be below `g_max`, got g_min = {g_min:g}, "
                             f"g_max = {g_max:g}")
    steady_tol = check_real("steady_tol", steady_tol, lower=0.0, lower_open=True)
    rtol = check_real("rtol", rtol, lower=1e-13, upper=0.1)
    atol = check_real("atol", atol, lower=ATOL_MIN, upper=1.0)
    try:
        starts = (None if isinstance(g0, (str, bytes))
                  else np.atleast_1d(np.asarray(g0, dtype=float)))
    except (TypeError, ValueError, OverflowError):
        starts = None
    if (starts is None or starts.ndim != 1 or starts.size == 0
            or not np.all(np.isfinite(starts)) or np.any(starts <= 0)):
        raise ParameterError(f"`g0` must be a number or a 1-D sequence of finite numbers > 0, "
                             f"got {short_repr(g0)}")
    runs = tuple(_one(model, chi, mu, float(g), t_end, g_min, g_max, steady_tol, rtol, atol)
                 for g in starts)
    return Trajectories(model, chi, mu, runs)
