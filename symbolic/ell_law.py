"""The collapse line of the well-posed model as a law of its length ``ell``, derived in sympy
from the centre asymptotics of :mod:`symbolic.centre`.

For ``sigma* > 0`` the intact state is lost at a fold whose central cell sits on the steady
branch (1) of :mod:`symbolic.centre` with a fixed *centre potential*: the radial rate
(``eq:full-sphere-gamma-R``) less ``mu*`` and ``chi h``, :func:`centre_potential` ``phi(J)``,
obeys ``mu*_c + phi(J_c) = -K``, and ``J_c`` falls with ``ell`` at the exponent
:func:`length_exponent` ``b(J) = d log J / d log R``. So

.. math:: \\frac{d\\mu^*_c}{d\\ln(1/\\ell)} = S(J_c) = b(J_c)\\, J_c\\,\\phi'(J_c)
          \\;\\to\\; B = \\frac{3\\sigma^*}{1-\\sigma^*}\\quad (J_c \\to 0),

:func:`collapse_slope` and :func:`law_slope`; :class:`CentreLaw` evaluates the law with its
two constants (``K`` and the length at which ``J_c`` has a given value), which are those of the
inner and outer solutions. For ``sigma* <= 0`` the centre does not collapse and ``B = 0``. The
derivation and its check: docs/numerics.md, "The collapse line as a law of ell".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
import sympy as sp
from scipy import interpolate, optimize

from .centre import J, centre_exponent, local_exponent, steady_hoop_relation, w
from .errors import ParameterError, SolverError
from .model import chi, detG, growth_rates, kappa, mu, sigma
from .reductions import h_expression
from .spheroid_kernels import homeostatic_stress

__all__ = ["R", "radius_exponent", "growth_exponents", "law_slope_expression", "law_slope",
           "centre_potential", "length_exponent", "collapse_slope", "branch_hoop", "CentreLaw",
           "tension_centre_exponent"]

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


def centre_potential() -> sp.Expr:
    """``phi(J, w)``: the radial growth rate ``eq:full-sphere-gamma-R`` of a cell with
    ``|A| = J``, ``alpha_R = J/w``, ``alpha_theta^2 = w`` less ``mu*`` and ``chi h(|G|)``; on the
    steady branch (1) of :mod:`symbolic.centre` it is a function of ``J`` alone, and
    ``phi - log J -> (1 - kappa)/2 - sigma/2`` as ``J -> 0``
    (:func:`symbolic.centre.radial_rate_limit`)."""
    rate_r = growth_rates((J / w, sp.sqrt(w), sp.sqrt(w)), homeostatic_stress(), detG)[0]
    return sp.simplify(rate_r - chi * h_expression() - mu)


def _along_branch(expr: sp.Expr) -> sp.Expr:
    """``d expr / dJ`` along the steady branch ``F(w, J) = 0`` (``dw/dJ = -F_J/F_w``)."""
    relation = steady_hoop_relation()
    dw_dj = -sp.diff(relation, J) / sp.diff(relation, w)
    return sp.diff(expr, J) + sp.diff(expr, w) * dw_dj


def length_exponent() -> sp.Expr:
    """``b(J, w) = d log J / d log R = 3 p/(3 - p)`` on the steady branch, with ``p`` of
    :func:`symbolic.centre.local_exponent` and the mass balance ``r^2 dr = J |G| R^2 dR`` at a
    slowly varying ``|G|`` (:func:`radius_exponent`); ``-> B`` as ``J -> 0``."""
    p = local_exponent()
    return 3 * p / (3 - p)


def collapse_slope() -> sp.Expr:
    """``S(J, w) = b J dphi/dJ``: ``d mu*_c / d ln(1/ell)`` when the fold's central cell has
    ``|A| = J`` (module docstring); ``-> B`` as ``J -> 0``, where ``J phi' -> 1``."""
    return length_exponent() * J * _along_branch(centre_potential())


def branch_hoop(j: float, sigma_value: float) -> float:
    """``w = alpha_theta^2`` on the steady branch at ``|A| = j``: the positive root of
    ``w^3 - (3 sigma/2) w^2 = j^2`` (:func:`symbolic.centre.steady_hoop_relation`), unique for
    every ``sigma``."""
    roots = np.roots([1.0, -1.5 * sigma_value, 0.0, -float(j) ** 2])
    real = roots[np.abs(roots.imag) <= 1e-9 * np.abs(roots)].real
    return float(real[real > 0].max())


@lru_cache(maxsize=1)
def _numeric():
    args = (J, w, sigma, kappa)
    return (sp.lambdify(args, centre_potential().subs(mu, 0).subs(chi, 0), "math"),
            sp.lambdify(args, length_exponent(), "math"),
            sp.lambdify(args, collapse_slope(), "math"))


