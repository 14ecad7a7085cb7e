"""The three reduced models of the paper, obtained by substitution into :mod:`symbolic.model`.

Each reduction turns the tensor growth law into one scalar equation

.. math:: \\frac{1}{n}\\,\\frac{d\\log|G|}{dt} = \\mu^* + \\chi\\, h(|G|) + \\hat c

where ``n`` is the number of growing directions: ``n = 3`` for isotropic growth (no mechanics,
homogeneous sphere) and ``n = 1`` for the uniaxially growing bar.

Time convention (docs/design.md, point 3)
------------------------------------
Taking the trace of the tensor law for isotropic growth ``G = |G|^{1/3} 1`` gives
``d|G|/dt / |G| = 3 (mu* - W + |A| p - |G| W_g')``. The paper's ``eq:growth-dynamics-no-MF``
and ``eq:homogeneous-dynamics-short`` print the right-hand side without the factor 3, which is a
rescaling of time by 3. The *per-direction* rate ``d log(gamma)/dt`` equals the printed right-hand
side exactly. This package keeps the time of the tensor law everywhere; the scalar models
therefore integrate ``d log|G|/dt = n (mu* + chi h + c_hat)``. Phase boundaries and fixed points
do not depend on ``n``; time axes do.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .model import (
    cauchy_stress,
    chi,
    detG,
    elastic_energy,
    growth_energy,
    growth_penalty_rate,
    kappa,
    mu,
)

__all__ = [
    "alpha",
    "alpha_z",
    "force",
    "pressure",
    "sphere_stretch",
    "detA",
    "Reduction",
    "no_mechanics",
    "bar",
    "sphere",
    "h_expression",
    "LoadBranch",
    "bar_branch",
    "bar_branch_lateral",
    "sphere_branch",
]

#: lateral elastic stretch of the bar
alpha = sp.Symbol("alpha", positive=True)
#: axial elastic stretch of the bar
alpha_z = sp.Symbol("alpha_z", positive=True)
#: external force on the bar, ``F_ext`` (negative compresses)
force = sp.Symbol("F", real=True)
#: external pressure on the sphere, ``p_ext`` (negative compresses; ``T = p_ext 1`` on the boundary)
pressure = sp.Symbol("p", real=True)
#: isotropic elastic stretch of the homogeneous sphere, ``a = |A|^{1/3}``
sphere_stretch = sp.Symbol("a", positive=True)
#: elastic volume ratio ``|A|``
detA = sp.Symbol("J", positive=True)


@dataclass(frozen=True)
class Reduction:
    """A reduced scalar model.

    Attributes
    ----------
    name : ``"none"``, ``"bar"`` or ``"sphere"``.
    directions : number of growing directions ``n`` (see the module docstring).
    rate : the per-direction growth rate ``d log(gamma)/dt`` as derived from the tensor law, with
        the load balance used to replace the stress by the load.
    h : the coefficient of ``chi`` in ``rate`` (a function of ``|G|`` only).
    c_hat : ``rate - mu - chi h``; independent of ``|G|`` (a function of the stretches and load).
    balance : the load-balance equations (each ``== 0``) that fix the elastic stretches.
    """

    name: str
    directions: int
    rate: sp.Expr
    h: sp.Expr
    c_hat: sp.Expr
    balance: tuple[sp.Expr, ...]

    @property
    def log_growth_rate(self) -> sp.Expr:
        """``d log|G| / dt = n * rate`` (trace of the tensor law)."""
        return self.directions * self.rate


def _split(rate: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Split a reduced rate into ``h`` (coefficient of chi) and ``c_hat`` (the rest minus mu)."""
    expanded = sp.expand(rate)
    h = sp.simplify(sp.diff(expanded, chi))
    c_hat = sp.simplify(expanded - mu - chi * h)
    return h, c_hat


def no_mechanics() -> Reduction:
    """No mechanical feedback (``G = 0``, ``kappa = 0``), isotropic ``S* = mu 1``.

    Per direction: ``mu - W_g - |G| W_g'`` (``eq:growth-dynamics-no-MF``, which prints exactly this
    per-direction rate as ``d|G|/dt / |G|``; see the module docstring for the factor 3).
    """
    rate = mu - growth_energy(detG) - growth_penalty_rate(detG)
    h, c_hat = _split(rate)
    return Reduction("none", 3, rate, h, c_hat, ())


def bar() -> Reduction:
    """Uniaxially growing bar, ``A = diag(alpha, alpha, alpha_z)``, ``G = diag(1, 1, gamma_z)``.

    Load balance ``eq:implicit-alpha-alphaZ``: ``T_x = 0`` and ``T_z = F / alpha^2`` (the force acts
    on the current cross-section ``alpha^2``). The axial growth rate is
    ``mu - S_zz - |G| W_g'`` with ``S_zz = W - |A| T_z = W - alpha_z F`` (``eq:bar-growth-law``).
    """
    stretches = (alpha, alpha, alpha_z)
    t_x, _, t_z = cauchy_stress(stretches)
    det_a = alpha**2 * alpha_z
    axial_stress = force / alpha**2  # T_z from the load, substituted into S_zz
    eshelby_zz = elastic_energy(stretches) + growth_energy(detG) - det_a * axial_stress
    rate = mu - eshelby_zz - growth_penalty_rate(detG)
    h, c_hat = _split(rate)
    return Reduction("bar", 1, rate, h, c_hat, (t_x, t_z - axial_stress))


