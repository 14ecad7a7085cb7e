"""Fixed points of the reduced models, their stability, and the final size.

The non-zero fixed points are the positive roots of ``f(g) = mu + chi h(g) + c_hat``, i.e. of the
cubic :func:`symbolic.phase.fixed_point_cubic`. ``f`` increases on ``(0, 1/2)`` and decreases on
``(1/2, inf)`` (``g h'(g) = 4 g (1 - 2 g)/(g+1)^4``), so in the size-control region there are
exactly two:

* ``g_minus`` in ``(0, 1/2)``, unstable: the edge of the basin of attraction;
* ``g_plus`` in ``(1/2, inf)``, stable: the final size.

``g = 0`` attracts whenever ``f(0) = mu + c_hat - chi/2 < 0``, i.e. outside unbounded growth.
So "the same final size whatever the initial condition" holds for initial sizes above
``g_minus``; below it the body collapses (docs/design.md, point 2).

Both roots are found in ``u = log g`` by a safeguarded Newton iteration on the monotone pieces,
with brackets that follow from ``0 <= h + 1/2 = 4 g/(g+1)^3 <= min(4 g, 4/g^2)``:
``g_plus <= max(1, sqrt(8 chi / d))`` and ``g_minus >= d / (8 chi)`` with ``d = chi/2 - mu - c_hat``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.reduced.model import ReducedModel, log_slope, rate
from analysis.reduced.regions import REGIMES, as_chi_array, classify
from analysis.reduced.roots import bracketed_newton
from symbolic.errors import ParameterError, check_real

__all__ = ["FixedPoint", "FixedPoints", "SizeCurve", "fixed_points", "size_curve"]

_LOG_HALF = math.log(0.5)


@dataclass(frozen=True)
class FixedPoint:
    """A fixed point ``g`` of ``d log g/dt = n f(g)``; ``stable`` means asymptotically stable."""

    g: float
    stable: bool


@dataclass(frozen=True)
class FixedPoints:
    """All fixed points of a reduced model at one ``(chi, mu)``.

    Attributes
    ----------
    regime : ``"collapse"``, ``"size_control"`` or ``"unbounded"``.
    points : fixed points in increasing ``g``, ``g = 0`` first.
    final_size : limit of ``g`` from an initial size above ``collapse_threshold``: 0 (collapse),
        ``g_plus`` (size control) or ``inf`` (unbounded).
    collapse_threshold : initial sizes below it collapse: ``inf`` (collapse), ``g_minus`` (size
        control), ``0`` (unbounded).
    """

    model: ReducedModel
    chi: float
    mu: float
    regime: str
    points: tuple[FixedPoint, ...]
    final_size: float
    collapse_threshold: float

    def as_dict(self) -> dict:
        """The JSON form of the command line (``final_size`` is ``None`` when unbounded)."""
        return {
            "regime": self.regime,
            "fixed_points": [{"g": p.g, "stable": p.stable} for p in self.points],
            "final_size": None if math.isinf(self.final_size) else self.final_size,
        }


@dataclass(frozen=True)
class SizeCurve:
    """Vectorised fixed-point data along arrays of ``(chi, mu)`` (see :func:`size_curve`)."""

    chi: np.ndarray
    mu: np.ndarray
    regime: np.ndarray  # 0 collapse, 1 size control, 2 unbounded
    final_size: np.ndarray
    collapse_threshold: np.ndarray


def _check_not_degenerate(chi: np.ndarray, shifted: np.ndarray) -> None:
    degenerate = (chi == 0) & (shifted == 0)
    if np.any(degenerate):
        raise ParameterError(
            "`mu` = -c_hat with `chi` = 0 is degenerate: the growth rate vanishes identically and "
            "every size is a neutral fixed point"
        )


def _roots(chi: np.ndarray, shifted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(u_minus, u_plus)`` for size-control entries (``-chi/2 < ... ``, checked by caller)."""
    deficit = chi / 2 - shifted  # > 0 in size control
    at_half = rate(_LOG_HALF, chi, shifted)
    double = at_half <= 0  # on the collapse line, to rounding: double root at 1/2
    safe_chi = np.where(double, 1.0, chi)
    safe_deficit = np.where(double, 1.0, deficit)
    safe_shifted = np.where(double, 0.0, shifted)

    def fun(u):
        return rate(u, safe_chi, safe_shifted), log_slope(u, safe_chi)

    u_hi = np.log(np.maximum(1.0, np.sqrt(8.0 * safe_chi / safe_deficit)))
    u_lo = np.log(safe_deficit / (8.0 * safe_chi))
    u_plus = bracketed_newton(fun, np.full_like(u_hi, _LOG_HALF), u_hi)
    u_minus = bracketed_newton(fun, u_lo, np.full_like(u_lo, _LOG_HALF))
    return np.where(double, _LOG_HALF, u_minus), np.where(double, _LOG_HALF, u_plus)


def size_curve(model: ReducedModel, chi, mu) -> SizeCurve:
    """Final size and collapse threshold for arrays of ``chi`` and ``mu`` (broadcast)."""
    chi_arr = as_chi_array(chi)
    mu_arr = np.asarray(mu, dtype=float)
    if not np.all(np.isfinite(mu_arr)):
        raise ParameterError("`mu` must be finite")
    chi_arr, mu_arr = np.broadcast_arrays(chi_arr, mu_arr)
    shifted = mu_arr + model.c_hat
    _check_not_degenerate(chi_arr, shifted)
    regime = classify(model, chi_arr, mu_arr)
    final = np.where(regime == 0, 0.0, np.inf)
    threshold = np.where(regime == 0, np.inf, 0.0)
    control = regime == 1
    if np.any(control):
        u_minus, u_plus = _roots(chi_arr[control], shifted[control])
        final[control] = np.exp(u_plus)
        threshold[control] = np.exp(u_minus)
    return SizeCurve(chi_arr, mu_arr, regime, final, threshold)


def fixed_points(model: ReducedModel, chi: float, mu: float) -> FixedPoints:
    """All fixed points of ``model`` at ``(chi, mu)`` with their stability and the final size.

    Raises
    ------
    ParameterError
        for negative or non-finite ``chi``, non-finite ``mu``, or the degenerate point
        ``chi = 0, mu = -c_hat`` where every size is neutral.
    """
    chi = check_real("chi", chi, lower=0.0)
    mu = check_real("mu", mu)
    curve = size_curve(model, chi, mu)
    regime = REGIMES[int(curve.regime)]
    points = [FixedPoint(0.0, regime != "unbounded")]
    if regime == "size_control":
        g_minus, g_plus = float(curve.collapse_threshold), float(curve.final_size)
        if g_minus == g_plus:  # on the collapse line: one semi-stable point at g = 1/2
            points.append(FixedPoint(g_plus, False))
        else:
            points += [FixedPoint(g_minus, False), FixedPoint(g_plus, True)]
    return FixedPoints(model, chi, mu, regime, tuple(points), float(curve.final_size),
                       float(curve.collapse_threshold))