@lru_cache(maxsize=16)
def _log_length_spline(sigma_value: float, kappa_value: float):
    """``ln J -> int_{J_REF}^{J} dJ'/(J' b(J'))`` as the antiderivative of a cubic spline of
    ``1/b`` on 801 points of ``ln J`` over :attr:`CentreLaw.J_RANGE` (``1/b`` is smooth there;
    its integral is within 3e-8 of adaptive quadrature)."""
    exponent = _numeric()[1]
    x = np.linspace(*(math.log(v) for v in CentreLaw.J_RANGE), 801)
    inverse = [1.0 / exponent(math.exp(v), branch_hoop(math.exp(v), sigma_value), sigma_value,
                              kappa_value) for v in x]
    integral = interpolate.CubicSpline(x, inverse).antiderivative()
    offset = float(integral(math.log(CentreLaw.J_REF)))
    return lambda v: integral(v) - offset


@dataclass(frozen=True)
class CentreLaw:
    """The law at ``(sigma*, kappa)``, ``sigma* > 0``: ``mu*_c = -K - phi(J_c)`` with ``J_c`` the
    fold's central ``|A|`` at length ``ell``,
    ``ln(ell / ell_ref) = int_{J_REF}^{J_c} dJ / (J b(J))`` (module docstring).

    ``K`` (the inner solution's constant) and ``log_ell_ref`` (``ln ell`` where ``J_c = J_REF``,
    the outer solution's) are the two constants; :meth:`constants_from` takes them from fold
    states."""

    sigma: float
    kappa: float = 1.0
    K: float = 0.0
    log_ell_ref: float = 0.0

    #: the reference ``|A|`` of ``log_ell_ref``
    J_REF = 0.25
    #: the range of ``J_c`` the law is evaluated on
    J_RANGE = (1e-12, 0.9)

    def __post_init__(self):
        if not self.sigma > 0:
            raise ParameterError(f"`sigma` must be > 0 for the centre law, got {self.sigma!r}")

    def _w(self, j):
        return branch_hoop(j, self.sigma)

    def potential(self, j: float) -> float:
        """``phi(J)`` on the branch (:func:`centre_potential`)."""
        return _numeric()[0](j, self._w(j), self.sigma, self.kappa)

    def exponent(self, j: float) -> float:
        """``b(J)`` (:func:`length_exponent`)."""
        return _numeric()[1](j, self._w(j), self.sigma, self.kappa)

    def slope(self, j: float) -> float:
        """``S(J)`` (:func:`collapse_slope`)."""
        return _numeric()[2](j, self._w(j), self.sigma, self.kappa)

    def log_length(self, j: float) -> float:
        """``int_{J_REF}^{j} dJ / (J b(J))``, so ``ln ell = log_ell_ref + log_length(J_c)``."""
        return float(_log_length_spline(self.sigma, self.kappa)(math.log(j)))

    def centre_j(self, ell: float) -> float:
        """The fold's central ``|A|`` at length ``ell``."""
        target = math.log(ell) - self.log_ell_ref
        spline = _log_length_spline(self.sigma, self.kappa)
        lo, hi = (math.log(v) for v in self.J_RANGE)
        if not spline(lo) <= target <= spline(hi):
            raise SolverError(f"ell = {ell:g} is outside the law's range J_c in {self.J_RANGE} "
                              f"(log_ell_ref = {self.log_ell_ref:g})")
        return math.exp(optimize.brentq(lambda x: float(spline(x)) - target, lo, hi,
                                        xtol=1e-14))

    def __call__(self, ell: float) -> float:
        """``mu*_c(ell)``."""
        return -self.K - self.potential(self.centre_j(ell))

    def local_slope(self, ell: float) -> float:
        """``d mu*_c / d ln(1/ell)`` at ``ell``: ``S(J_c(ell))``."""
        return self.slope(self.centre_j(ell))

    def constants_from(self, states) -> "CentreLaw":
        """The law with ``K`` and ``log_ell_ref`` the means over fold states ``(ell, mu_c, J_c)``
        of ``-(mu_c + phi(J_c))`` and ``ln ell - log_length(J_c)``."""
        states = [(float(e), float(m), float(j)) for e, m, j in states]
        if not states:
            raise ParameterError("`states` must hold at least one fold state")
        k = float(np.mean([-(m + self.potential(j)) for _, m, j in states]))
        ref = float(np.mean([math.log(e) - self.log_length(j) for e, _, j in states]))
        return replace(self, K=k, log_ell_ref=ref)


def tension_centre_exponent() -> sp.Expr:
    """``lim_{J -> oo} p(J, w(J))`` for ``sigma* < 0``: 0 (``w ~ J^(2/3)`` on the branch
    ``w^3 - (3 sigma/2) w^2 = J^2``), so ``J`` grows slower than any power of ``1/r``."""
    c = sp.Symbol("c", positive=True)
    p = local_exponent().subs(w, J ** sp.Rational(2, 3) * c)
    return sp.limit(p, J, sp.oo)
