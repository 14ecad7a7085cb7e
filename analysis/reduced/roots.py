"""A vectorised, safeguarded Newton iteration on brackets (numpy only).

Used for the stretches of the loaded bar and sphere and for the fixed points of the reduced
models. Importing scipy.optimize would cost half a second of every command-line call; this is
twenty lines and converges quadratically where the function is smooth.
"""

from __future__ import annotations

import numpy as np

from symbolic.errors import SolverError

__all__ = ["bracketed_newton"]


def bracketed_newton(fun, lo, hi, *, xtol: float = 4 * np.finfo(float).eps, maxiter: int = 300):
    """Solve ``fun(x) = 0`` elementwise for ``x`` in the brackets ``[lo, hi]``.

    Parameters
    ----------
    fun : callable returning ``(f, df)`` for an array ``x``.
    lo, hi : arrays (broadcastable) with ``f(lo)`` and ``f(hi)`` of opposite signs (or zero).
    xtol : relative tolerance on ``x`` (absolute below ``|x| = 1``).
    maxiter : iteration cap; the bracket halves at least every second iteration.

    Returns
    -------
    numpy.ndarray of roots.

    Raises
    ------
    SolverError
        if a bracket does not change sign or the iteration does not converge.
    """
    lo, hi = np.broadcast_arrays(np.asarray(lo, float), np.asarray(hi, float))
    lo, hi = lo.copy(), hi.copy()
    f_lo, _ = fun(lo)
    f_hi, _ = fun(hi)
    if np.any(f_lo * f_hi > 0):
        raise SolverError("bracketed_newton: a bracket does not enclose a sign change")
    # orient every bracket so that f(lo) <= 0 <= f(hi)
    swap = f_lo > 0
    lo, hi = np.where(swap, hi, lo), np.where(swap, lo, hi)
    x = np.where(f_lo == 0, lo, np.where(f_hi == 0, hi, 0.5 * (lo + hi)))
    for _ in range(maxiter):
        f, df = fun(x)
        exact = f == 0
        below = f < 0
        lo = np.where(below, x, lo)
        hi = np.where(below | exact, hi, x)
        with np.errstate(divide="ignore", invalid="ignore"):
            newton = x - f / df
        inside = np.isfinite(newton) & ((newton - lo) * (newton - hi) < 0)
        x_new = np.where(exact, x, np.where(inside, newton, 0.5 * (lo + hi)))
        scale = np.maximum(1.0, np.abs(x_new))
        if np.all((np.abs(x_new - x) <= xtol * scale) | (np.abs(hi - lo) <= xtol * scale)):
            return x_new
        x = x_new
    raise SolverError(f"bracketed_newton did not converge in {maxiter} iterations")
