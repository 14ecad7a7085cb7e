"""Steady states of the radially symmetric spheroid near its centre ``r = 0``, derived in sympy.

With ``S*`` of ``eq:deviatoric-hydrostatic-splot`` the growth laws ``eq:full-sphere-gamma-R`` and
``eq:full-sphere-gamma-Theta`` differ only by their deviatoric terms, so a steady state needs

.. math:: J\\,(T_\\theta - T_R) = \\tfrac32 \\sigma^*, \\qquad J = |A|            \\tag{1}

at every radius. With the stress balance ``eq:full-sphere-stress-balance`` (2) and the
constitutive law ``eq:Cauchy-stress-W`` this gives ``d log J / d log r = p(J) -> 3 sigma*`` at the
centre (3): ``J ~ r^(3 sigma*)``, ``T_R ~ -r^(-3 sigma*)``, and the radial growth rate (4) tends
to ``-inf`` there: for ``sigma* > 0`` **no steady state has a living centre**.

The derivation, equations (1) to (4): docs/centre.md. What the discrete model does at the
centre, and its measurements: docs/design.md, point 5, and docs/numerics.md, "The centre".

Every function returns sympy objects; nothing here is simplified unless asked, and nothing is
typed in from the paper's results: stresses and rates come from :mod:`symbolic.model`.
"""

from __future__ import annotations

import sympy as sp

from .model import cauchy_stress, chi, detG, growth_rates, sigma
from .reductions import h_expression
from .spheroid_kernels import homeostatic_stress

__all__ = [
    "J",
    "alpha_r",
    "alpha_theta",
    "deviatoric_rate",
    "steady_condition",
    "w",
    "steady_hoop_relation",
    "radial_stress_branch",
    "local_exponent",
    "centre_exponent",
    "radial_rate_limit",
    "penalty_bounds",
]

#: elastic volume ratio ``|A|``
J = sp.Symbol("J", positive=True)
#: radial and hoop elastic stretches
alpha_r = sp.Symbol("alpha_R", positive=True)
alpha_theta = sp.Symbol("alpha_theta", positive=True)


def _stretches():
    return (alpha_r, alpha_theta, alpha_theta)


def deviatoric_rate() -> sp.Expr:
    """``d log gamma_R/dt - d log gamma_theta/dt`` of a cell, from the tensor growth law
    (``eq:growth-law-non-dim`` with ``S*`` of ``eq:deviatoric-hydrostatic-splot``)."""
    rate_r, rate_theta, _ = growth_rates(_stretches(), homeostatic_stress(), detG)
    return rate_r - rate_theta


def steady_condition() -> sp.Expr:
    """``J (T_theta - T_R) - 3 sigma/2``, zero at every steady cell (equation (1), docs/centre.md).

    It equals ``-deviatoric_rate()`` identically (tested), which fixes the factor ``3/2``.
    """
    t_r, t_theta, _ = cauchy_stress(_stretches())
    det_a = alpha_r * alpha_theta**2
    return det_a * (t_theta - t_r) - sp.Rational(3, 2) * sigma


#: ``alpha_theta^2`` on the steady branch (a symbol; :func:`steady_hoop_relation` ties it to ``J``)
w = sp.Symbol("w", positive=True)


def steady_hoop_relation() -> sp.Expr:
    """``F(w, J) = w^3 - (3 sigma/2) w^2 - J^2``, zero on the steady branch (1).

    With ``alpha_R = J/w`` and ``alpha_theta^2 = w``, (1) reads ``w - J^2/w^2 = 3 sigma/2``; for
    ``sigma > 0`` the cubic has one positive root, which tends to ``3 sigma/2`` as ``J -> 0``.
    """
    return w**3 - sp.Rational(3, 2) * sigma * w**2 - J**2


def radial_stress_branch() -> sp.Expr:
    """``g = J T_R`` on the steady branch, ``alpha_R^2 - 1 + kappa J (J - 1)`` with
    ``alpha_R = J/w``, ``alpha_theta = sqrt(w)`` (``eq:Cauchy-stress-W``)."""
    t_r = cauchy_stress((J / w, sp.sqrt(w), sp.sqrt(w)))[0]
    return sp.expand(J * t_r)


def local_exponent() -> sp.Expr:
    """``p(J, w) = d log J / d log r`` of a steady state, equation (3).

    ``p = 3 sigma / (J dg/dJ - g)`` with ``g = J T_R`` (:func:`radial_stress_branch`), the total
    derivative taken along the branch, ``dw/dJ = -F_J/F_w`` (:func:`steady_hoop_relation`).
    Evaluate it at a cell's ``J = |A|`` and ``w = alpha_theta^2``.
    """
    g = radial_stress_branch()
    relation = steady_hoop_relation()
    dw_dj = -sp.diff(relation, J) / sp.diff(relation, w)
    dg_dj = sp.diff(g, J) + sp.diff(g, w) * dw_dj
    return 3 * sigma / (J * dg_dj - g)


def centre_exponent() -> sp.Expr:
    """``lim_{J -> 0} p(J, w(J))``: the exponent of ``J ~ r^p`` at the centre (``3 sigma`` for
    ``sigma > 0``, derived, not assumed)."""
    p = local_exponent().subs(w, sp.Rational(3, 2) * sigma + J**2 * sp.Symbol("c", real=True))
    return sp.simplify(sp.limit(p, J, 0))


def radial_rate_limit() -> sp.Expr:
    """``lim_{J -> 0} (d log gamma_R/dt - log J - chi h(|G|))`` on the steady branch (1):
    ``mu - sigma/2 + (1 - kappa)/2`` (equation (4))."""
    w0 = sp.Symbol("w0", positive=True)
    stretches = (J / w0, sp.sqrt(w0), sp.sqrt(w0))
    rate_r = growth_rates(stretches, homeostatic_stress(), detG)[0]
    mechanical = sp.expand_log(rate_r - chi * h_expression(), force=True) - sp.log(J)
    limit = sp.limit(sp.expand(mechanical), J, 0)
    return sp.simplify(limit.subs(w0, sp.Rational(3, 2) * sigma))


def penalty_bounds() -> tuple[sp.Expr, sp.Expr]:
    """``(inf h, sup h)`` of the growth-penalty coefficient ``h(|G|)`` over ``|G| > 0``
    (``chi h`` is the bounded term of equation (4))."""
    h = h_expression()
    candidates = [sp.limit(h, detG, 0), sp.limit(h, detG, sp.oo)]
    for root in sp.solve(sp.diff(h, detG), detG):
        if root.is_positive:
            candidates.append(sp.simplify(h.subs(detG, root)))
    return sp.Min(*candidates), sp.Max(*candidates)
