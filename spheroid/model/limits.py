"""Limits of the loads a spheroid can carry.

A homogeneous sphere in tension has a physical equilibrium only up to the tension at which its
load curve ``p(a) = (a^2 - 1)/a^3 + kappa (a^3 - 1)`` (``eq:detA-positive-root``) folds, which
happens when ``kappa < 4/729``. The fold is a root of the generated fold polynomial; see
:mod:`analysis.reduced.equilibria` for the reduced models, which report the same limit. The spheroid
starts from a homogeneous state, so a larger tension has no initial equilibrium.
"""

from __future__ import annotations

import math

import numpy as np

from symbolic import _generated as gen
from symbolic.errors import NoEquilibriumError

__all__ = ["check_homogeneous_load", "homogeneous_det_a", "sphere_fold_stretch",
           "sphere_tension_limit"]


def sphere_fold_stretch(kappa: float) -> float:
    """The stretch ``a > 1`` at which the sphere's load curve folds in tension, where its
    physical branch ends (``inf``: it does not, ``kappa >= 4/729``)."""
    coefficients = np.array([float(c) for c in gen.sphere_fold_polynomial(kappa)])
    coefficients = coefficients[np.flatnonzero(coefficients)[0]:]
    roots = np.roots(coefficients)
    real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots))].real
    folds = real[real > 1.0]
    return float(folds.min()) if folds.size else math.inf


def sphere_tension_limit(kappa: float) -> float:
    """The largest tension ``p_ext`` the homogeneous sphere carries (``inf`` if unlimited)."""
    fold = sphere_fold_stretch(kappa)
    return math.inf if math.isinf(fold) else float(gen.sphere_pressure(fold, kappa))


def homogeneous_det_a(kappa: float, load: float) -> float:
    """``|A| = a^3`` of the homogeneous sphere under ``p_ext = load`` on its physical branch
    (``p(a) = load`` with ``a`` continuous from 1 at no load, ``eq:detA-positive-root``), by
    bisection in ``log a``: ``p`` increases on ``(0, 1]`` and from 1 up to the fold.

    Raises
    ------
    NoEquilibriumError
        naming ``load``, for a tension beyond :func:`sphere_tension_limit`.
    """
    if load == 0.0:
        return 1.0
    check_homogeneous_load(kappa, load)

    def pressure(log_a: float) -> float:
        with np.errstate(over="ignore"):
            return float(gen.sphere_pressure(math.exp(log_a), kappa))

    if load > 0:
        lo, hi = 0.0, min(1.0, math.log(sphere_fold_stretch(kappa)))
        while pressure(hi) < load and hi < 200.0:
            lo, hi = hi, min(2.0 * hi, math.log(sphere_fold_stretch(kappa)))
            if hi == lo:
                break
    else:
        lo, hi = -1.0, 0.0
        while pressure(lo) > load and lo > -200.0:
            lo, hi = 2.0 * lo, lo
    for _ in range(200):
        middle = 0.5 * (lo + hi)
        if middle in (lo, hi):
            break
        if pressure(middle) < load:
            lo = middle
        else:
            hi = middle
    return math.exp(3.0 * 0.5 * (lo + hi))


def check_homogeneous_load(kappa: float, load: float) -> None:
    """Raise :class:`NoEquilibriumError` naming ``load`` if a tension exceeds the limit."""
    if load <= 0:
        return
    limit = sphere_tension_limit(kappa)
    if load > limit:
        raise NoEquilibriumError(
            f"`load` = {load:g} has no elastic equilibrium on the physical branch of the sphere: "
            f"the limit load is {limit:.6g} (kappa = {kappa:g} < 4/729)")
