"""The states of a run at requested times ``t_eval``, between the integrator's accepted steps.

:class:`OutputTimes` interpolates the growth and the elastic state by cubic Hermite
polynomials over each step (no solve per requested time); :func:`check_t_eval` refuses a
``t_eval`` that is not increasing times in ``[0, t_end]`` or exceeds the caps
:data:`T_EVAL_MAX` and :data:`STORED_VALUES_MAX`.
"""

from __future__ import annotations

import numpy as np

from symbolic.errors import ParameterError, short_repr

__all__ = ["OutputTimes", "check_t_eval", "T_EVAL_MAX", "STORED_VALUES_MAX"]


class OutputTimes:
    """The states at requested times ``t_eval``, between the integrator's accepted steps.

    Over a step from ``(t0, y0, z0)`` to ``(t1, y1, z1)`` the growth state and the elastic
    state are the cubic Hermite interpolants of the two states and their time derivatives
    (fourth order in the step): ``dy/dt = F(y)`` and, by the implicit-function theorem on the
    elastic equations ``E(y, z) = 0``, ``dz/dt = -E_z^{-1} E_y F``. The derivatives cost two
    elastic solves and two banded solves per step that holds requested times, once; each
    requested time then costs a few vector operations (no solve), so ``E(y, z)`` vanishes
    there to the interpolation error, as the growth state is exact to it. A time that is a
    step's end is that step's state. The rates run on a system of their own: the integration
    is the same with or without ``t_eval``.
    """

    def __init__(self, system, t_eval: np.ndarray, t0: float, y0, z0):
        # ``system``: a spheroid.solver.GrowthSystem of the run's discretisation with an
        # elastic solver of its own (the run's integration must not see these solves)
        self.system = system
        self.times = t_eval
        self.next = 0
        self.t, self.y, self.z = [], [], []
        self.prev = (t0, y0, z0, None)
        self._take_exact(t0, y0, z0)

    def _take_exact(self, t, y, z) -> None:
        while self.next < len(self.times) and self.times[self.next] == t:
            self._record(t, y, z)

    def _record(self, t, y, z) -> None:
        self.t.append(float(self.times[self.next]))
        self.y.append(np.array(y))
        self.z.append(np.array(z))
        self.next += 1

    def _derivatives(self, y, z) -> tuple[np.ndarray, np.ndarray]:
        """``(dy/dt, dz/dt)`` at the equilibrium ``(y, z)``."""
        system = self.system
        system.warm_start(y, z)
        eq = system.equilibrium(y)
        rates = system.disc.rates(eq.lin)
        rows, cols, values = system.disc.residual_growth_entries(eq.lin)  # E_y, O(n)
        e_y_rates = np.bincount(rows, weights=values * rates[cols], minlength=rates.size)
        z_rates = -system.solver._solve_banded(system.disc.jacobian_banded(eq.lin), e_y_rates)
        return rates, z_rates

    def after_step(self, t1: float, y1: np.ndarray, z1: np.ndarray) -> None:
        t0, y0, z0, d0 = self.prev
        d1 = None
        stop = int(np.searchsorted(self.times, t1, side="left"))  # requested times < t1
        if stop > self.next:
            d0 = self._derivatives(y0, z0) if d0 is None else d0
            d1 = self._derivatives(y1, z1)
            h = t1 - t0
            s = ((self.times[self.next:stop] - t0) / h)[:, None]
            s2, s3 = s * s, s * s * s
            h00, h10, h01, h11 = 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, 3 * s2 - 2 * s3, s3 - s2
            for start, end, rate0, rate1, out in ((y0, y1, d0[0], d1[0], self.y),
                                                  (z0, z1, d0[1], d1[1], self.z)):
                block = h00 * start + h10 * h * rate0 + h01 * end + h11 * h * rate1
                out.extend(block)
            self.t.extend(float(t) for t in self.times[self.next:stop])
            self.next = stop
        self._take_exact(t1, y1, z1)
        self.prev = (t1, y1, z1, d1)


#: most requested times ``t_eval`` a run stores, and most stored values (times x 4 n: the
#: growth and elastic states, 8 bytes each, 800 MB)
T_EVAL_MAX = 1_000_000
STORED_VALUES_MAX = 100_000_000


def check_t_eval(t_eval, t_end: float, n: int) -> np.ndarray | None:
    if t_eval is None:
        return None
    size = getattr(t_eval, "size", None)
    if size is None:
        try:
            size = len(t_eval)
        except TypeError:
            size = 1
    if isinstance(size, int) and (size > T_EVAL_MAX or 4 * n * size > STORED_VALUES_MAX):
        raise ParameterError(
            f"`t_eval` has {size} times; a run stores at most T_EVAL_MAX = {T_EVAL_MAX} "
            f"and at most {STORED_VALUES_MAX:.0e} values (times x 4 n = {4 * n} per time "
            f"at n = {n}): {min(T_EVAL_MAX, STORED_VALUES_MAX // (4 * n))} times here")
    try:
        times = np.array(t_eval, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"`t_eval` must be increasing times in [0, t_end], got "
                             f"{short_repr(t_eval)}") from None
    if (times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times))
            or np.any(np.diff(times) <= 0) or times[0] < 0 or times[-1] > t_end):
        raise ParameterError(f"`t_eval` must be a non-empty 1-D array of strictly increasing "
                             f"times in [0, t_end = {t_end:g}], got {short_repr(t_eval)}")
    return times
