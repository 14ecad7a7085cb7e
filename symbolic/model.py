"""The constitutive model of Erlich & Recho, written once in sympy.

Non-dimensional (shear modulus ``G = 1``, growth-rate tensor ``K = 1``) and specialised to
*diagonal* tensors ``A = diag(a1, a2, a3)``, ``G = diag(g1, g2, g3)``, which covers every geometry
of the paper (bar, homogeneous sphere, radially symmetric spheroid). The chain of definitions:

* energy per reference volume (``eq:quadratic-form-free-energy-nondim``)

  .. math:: W = \\tfrac12 (I_1 - 3 - 2\\log|A|) + \\tfrac{\\kappa}2 (|A|-1)^2
            + \\tfrac{\\chi}2 \\Big(\\frac{|G|-1}{|G|+1}\\Big)^2

* Cauchy stress by differentiation (``eq:Cauchy-stress-W``),
  :math:`T = |A|^{-1} \\, \\partial W/\\partial A \\, A^T`, which for diagonal ``A`` is
  :math:`T_i = a_i \\, \\partial W/\\partial a_i / |A|`;
* Eshelby-like stress (``eq:Eshelby-stress-definition``), :math:`S = W 1 - |A| A^T T A^{-T}`,
  i.e. :math:`S_i = W - |A| T_i` for commuting diagonal tensors;
* growth law (``eq:growth-law-non-dim``),
  :math:`\\dot G G^{-1} = S^* - S - |G| \\, \\partial W/\\partial |G| \\, 1`.

Nothing is typed in from the paper's results: stresses and rates come from differentiating
``W``, and the tests compare them with the printed equations.
"""

from __future__ import annotations

import sympy as sp

__all__ = [
    "kappa",
    "chi",
    "mu",
    "sigma",
    "detG",
    "elastic_energy",
    "growth_energy",
    "energy",
    "cauchy_stress",
    "eshelby_stress",
    "growth_penalty_rate",
    "growth_rates",
]

#: bulk modulus over shear modulus (``eq:scaling-part-2``)
kappa = sp.Symbol("kappa", nonnegative=True)
#: growth penalty over shear modulus
chi = sp.Symbol("chi", nonnegative=True)
#: hydrostatic part of the homeostatic stress (chemical potential)
mu = sp.Symbol("mu", real=True)
#: deviatoric part of the homeostatic stress (``eq:deviatoric-hydrostatic-splot``)
sigma = sp.Symbol("sigma", real=True)
#: determinant of the growth tensor, ``|G|``
detG = sp.Symbol("g", positive=True)


def elastic_energy(alphas) -> sp.Expr:
    """Compressible neo-Hookean energy ``W_el`` of the stretches ``alphas = (a1, a2, a3)``.

    ``eq:quadratic-form-free-energy-nondim``, first two terms.
    """
    a1, a2, a3 = alphas
    invariant_1 = a1**2 + a2**2 + a3**2
    det_a = a1 * a2 * a3
    return (invariant_1 - 3 - 2 * sp.log(det_a)) / 2 + kappa / 2 * (det_a - 1) ** 2


def growth_energy(g: sp.Expr = detG) -> sp.Expr:
    """Energetic cost of growth ``W_g(|G|)``, the last term of
    ``eq:quadratic-form-free-energy-nondim``."""
    return chi / 2 * ((g - 1) / (g + 1)) ** 2


def energy(alphas, g: sp.Expr = detG) -> sp.Expr:
    """Total energy per unit reference volume ``W = W_el(A) + W_g(|G|)``."""
    return elastic_energy(alphas) + growth_energy(g)


def cauchy_stress(alphas) -> list[sp.Expr]:
    """Principal Cauchy stresses ``T_i = a_i dW/da_i / |A|`` (``eq:Cauchy-stress-W``).

    The derivative is taken with respect to three *independent* stretches, which are then
    replaced by ``alphas``; a geometry that repeats a stretch (``A = diag(a, a, a_z)``) must not
    differentiate through the repetition.
    """
    free = sp.symbols("x1:4", positive=True)
    w = elastic_energy(free)
    det_a = free[0] * free[1] * free[2]
    to_alphas = dict(zip(free, alphas))
    return [(x * sp.diff(w, x) / det_a).subs(to_alphas) for x in free]


def eshelby_stress(alphas, g: sp.Expr = detG) -> list[sp.Expr]:
    """Principal Eshelby-like stresses ``S_i = W - |A| T_i`` (``eq:Eshelby-stress-definition``).

    The paper prints the non-dimensional ``S`` once with the opposite sign of ``W``; the form here
    is the one its growth law ``S* - S - ...`` needs (see ``eq:full-sphere-gamma-R``).
    """
    w = energy(alphas, g)
    det_a = alphas[0] * alphas[1] * alphas[2]
    return [w - det_a * t for t in cauchy_stress(alphas)]


def growth_penalty_rate(g: sp.Expr = detG) -> sp.Expr:
    """The isotropic term ``|G| dW/d|G|`` of the growth law (``eq:growth-law-non-dim``)."""
    x = sp.Dummy("x", positive=True)
    return (x * sp.diff(growth_energy(x), x)).subs(x, g)


def growth_rates(alphas, homeostatic, g: sp.Expr = detG) -> list[sp.Expr]:
    """Principal growth rates ``d log(gamma_i)/dt`` of the tensor growth law.

    ``eq:growth-law-non-dim`` with ``K = 1``:
    ``(dG/dt G^-1)_ii = S*_i - S_i - |G| dW/d|G|``.

    Parameters
    ----------
    alphas : three sympy expressions, the elastic stretches.
    homeostatic : three sympy expressions, the principal values of ``S*``.
    g : the growth determinant ``|G|``.
    """
    penalty = growth_penalty_rate(g)
    return [s_star - s - penalty for s_star, s in zip(homeostatic, eshelby_stress(alphas, g))]
