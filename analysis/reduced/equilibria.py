"""Elastic equilibria of the loaded bar and the loaded homogeneous sphere, on the physical branch.

The load balances ``eq:implicit-alpha-alphaZ`` (bar) and ``eq:detA-positive-root`` (sphere) have
several algebraic roots (docs/design.md, point 4). Both are solved here along a one-parameter
description of the equilibria derived in :func:`symbolic.reductions.bar_branch` and
:func:`symbolic.reductions.sphere_branch`:

* bar: parameter ``J = |A|``, with ``alpha^2 = 1 + kappa J (1 - J)`` and ``F(J)``;
* sphere: parameter ``a = |A|^{1/3}``, with ``p(a) = (a^2 - 1)/a^3 + kappa (a^3 - 1)``.

The *physical branch* is the interval of the parameter around the unloaded state (parameter 1)
on which the load increases strictly with the parameter, so that every stretch is positive and
the state is continuous with the unloaded one. Its ends are either the ends of the admissible
domain or a *fold* (a limit load), a root of the generated fold polynomial. Beyond a fold no
physical equilibrium exists and :class:`~symbolic.errors.NoEquilibriumError` is raised:

* the sphere has a tension limit when ``kappa < 4/729`` (at ``a = sqrt(3)`` when ``kappa = 0``);
* the bar has a compressive limit load for large ``kappa`` (about ``-1.6e3`` at ``kappa = 100``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.reduced.roots import bracketed_newton
from symbolic import _generated as gen
from symbolic.errors import NoEquilibriumError, check_real

__all__ = ["Branch", "BarState", "SphereState", "bar_equilibrium", "sphere_equilibrium",
           "bar_branch_interval", "sphere_branch_interval"]

_EXPAND = 2.0  # factor by which a search interval grows while looking for a bracket
_MAX_EXPANSIONS = 2000


@dataclass(frozen=True)
class BarState:
    """Homogeneous equilibrium of the bar under the force ``force``."""

    alpha: float
    alpha_z: float
    force: float

    @property
    def det_a(self) -> float:
        return self.alpha**2 * self.alpha_z


@dataclass(frozen=True)
class SphereState:
    """Homogeneous equilibrium of the sphere under the pressure ``pressure``; ``a = |A|^{1/3}``."""

    a: float
    pressure: float

    @property
    def det_a(self) -> float:
        return self.a**3


def _positive_real_roots(coefficients) -> np.ndarray:
    coefficients = np.array([float(c) for c in coefficients])
    nonzero = np.flatnonzero(coefficients)
    if nonzero.size == 0:
        return np.empty(0)
    roots = np.roots(coefficients[nonzero[0]:])
    real = roots[np.abs(roots.imag) <= 1e-9 * np.maximum(1.0, np.abs(roots.real))].real
    return np.sort(real[real > 0])


def _refine_fold(dload, guess: float, lo: float, hi: float) -> float:
    """Refine a root of ``dload`` near ``guess`` by bisection in ``[lo, hi]`` around it."""
    width = 1e-6 * guess
    left, right = max(lo, guess - width), min(hi, guess + width)
    d_left, d_right = dload(left), dload(right)
    if d_left * d_right > 0:  # the eigenvalue estimate was good enough
        return guess
    for _ in range(200):
        mid = 0.5 * (left + right)
        if dload(mid) * d_left > 0:
            left = mid
        else:
            right = mid
        if right - left <= 4e-16 * mid:
            break
    return 0.5 * (left + right)


@dataclass(frozen=True)
class Branch:
    """The physical branch ``(lo, hi)`` of a load curve; an end is a fold or the domain's end."""

    lo: float
    hi: float
    lo_is_fold: bool
    hi_is_fold: bool


def _branch_interval(fold_coefficients, dload, upper_domain: float) -> Branch:
    """The maximal interval around parameter 1 on which ``dload > 0``."""
    lo, hi = 0.0, upper_domain
    for root in _positive_real_roots(fold_coefficients):
        if not (0.0 < root < upper_domain):
            continue
        if root < 1.0:
            lo = max(lo, root)
        elif root > 1.0:
            hi = min(hi, root)
    # a root of the numerator is a fold only where dload actually changes sign
    lo_is_fold, hi_is_fold = lo > 0.0, hi < upper_domain
    if lo_is_fold:
        lo = _refine_fold(dload, lo, 0.0, 1.0)
    if hi_is_fold:
        hi = _refine_fold(dload, hi, 1.0, upper_domain)
    return Branch(float(lo), float(hi), lo_is_fold, hi_is_fold)


