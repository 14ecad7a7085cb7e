"""The collapse line of the well-posed model as a law of its length ``ell``, derived in sympy
from the centre asymptotics of :mod:`symbolic.centre`.

For ``sigma* > 0`` a steady state of the paper's model has ``J ~ r^p`` near the centre with
``p = 3 sigma*`` (:func:`symbolic.centre.centre_exponent`). The gradient energy of the
well-posed model acts over a length ``ell`` of the *initial* configuration, so the law needs the
exponent in ``R``. Mass conservation, ``r^2 dr = J |G| R^2 dR``, with ``r ~ R^q`` and a finite
``|G|`` at the centre gives ``q = 3/(3 - p)``, and ``|G|`` is indeed finite: with ``alpha_theta``
tending to ``sqrt(3 sigma*/2)`` and ``alpha_R = J / alpha_theta^2``, the growth stretches
``gamma_R = (dr/dR)/alpha_R``, ``gamma_theta = (r/R)/alpha_theta`` have exponents whose sum with
weights ``(1, 2)`` vanishes (:func:`growth_exponents`). So

.. math:: J \\sim (R/R_*)^{B}, \\qquad B = p\\,q = \\frac{3\\sigma^*}{1-\\sigma^*}.

Inside ``R ~ ell`` the gradient energy makes the growth isotropic and ``J`` stops falling, at
``log J_c = B log(ell/R_*) + c_in``. The centre's radial rate,
``log J + mu* - sigma*/2 + (1 - kappa)/2 + chi h(|G|)`` (:func:`symbolic.centre.radial_rate_limit`),
has a positive root in ``|G|`` only while it is positive at the maximum ``h(1/2) = 5/54`` of
``h``, so the intact state is lost (the centre collapses, and in this model the front then
crosses the whole body) at

.. math:: \\mu^*_c(\\ell) = A + B \\ln(1/\\ell),\\qquad
          A = \\frac{\\sigma^*}2 - \\frac{1-\\kappa}2 - \\frac{5\\chi}{54} - B\\ln R_* - c_{in}.

``B`` is closed form; of ``A`` the closed-form part is :func:`offset_closed_part`, while
``B ln R_* + c_in`` (the outer solution's prefactor, set by the whole body through ``p_ext``,
``kappa``, ``chi`` and ``mu*`` itself, and the constant of the inner solution) is not: the study
(:mod:`analysis.studies.ell_law`) fits it per point. As ``ell -> 0`` (the paper's model) the line
grows without bound: every ``mu*`` ends in collapse of an intact start, and the paper's
partially resorbed states are the grid's, not the continuum's.

For ``sigma* < 0`` the centre is in tension: the branch (1) of :mod:`symbolic.centre` has
``J -> oo`` with ``d log J/d log r -> 0`` (:func:`tension_centre_exponent`), ``log J`` grows
only like ``log log(1/r)/2`` and the centre's rate stays positive: no centre collapse. The front
starts at the free surface, where the paper's model is regular, so ``B = 0``
(:func:`law_slope`): the line tends to a finite limit as ``ell -> 0``, with corrections from the
surface layer of width ``ell`` of the gradient energy.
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
