"""The collapse line of the well-posed model as a law of its length ``ell``, derived in sympy
from the centre asymptotics of :mod:`symbolic.centre`.

For ``sigma* > 0`` the centre exponent ``p = 3 sigma*`` of the growth laws
(``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta``) and mass conservation give

.. math:: J \\sim (R/R_*)^{B}, \\qquad B = p\\,q = \\frac{3\\sigma^*}{1-\\sigma^*},

and the centre's radial rate, positive at the maximum ``h(1/2) = 5/54`` of ``h``
(``eq:h-definition``), gives the collapse line

.. math:: \\mu^*_c(\\ell) = A + B \\ln(1/\\ell),\\qquad
          A = \\frac{\\sigma^*}2 - \\frac{1-\\kappa}2 - \\frac{5\\chi}{54} - B\\ln R_* - c_{in}.

``B`` is :func:`law_slope` (0 for ``sigma* < 0``); the closed-form part of ``A`` is
:func:`offset_closed_part`, the rest is fitted by :mod:`analysis.studies.ell_law`. The
derivation, and why ``sigma* < 0`` has no such law: docs/numerics.md, "The collapse line as a
law of ell", "The derivation (`symbolic/ell_law.py`)".
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from .centre import J, centre_exponent, local_exponent, w
from .model import chi, detG, kappa, sigma
from .reductions import h_expression

__all__ = ["R", "radius_exponent", "growth_exponents", "law_slope_expression", "law_slope",
           "offset_closed_part", "tension_centre_exponent"]

#: initial (reference) radius
R = sp.Symbol("R", positive=True)


def radius_exponent() -> sp.Expr:
    """``q`` of ``r ~ R^q`` near a steady centre: ``r^2 dr = J |G| R^2 dR`` with
    ``J ~ r^p`` and a finite ``|G|`` gives ``r^(3 - p) ~ R^3``."""
    return 3 / (3 - centre_exponent())


def growth_exponents() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """Exponents of ``gamma_R``, ``gamma_theta`` and ``|G| = gamma_R gamma_theta^2`` in ``R``
    near the centre (``alpha_theta`` finite, ``alpha_R = J/alpha_theta^2``, ``dr/dR ~ q r/R``):
    the last is 0, so ``|G|`` is finite at the centre, as :func:`radius_exponent` assumes."""
    q, p = radius_exponent(), centre_exponent()
    hoop_total = q - 1  # r/R and dr/dR both ~ R^(q-1)
    alpha_r = p * q  # J ~ R^(p q), alpha_theta ~ R^0
    gamma_r = sp.simplify(hoop_total - alpha_r)
    gamma_theta = sp.simplify(hoop_total)
    return gamma_r, gamma_theta, sp.simplify(gamma_r + 2 * gamma_theta)


@lru_cache(maxsize=1)
def law_slope_expression() -> sp.Expr:
    """``B = p q``, the exponent of ``J ~ R^B`` at the centre and the slope of ``mu*_c`` in
    ``ln(1/ell)`` for ``sigma* > 0``: ``3 sigma/(1 - sigma)``."""
    return sp.simplify(centre_exponent() * radius_exponent())


def law_slope(value: float) -> float:
    """``B`` at ``sigma* = value``: ``3 sigma/(1 - sigma)`` for ``sigma* > 0`` (the front from
    the centre), 0 for ``sigma* <= 0`` (from the free surface, module docstring)."""
    if value <= 0:
        return 0.0
    return float(law_slope_expression().subs(sigma, value))


def offset_closed_part() -> sp.Expr:
    """The closed-form part of the offset ``A``: ``sigma/2 - (1 - kappa)/2 - chi max h``, the
    radial rate's limit (equation (4) of :mod:`symbolic.centre`) at the maximum of ``h``."""
    h = h_expression()
    h_max = h.subs(detG, sp.Rational(1, 2))
    return sigma / 2 - (1 - kappa) / 2 - chi * h_max


def tension_centre_exponent() -> sp.Expr:
    """``lim_{J -> oo} p(J, w(J))`` for ``sigma* < 0``: 0 (``w ~ J^(2/3)`` on the branch
    ``w^3 - (3 sigma/2) w^2 = J^2``), so ``J`` grows slower than any power of ``1/r``."""
    c = sp.Symbol("c", positive=True)
    p = local_exponent().subs(w, J ** sp.Rational(2, 3) * c)
    return sp.limit(p, J, sp.oo)