def bar_branch_interval(kappa: float) -> Branch:
    """``(J_min, J_max)``: the physical branch of the bar, parameter ``J = |A|``."""
    j_domain = math.inf if kappa == 0 else 0.5 * (1.0 + math.sqrt(1.0 + 4.0 / kappa))
    return _branch_interval(gen.bar_fold_polynomial(kappa),
                            lambda j: gen.bar_dforce(j, kappa), j_domain)


def sphere_branch_interval(kappa: float) -> Branch:
    """``(a_min, a_max)``: the physical branch of the sphere, parameter ``a = |A|^{1/3}``."""
    return _branch_interval(gen.sphere_fold_polynomial(kappa),
                            lambda a: gen.sphere_dpressure(a, kappa), math.inf)


def _solve_on_branch(load_fn, dload_fn, target: float, branch: Branch, *, what: str,
                     limit_name: str) -> float:
    """Solve ``load(x) = target`` for ``x`` on the branch, on which the load increases."""
    lo, hi = branch.lo, branch.hi
    if target == 0.0:
        return 1.0

    def in_log(v):
        x = np.exp(v)
        return load_fn(x) - target, dload_fn(x) * x

    # bracket in v = log x, expanding from v = 0 towards the relevant end of the branch
    if target > 0:
        end = hi
        inner, outer = 0.0, None
        for k in range(1, _MAX_EXPANSIONS):
            x = (2.0**k if math.isinf(end) else end - (end - 1.0) * 0.5**k)
            if x >= end:
                break
            if load_fn(x) >= target:
                outer = math.log(x)
                break
            inner = math.log(x)
        limit = float(load_fn(end)) if branch.hi_is_fold else math.inf
    else:
        end = lo
        inner, outer = 0.0, None
        for k in range(1, _MAX_EXPANSIONS):
            x = 0.5**k if end == 0.0 else end + (1.0 - end) * 0.5**k
            if x <= end:
                break
            if load_fn(x) <= target:
                outer = math.log(x)
                break
            inner = math.log(x)
        limit = float(load_fn(end)) if branch.lo_is_fold else -math.inf
    if outer is None:
        raise NoEquilibriumError(
            f"`{limit_name}` = {target:g} has no elastic equilibrium on the physical branch of "
            f"the {what}: the limit load is {limit:.6g}"
        )
    f_inner, _ = in_log(inner)
    f_outer, _ = in_log(outer)
    if f_inner * f_outer > 0:
        # the target is closer to load(inner) than the rounding of load(inner) itself (a tiny load
        # next to the unloaded state, where load(1) evaluates to a round-off instead of 0)
        return float(np.exp(inner))
    root = bracketed_newton(in_log, min(inner, outer), max(inner, outer))
    return float(np.exp(root))


def bar_equilibrium(kappa: float, force: float) -> BarState:
    """Stretches of the bar under the axial force ``force`` (``eq:implicit-alpha-alphaZ``).

    Raises
    ------
    NoEquilibriumError
        if ``force`` is beyond the limit load of the physical branch.
    """
    kappa = check_real("kappa", kappa, lower=0.0)
    force = check_real("load", force)
    if force > 0 and kappa > 0:
        # tension: parametrise by s = alpha^2 in (0, 1), on which F decreases (no folds for J > 1/2)
        lateral_sq = _solve_on_branch(
            lambda s: -gen.bar_force_lateral(s, kappa), lambda s: -gen.bar_dforce_lateral(s, kappa),
            -force, Branch(0.0, 1.0, False, False), what="bar", limit_name="load")
        det_a = float(gen.bar_detA_lateral(lateral_sq, kappa))
        return BarState(math.sqrt(lateral_sq), det_a / lateral_sq, force)
    det_a = _solve_on_branch(lambda j: gen.bar_force(j, kappa), lambda j: gen.bar_dforce(j, kappa),
                             force, bar_branch_interval(kappa), what="bar", limit_name="load")
    return BarState(float(gen.bar_alpha(det_a, kappa)), float(gen.bar_alpha_z(det_a, kappa)),
                    force)


def sphere_equilibrium(kappa: float, pressure: float) -> SphereState:
    """Isotropic stretch of the homogeneous sphere under ``pressure`` (``eq:detA-positive-root``).

    Raises
    ------
    NoEquilibriumError
        if ``pressure`` is a tension beyond the limit of the physical branch (``kappa < 4/729``).
    """
    kappa = check_real("kappa", kappa, lower=0.0)
    pressure = check_real("load", pressure)
    a = _solve_on_branch(lambda x: gen.sphere_pressure(x, kappa),
                         lambda x: gen.sphere_dpressure(x, kappa), pressure,
                         sphere_branch_interval(kappa), what="sphere", limit_name="load")
    return SphereState(a, pressure)
