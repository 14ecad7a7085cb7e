"""The derived model equals the paper's printed equations, as sympy identities.

Each test builds the paper's printed expression by hand (typed from the LaTeX source, with its
equation label) and checks ``simplify(derived - printed) == 0``. Where the paper is wrong or
garbled the test states the correct form and says why.
"""

import sympy as sp

from symbolic import model, phase, reductions, spheroid_kernels
from symbolic.model import chi, detG, kappa, mu, sigma
from symbolic.reductions import alpha, alpha_z, detA, force, pressure, sphere_stretch

g = detG


def is_zero(expr) -> bool:
    return sp.simplify(expr) == 0


def test_cauchy_stress_compressible():
    """eq:Cauchy-stress-compressible: T = (B - 1)/|A| + kappa (|A| - 1) 1, for diagonal A."""
    a = sp.symbols("a1:4", positive=True)
    det_a = a[0] * a[1] * a[2]
    derived = model.cauchy_stress(a)
    for a_i, t_i in zip(a, derived):
        assert is_zero(t_i - ((a_i**2 - 1) / det_a + kappa * (det_a - 1)))


def test_cauchy_stress_with_repeated_stretch_is_not_differentiated_through_the_repeat():
    """A = diag(a, a, a): T = (a^2 - 1)/a^3 + kappa (a^3 - 1), not three times that."""
    a = sphere_stretch
    for t_i in model.cauchy_stress((a, a, a)):
        assert is_zero(t_i - ((a**2 - 1) / a**3 + kappa * (a**3 - 1)))


def test_dfdG():
    """eq:dfdG with rho_r = 1: dW/d|G| = 2 chi (|G| - 1)/(|G| + 1)^3."""
    derived = sp.diff(model.growth_energy(g), g)
    assert is_zero(derived - 2 * chi * (g - 1) / (g + 1) ** 3)


def test_growth_law_compressible_nh():
    """eq:growth-law-compressible-nH: dG/dt G^-1 = S* - S - 2 chi |G| (|G|-1)/(|G|+1)^3 1."""
    a = sp.symbols("a1:4", positive=True)
    s_star = sp.symbols("s1:4", real=True)
    rates = model.growth_rates(a, s_star, g)
    eshelby = model.eshelby_stress(a, g)
    for rate, s_i, s_star_i in zip(rates, eshelby, s_star):
        assert is_zero(rate - (s_star_i - s_i - 2 * chi * g * (g - 1) / (g + 1) ** 3))


def test_eshelby_stress_sign():
    """S = W 1 - |A| A^T T A^-T = W - |A| T for diagonal tensors (eq:Eshelby-stress-definition).

    The paper prints the non-dimensional S once as ``-W 1 + |A| T`` (section 4.2.3); the growth
    law eq:full-sphere-gamma-R, which has ``- W + |A| T_R``, needs ``S = W - |A| T``.
    """
    a = sp.symbols("a1:4", positive=True)
    det_a = a[0] * a[1] * a[2]
    for s_i, t_i in zip(model.eshelby_stress(a, g), model.cauchy_stress(a)):
        assert is_zero(s_i - (model.energy(a, g) - det_a * t_i))


def test_growth_dynamics_no_mechanical_feedback():
    """eq:growth-dynamics-no-MF is the per-direction rate; d log|G|/dt is 3 times it.

    The paper writes the left-hand side as d|G|/dt / |G|, but the trace of the tensor law for
    G = |G|^(1/3) 1 gives 3 (mu - W_g - |G| W_g') (docs/design.md, point 3): the printed equation is the
    growth rate of each stretch, or d log|G|/dt in a time rescaled by 3.
    """
    printed = mu - (g - 1) * (g * (g + 4) - 1) * chi / (2 * (g + 1) ** 3)
    reduction = reductions.no_mechanics()
    assert is_zero(reduction.rate - printed)
    assert is_zero(reduction.log_growth_rate - 3 * printed)
    # the trace of the tensor law with G = |G|^(1/3) 1 and no elasticity, computed directly
    trace = 3 * (mu - model.growth_energy(g) - g * sp.diff(model.growth_energy(g), g))
    assert is_zero(reduction.log_growth_rate - trace)


def test_h_definition():
    """eq:h-definition (and eq:h-bar-definition): h = -4/(g+1)^3 + 4/(g+1)^2 - 1/2."""
    printed = -4 / (g + 1) ** 3 + 4 / (g + 1) ** 2 - sp.Rational(1, 2)
    for reduction in (reductions.no_mechanics(), reductions.bar(), reductions.sphere()):
        assert is_zero(reduction.h - printed)


