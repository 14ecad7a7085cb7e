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

__all__ = ["sphere_tension_limit", "check_homogeneous_load"]


def sphere_tension_limit(kappa: float) -> float:
    """The largest tension ``p_ext`` the homogeneous sphere carries (``inf`` if unlimited)."""
    coefficients = np.array([float(c) for c in gen.sphere_fold_polynomial(kappa)])
    coefficients = coefficients[np.flatnonzero(coefficients)[0]:]
    roots = np.roots(coefficients)
    real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots))].real
    folds = real[real > 1.0]
    if folds.size == 0:
        return math.inf
    return float(gen.sphere_pressure(float(folds.min()), kappa))


def check_homogeneous_load(kappa: float, load: float) -> None:
    """Raise :class:`NoEquilibriumError` naming ``load`` if a tension exceeds the limit."""
    if load <= 0:
        return
    limit = sphere_tension_limit(kappa)
    if load > limit:
        raise NoEquilibriumError(
            f"`load` = {load:g} has no elastic equilibrium on the physical branch of the sphere: "
            f"the limit load is {limit:.6g} (kappa = {kappa:g} < 4/729)")
