"""Cell-level kernels of the radially symmetric spheroid, derived from :mod:`symbolic.model`.

The spheroid solver (:mod:`spheroid`) describes the elastic state of every cell by two logarithmic
variables,

* ``q = log |A|``, the elastic volume ratio, and
* ``b = log alpha_theta``, the elastic hoop stretch,

so that ``alpha_R = |A| / alpha_theta^2 = exp(q - 2 b)``. In these variables the principal
Cauchy stresses of ``eq:constitutive-law`` are sums of exponentials that stay finite and
accurate however hard a cell is compressed or resorbed.

The growth law of the spheroid (``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta``) with
``S* = diag(mu + sigma, mu - sigma/2, mu - sigma/2)`` (``eq:deviatoric-hydrostatic-splot``) splits
into a *mechanical* part that depends on ``(q, b)`` only and the growth-penalty part ``chi h(|G|)``:

.. math:: \\frac{d \\log \\gamma_i}{dt} = S^*_i - W_{el} + |A| T_i + \\chi\\, h(|G|).

The kernels below are the mechanical parts, the stresses, and their first partial derivatives,
which the solver needs for its analytic Newton and integrator Jacobians.
"""

from __future__ import annotations

import sympy as sp

from .model import cauchy_stress, chi, detG, elastic_energy, growth_rates, kappa, mu, sigma
from .reductions import h_expression

#: logarithm of the elastic volume ratio, ``log |A|``
q = sp.Symbol("q", real=True)
#: logarithm of the elastic hoop stretch, ``log alpha_theta``
b = sp.Symbol("b", real=True)

__all__ = [
    "q",
    "b",
    "stretches",
    "homeostatic_stress",
    "stresses",
    "mechanical_rates",
    "elastic_energy_qb",
    "specs",
]


def _merged(expr: sp.Expr) -> sp.Expr:
    """Expand and merge products of exponentials (``exp(q) exp(-4b) -> exp(q - 4b)``), so that the
    generated code never forms an overflowing factor whose partner would cancel it."""
    return sp.powsimp(sp.expand(expr), combine="exp")


def stretches() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """``(alpha_R, alpha_theta, alpha_theta)`` in terms of ``q`` and ``b``."""
    return (sp.exp(q - 2 * b), sp.exp(b), sp.exp(b))


def homeostatic_stress() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """``S* = mu 1 + diag(sigma, -sigma/2, -sigma/2)`` (``eq:deviatoric-hydrostatic-splot``)."""
    return (mu + sigma, mu - sigma / 2, mu - sigma / 2)


def stresses() -> tuple[sp.Expr, sp.Expr]:
    """Radial and hoop Cauchy stress ``(T_R, T_theta)`` of a cell (``eq:constitutive-law``)."""
    t_r, t_theta, _ = cauchy_stress(stretches())
    return _merged(sp.simplify(t_r)), _merged(sp.simplify(t_theta))


def mechanical_rates() -> tuple[sp.Expr, sp.Expr]:
    """``d log gamma_i / dt - chi h(|G|)`` for ``i = R, theta``; independent of ``|G|``."""
    rate_r, rate_theta, _ = growth_rates(stretches(), homeostatic_stress(), detG)
    h = h_expression()
    mech = [_merged(sp.simplify(sp.expand_log(rate - chi * h, force=True)))
            for rate in (rate_r, rate_theta)]
    for expr in mech:
        if detG in expr.free_symbols:
            raise AssertionError("the mechanical growth rate must not depend on |G|")
    return mech[0], mech[1]


def elastic_energy_qb() -> sp.Expr:
    """``W_el`` of a cell in ``(q, b)``."""
    return _merged(sp.expand_log(elastic_energy(stretches()), force=True))


def specs():
    """Constants and functions for :mod:`symbolic.codegen`, as ``(name, args, expr, doc)``
    tuples (:mod:`symbolic.codegen` imports this module, never the other way round)."""
    t_r, t_theta = stresses()
    rate_r, rate_theta = mechanical_rates()
    outputs = [t_r, t_theta, rate_r, rate_theta]
    partials = [_merged(sp.diff(expr, var)) for expr in outputs for var in (q, b)]
    functions = [
        ("cell_stresses", (q, b, kappa), [t_r, t_theta],
             "(T_R, T_theta) of a cell with q = log|A|, b = log alpha_theta (eq:constitutive-law)"),
        ("cell_values", (q, b, kappa, mu, sigma), outputs,
             "T_R, T_theta and the mechanical growth rates m_R, m_theta of a cell "
             "(eq:full-sphere-gamma-R, eq:full-sphere-gamma-Theta without chi h)"),
        ("cell_partials", (q, b, kappa), partials,
             "d/dq and d/db of T_R, T_theta, m_R, m_theta, in that order (they do not depend on "
             "mu and sigma)"),
        ("cell_elastic_energy", (q, b, kappa), elastic_energy_qb(),
             "W_el of a cell in q = log|A|, b = log alpha_theta"),
    ]
    for expr in partials:
        if mu in expr.free_symbols or sigma in expr.free_symbols:
            raise AssertionError("the partial derivatives must not depend on mu or sigma")
    return [], functions