def test_bar_force_balance():
    """eq:implicit-alpha-alphaZ: T_x = 0 and T_z = F/alpha^2."""
    t_x, t_z = reductions.bar().balance
    det_a = alpha**2 * alpha_z
    printed_tx = (alpha**2 - 1) / (alpha**2 * alpha_z) + kappa * (det_a - 1)
    printed_tz = (alpha_z**2 - 1) / (alpha**2 * alpha_z) + kappa * (det_a - 1) - force / alpha**2
    assert is_zero(t_x - printed_tx)
    assert is_zero(t_z - printed_tz)


def test_bar_growth_law():
    """eq:bar-growth-law: d gamma_z/dt / gamma_z = mu - W + alpha_z F - 2 chi g (g-1)/(g+1)^3."""
    w = model.energy((alpha, alpha, alpha_z), g)
    printed = mu - w + alpha_z * force - 2 * chi * g * (g - 1) / (g + 1) ** 3
    assert is_zero(reductions.bar().rate - printed)
    assert reductions.bar().directions == 1


def test_c_bar_definition():
    """eq:c-bar-definition, and c_hat is independent of |G|."""
    printed = (-sp.Rational(1, 2) * (2 * alpha**2 + alpha_z**2 - 3)
               - kappa / 2 * (alpha**2 * alpha_z - 1) ** 2
               + sp.log(alpha**2 * alpha_z) + alpha_z * force)
    c_hat = reductions.bar().c_hat
    assert g not in c_hat.free_symbols
    assert is_zero(sp.expand_log(c_hat - printed, force=True))


def test_detA_positive_root_equation():
    """eq:detA-positive-root: p = (|A|^(2/3) - 1)/|A| + kappa (|A| - 1)."""
    (balance,) = reductions.sphere().balance
    printed = (detA ** sp.Rational(2, 3) - 1) / detA + kappa * (detA - 1) - pressure
    in_j = balance.subs(sphere_stretch, detA ** sp.Rational(1, 3))
    assert is_zero(in_j - printed)


def test_yes_mf_reduced():
    """eq:yes-MF-reduced: per-direction rate mu - W + |A| p - 2 chi g (g-1)/(g+1)^3 (see the
    factor-3 note in test_growth_dynamics_no_mechanical_feedback)."""
    a = sphere_stretch
    printed = mu - model.energy((a, a, a), g) + a**3 * pressure - 2 * chi * g * (g - 1) / (g + 1) ** 3
    assert is_zero(reductions.sphere().rate - printed)
    assert reductions.sphere().directions == 3


def test_c_definition():
    """eq:c-definition, with |A| = a^3; c_hat is independent of |G|."""
    printed = (sp.Rational(1, 2) * (-3 * detA ** sp.Rational(2, 3) + 2 * sp.log(detA) + 3)
               - kappa / 2 * (detA - 1) ** 2 + detA * pressure)
    c_hat = reductions.sphere().c_hat
    assert g not in c_hat.free_symbols
    in_j = c_hat.subs(sphere_stretch, detA ** sp.Rational(1, 3))
    assert is_zero(sp.expand_log(in_j - printed, force=True))


def test_h_extremes_are_derived():
    """h has a single positive critical point, g = 1/2, where h = 5/54; h(0) = h(inf) = -1/2."""
    assert phase.argmax_h() == sp.Rational(1, 2)
    assert phase.h_max() == sp.Rational(5, 54)
    assert phase.h_at_zero() == -sp.Rational(1, 2)
    assert phase.h_at_infinity() == -sp.Rational(1, 2)
    # h + 1/2 = 4 g/(g+1)^3 >= 0: h(0) is the infimum, and h' changes sign only at 1/2
    assert is_zero(phase.h_shifted() - 4 * g / (g + 1) ** 3)
    assert is_zero(phase.h_prime() - 4 * (1 - 2 * g) / (g + 1) ** 4)


def test_region_inequalities_and_boundaries():
    """Size control: mu + chi h(0) + c < 0 <= mu + chi h(1/2) + c.

    The paper's middle line "h(0) <= h(|G|) <= h(1/2)" is garbled (docs/design.md, point 1): it is a
    statement about h, not a condition on the parameters. The correct condition is that the
    right-hand side is negative at its infimum (g -> 0) and non-negative at its maximum (g = 1/2).
    """
    c = phase.c_hat
    regions = phase.regions()
    assert regions["collapse"] == sp.StrictLessThan(mu + 5 * chi / 54 + c, 0)
    assert regions["unbounded"] == sp.GreaterThan(mu - chi / 2 + c, 0)
    bounds = phase.boundaries()
    assert is_zero(bounds["mu_collapse"] - (-5 * chi / 54 - c))
    assert is_zero(bounds["mu_unbounded"] - (chi / 2 - c))
    # linear in chi
    for line in bounds.values():
        assert sp.diff(line, chi, 2) == 0
    # no mechanics at chi = 1: -5/54 and 1/2
    assert bounds["mu_collapse"].subs({chi: 1, c: 0}) == -sp.Rational(5, 54)
    assert bounds["mu_unbounded"].subs({chi: 1, c: 0}) == sp.Rational(1, 2)


