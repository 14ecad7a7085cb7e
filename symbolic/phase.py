"""Phase-plane analysis of the reduced scalar models, in closed form.

For every reduced model (:mod:`symbolic.reductions`) the per-direction growth rate is
``f(g) = mu + chi h(g) + c_hat`` with the same ``h`` (``eq:h-definition``). This module derives

* the extremes of ``h``: its maximum from ``h' = 0`` (``g = 1/2``, ``h = 5/54``) and its limits
  ``h(0) = h(inf) = -1/2`` together with the identity ``h + 1/2 = 4 g / (g+1)^3 >= 0``;
* the region inequalities and the two boundary lines in the ``(mu*, chi)`` plane. The paper's
  printed middle line ("size control") is garbled (docs/design.md, point 1); the correct statement is
  ``mu + chi h(0) + c_hat < 0 <= mu + chi h(1/2) + c_hat``;
* the fixed points, roots of a cubic once the denominator ``2 (g+1)^3`` is cleared, and their
  stability from the sign of ``d f / d log g``; ``g = 0`` attracts when ``f(0) < 0``;
* forms of ``h`` and ``g h'`` in the logistic variables ``s = g/(1+g)``, ``sc = 1/(1+g)``
  (``s + sc = 1``) that evaluate without overflow or cancellation for any ``g`` in ``[0, inf]``.

Boundary conventions: on ``mu = mu_collapse`` the point ``g = 1/2`` is a semi-stable fixed point
reached from above, so the line belongs to size control; on ``mu = mu_unbounded`` every ``g > 0``
still grows without bound, so the line belongs to unbounded growth.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from .model import chi, detG, mu
from .reductions import h_expression

__all__ = [
    "c_hat",
    "s",
    "sc",
    "h",
    "h_prime",
    "argmax_h",
    "h_max",
    "h_at_zero",
    "h_at_infinity",
    "h_shifted",
    "rate",
    "regions",
    "boundaries",
    "fixed_point_cubic",
    "log_slope",
    "h_logistic",
    "log_slope_logistic",
]

#: the load-dependent constant of a reduced model (``eq:c-bar-definition``, ``eq:c-definition``)
c_hat = sp.Symbol("c_hat", real=True)
#: logistic variable ``g / (1 + g)``
s = sp.Symbol("s", nonnegative=True)
#: complementary logistic variable ``1 / (1 + g)``
sc = sp.Symbol("sc", nonnegative=True)


def h() -> sp.Expr:
    return h_expression()


def h_prime() -> sp.Expr:
    return sp.simplify(sp.diff(h(), detG))


@lru_cache(maxsize=None)
def argmax_h() -> sp.Expr:
    """The single positive critical point of ``h``, from ``h' = 0``."""
    (root,) = [r for r in sp.solve(sp.numer(sp.together(h_prime())), detG) if r.is_positive]
    return root


def h_max() -> sp.Expr:
    return sp.nsimplify(sp.simplify(h().subs(detG, argmax_h())))


def h_at_zero() -> sp.Expr:
    return sp.limit(h(), detG, 0)


def h_at_infinity() -> sp.Expr:
    return sp.limit(h(), detG, sp.oo)


def h_shifted() -> sp.Expr:
    """``h - h(0)``, factored: ``4 g / (g + 1)^3``, non-negative, so ``h(0)`` is the infimum."""
    return sp.factor(sp.simplify(h() - h_at_zero()))


def rate() -> sp.Expr:
    """Per-direction growth rate ``f(g) = mu + chi h(g) + c_hat``."""
    return mu + chi * h() + c_hat


def regions() -> dict[str, sp.Basic]:
    """The three regions as sympy relations in ``mu, chi, c_hat``."""
    top = mu + chi * h_max() + c_hat  # f at its maximum g = 1/2
    floor = mu + chi * h_at_zero() + c_hat  # f at g -> 0 (and g -> inf)
    return {
        "collapse": sp.StrictLessThan(top, 0),
        "size_control": sp.And(sp.GreaterThan(top, 0), sp.StrictLessThan(floor, 0)),
        "unbounded": sp.GreaterThan(floor, 0),
    }


def boundaries() -> dict[str, sp.Expr]:
    """``mu_collapse(chi, c_hat)`` and ``mu_unbounded(chi, c_hat)``, linear in ``chi``."""
    (collapse,) = sp.solve(sp.Eq(mu + chi * h_max() + c_hat, 0), mu)
    (unbounded,) = sp.solve(sp.Eq(mu + chi * h_at_zero() + c_hat, 0), mu)
    return {"mu_collapse": collapse, "mu_unbounded": unbounded}


def fixed_point_cubic() -> sp.Poly:
    """Numerator of ``f(g)`` after clearing the positive denominator ``2 (g+1)^3``.

    Its positive roots are the non-zero fixed points; the sign of ``f`` equals its sign.
    """
    numerator, denominator = sp.fraction(sp.together(rate()))
    numerator = sp.expand(numerator)
    # make the cleared denominator positive so that signs are preserved
    if sp.factor(denominator).could_extract_minus_sign():
        numerator = -numerator
    return sp.Poly(numerator, detG)


def log_slope() -> sp.Expr:
    """``d f / d log g = chi g h'(g)``: a positive fixed point is stable where this is negative."""
    return sp.factor(sp.simplify(detG * sp.diff(rate(), detG)))


def _to_logistic(expr: sp.Expr) -> sp.Expr:
    """Rewrite a rational function of ``g`` in ``s = g/(1+g)`` and ``sc = 1/(1+g)``."""
    in_s = sp.factor(sp.simplify(expr.subs(detG, s / (1 - s))))
    return in_s.subs(s - 1, -sc)


def h_logistic() -> sp.Expr:
    """``h`` in logistic variables, ``h(0) + 4 s sc^2``."""
    return h_at_zero() + _to_logistic(h_shifted())


def log_slope_logistic() -> sp.Expr:
    """``g h'(g)`` in logistic variables (``chi`` times it is ``d f / d log g``)."""
    return _to_logistic(sp.simplify(detG * h_prime()))