def sphere() -> Reduction:
    """Homogeneous sphere, ``A = a 1``, ``G = |G|^{1/3} 1``, ``T = p_ext 1`` everywhere.

    Load balance ``eq:detA-positive-root``: ``T(a) = p``. Per-direction growth rate
    ``mu - W + |A| p - |G| W_g'`` (``eq:yes-MF-reduced``).
    """
    stretches = (sphere_stretch,) * 3
    t_iso = cauchy_stress(stretches)[0]
    det_a = sphere_stretch**3
    eshelby = elastic_energy(stretches) + growth_energy(detG) - det_a * pressure
    rate = mu - eshelby - growth_penalty_rate(detG)
    h, c_hat = _split(rate)
    return Reduction("sphere", 3, rate, h, c_hat, (t_iso - pressure,))


def h_expression() -> sp.Expr:
    """``h(|G|)``, the chi-coefficient of the reduced rate; the same for all three reductions."""
    return no_mechanics().h


@dataclass(frozen=True)
class LoadBranch:
    """A one-parameter description of the elastic equilibria of a reduced model.

    The load balance is solved for every stretch and the load as functions of one parameter
    (``J = |A|`` for the bar, ``a = |A|^{1/3}`` for the sphere). The physical branch is the piece
    on which ``d load / d parameter > 0`` that contains the unloaded state (parameter = 1); see
    docs/design.md, point 4.
    """

    parameter: sp.Symbol
    stretches: dict[sp.Symbol, sp.Expr]
    load: sp.Expr

    @property
    def dload(self) -> sp.Expr:
        """Derivative of the load along the branch."""
        return sp.diff(self.load, self.parameter)

    @property
    def fold_polynomial(self) -> list[sp.Expr]:
        """Coefficients (highest power first) of the numerator of ``dload``.

        Its positive real roots are the only places where the branch can fold (a limit load).
        """
        numerator, _ = sp.fraction(sp.factor(sp.together(self.dload)))
        return sp.Poly(sp.expand(numerator), self.parameter).all_coeffs()


def bar_branch() -> LoadBranch:
    """Equilibria of the loaded bar parametrised by ``J = alpha^2 alpha_z``.

    ``T_x = 0`` is linear in ``alpha^2`` once ``alpha_z = J / alpha^2``:
    ``alpha^2 = 1 + kappa J (1 - J)``; then ``F = alpha^2 T_z``.
    """
    lateral_sq = sp.Symbol("s", positive=True)
    t_x, t_z = bar().balance
    t_z = t_z + force / alpha**2  # back to the constitutive T_z
    on_branch = {alpha: sp.sqrt(lateral_sq), alpha_z: detA / lateral_sq}
    (solution,) = sp.solve(sp.simplify(t_x.subs(on_branch)), lateral_sq)
    alpha_sq = sp.expand(solution)
    axial = sp.simplify((detA / lateral_sq).subs(lateral_sq, alpha_sq))
    load = sp.simplify((lateral_sq * t_z.subs(on_branch)).subs(lateral_sq, alpha_sq))
    return LoadBranch(detA, {alpha: sp.sqrt(alpha_sq), alpha_z: axial}, load)


def sphere_branch() -> LoadBranch:
    """Equilibria of the homogeneous sphere parametrised by ``a = |A|^{1/3}``:
    ``p = T(a)`` (``eq:detA-positive-root``)."""
    (balance,) = sphere().balance
    load = sp.simplify(balance + pressure)
    return LoadBranch(sphere_stretch, {sphere_stretch: sphere_stretch}, load)


def bar_branch_lateral() -> LoadBranch:
    """Equilibria of the bar in tension parametrised by ``s = alpha^2`` in ``(0, 1]``.

    Near the tension end ``alpha -> 0`` the form ``alpha^2 = 1 + kappa J (1 - J)`` of
    :func:`bar_branch` cancels catastrophically; here ``T_x = 0`` is solved for ``J`` instead
    (the root ``J >= 1`` of a quadratic, free of cancellation for ``s <= 1``).
    """
    lateral_sq = sp.Symbol("s", positive=True)
    t_x, t_z = bar().balance
    t_z = t_z + force / alpha**2
    on_branch = {alpha: sp.sqrt(lateral_sq), alpha_z: detA / lateral_sq}
    roots = sp.solve(sp.numer(sp.together(t_x.subs(on_branch))), detA)
    (det_a,) = [r for r in roots if sp.simplify(r.subs({lateral_sq: 1, kappa: 1}) - 1) == 0]
    load = sp.simplify((lateral_sq * t_z.subs(on_branch)).subs(detA, det_a))
    return LoadBranch(lateral_sq, {alpha: sp.sqrt(lateral_sq), detA: det_a}, load)