def test_size_control_region_is_empty_at_chi_zero():
    size_control = phase.regions()["size_control"].subs(chi, 0)
    assert sp.simplify(size_control) == sp.false


def test_fixed_point_cubic_and_stability():
    """The fixed points are the roots of a cubic; stability is the sign of chi g h'(g)."""
    cubic = phase.fixed_point_cubic()
    assert cubic.degree() == 3
    # the cubic is the numerator of f over the positive denominator 2 (g+1)^3
    assert is_zero(cubic.as_expr() / (2 * (g + 1) ** 3) - phase.rate())
    slope = phase.log_slope()
    assert is_zero(slope - (-4 * chi * g * (2 * g - 1) / (g + 1) ** 4))
    # spot check: no mechanics, chi = 1, mu = 0.2 has roots on both sides of 1/2
    numeric = sp.Poly(cubic.as_expr().subs({chi: 1, mu: sp.Rational(1, 5), phase.c_hat: 0}), g)
    roots = sorted(float(r) for r in sp.real_roots(numeric) if r > 0)
    assert len(roots) == 2 and roots[0] < 0.5 < roots[1]
    signs = [float(slope.subs({chi: 1, g: r})) for r in roots]
    assert signs[0] > 0 > signs[1]  # g_minus unstable, g_plus stable


def test_logistic_forms():
    """h and g h' in s = g/(1+g), sc = 1/(1+g) equal the rational forms."""
    back = {phase.s: g / (1 + g), phase.sc: 1 / (1 + g)}
    assert is_zero(phase.h_logistic().subs(back) - phase.h())
    assert is_zero(phase.log_slope_logistic().subs(back) - g * phase.h_prime())


def test_bar_branch_satisfies_lateral_balance():
    branch = reductions.bar_branch()
    t_x, t_z = reductions.bar().balance
    on_branch = {alpha: branch.stretches[alpha], alpha_z: branch.stretches[alpha_z]}
    assert is_zero(t_x.subs(on_branch))
    assert is_zero(t_z.subs(on_branch).subs(force, branch.load))
    lateral = reductions.bar_branch_lateral()
    s = lateral.parameter
    det_a = lateral.stretches[detA]
    on_lateral = {alpha: sp.sqrt(s), alpha_z: det_a / s}
    assert is_zero(t_x.subs(on_lateral))
    assert is_zero(t_z.subs(on_lateral).subs(force, lateral.load))


def test_full_sphere_constitutive_and_balance():
    """eq:full-sphere-kinematic and eq:full-sphere-stress-balance from the model's stresses."""
    R, r, dr, g_r, g_t = sp.symbols("R r rp gamma_R gamma_theta", positive=True)
    a_r, a_t = dr / g_r, r / (R * g_t)
    t_r, t_t, _ = model.cauchy_stress((a_r, a_t, a_t))
    printed_tr = (-kappa + (kappa * r**2 / (R**2 * g_t**2 * g_r) + R**2 * g_t**2 / (r**2 * g_r)) * dr
                  - R**2 * g_t**2 * g_r / (r**2 * dr))
    assert is_zero(t_r - printed_tr)
    # dT_R/dR = 2 r'/r (T_theta - T_R)
    printed_rhs = 2 * (r**2 * g_r**2 - R**2 * g_t**2 * dr**2) / (r**3 * g_r)
    assert is_zero(2 * dr / r * (t_t - t_r) - printed_rhs)


def test_full_sphere_growth_laws():
    """eq:full-sphere-gamma-R and eq:full-sphere-gamma-Theta in the solver's variables q, b."""
    q, b = spheroid_kernels.q, spheroid_kernels.b
    a_r, a_t, _ = spheroid_kernels.stretches()
    det_a = a_r * a_t**2
    t_r, t_t = spheroid_kernels.stresses()
    w = model.energy((a_r, a_t, a_t), g)
    penalty = 2 * chi * g * (g - 1) / (g + 1) ** 3
    printed_r = sigma + mu - w + det_a * t_r - penalty
    printed_t = -sigma / 2 + mu - w + det_a * t_t - penalty
    m_r, m_t = spheroid_kernels.mechanical_rates()
    h = reductions.h_expression()
    assert is_zero(sp.expand_log(m_r + chi * h - printed_r, force=True))
    assert is_zero(sp.expand_log(m_t + chi * h - printed_t, force=True))
    # the kernels' stresses are eq:constitutive-law with alpha_R = e^(q-2b), alpha_theta = e^b
    assert is_zero(t_r - ((a_r**2 - 1) / det_a + kappa * (det_a - 1)))
    assert is_zero(t_t - ((a_t**2 - 1) / det_a + kappa * (det_a - 1)))
    assert q in t_r.free_symbols and b in t_t.free_symbols
