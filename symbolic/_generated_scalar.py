"""Scalar cell kernels generated from the symbolic model. DO NOT EDIT.

Written by ``python -m symbolic.codegen`` from the same expressions as
:mod:`symbolic._generated`, as scalar :mod:`math` functions returning tuples, for the
compiled kernels of :mod:`spheroid.kernels.compiled`; ``tests/test_codegen.py`` checks that this
file matches a fresh generation.
"""

# ruff: noqa
from math import exp

__all__ = ['h_logistic', 'log_slope_logistic', 'cell_values', 'cell_partials', 'cell_values_exp', 'cell_partials_exp']


def h_logistic(s, sc):
    """h(|G|) (eq:h-definition) in s = g/(1+g), sc = 1/(1+g)."""
    return 4*s*sc**2 - 1/2


def log_slope_logistic(s, sc):
    """g h'(g) in s = g/(1+g), sc = 1/(1+g); chi times it is d f / d log g."""
    return -4*s*sc**2*(3*s - 1)


def cell_values(q, b, kappa, mu, sigma):
    """T_R, T_theta and the mechanical growth rates m_R, m_theta of a cell (eq:full-sphere-gamma-R, eq:full-sphere-gamma-Theta without chi h)."""
    x0 = 4*b
    x1 = -q
    x2 = kappa*exp(q) - kappa - exp(x1)
    x3 = 2*b
    x4 = (1/2)*exp(2*q - x0)
    x5 = (1/2)*kappa
    x6 = mu + q + x5*exp(2*q) - x5 + 1/2
    return (x2 + exp(-x0 - x1), x2 + exp(x1 + x3), sigma + x4 + x6 - exp(x3), -1/2*sigma - x4 + x6,)


def cell_partials(q, b, kappa):
    """d/dq and d/db of T_R, T_theta, m_R, m_theta, in that order (they do not depend on mu and sigma)."""
    x0 = 4*b
    x1 = -q
    x2 = exp(-x0 - x1)
    x3 = kappa*exp(q) + exp(x1)
    x4 = 2*b
    x5 = exp(x1 + x4)
    x6 = exp(2*q - x0)
    x7 = kappa*exp(2*q) + 1
    x8 = 2*x6
    return (x2 + x3, -4*x2, x3 - x5, 2*x5, x6 + x7, -x8 - 2*exp(x4), -x6 + x7, x8,)


def cell_values_exp(q, det_a, hoop_sq, kappa, mu, sigma):
    """T_R, T_theta and the mechanical growth rates m_R, m_theta of a cell (eq:full-sphere-gamma-R, eq:full-sphere-gamma-Theta without chi h); in q, det_a = exp(q) and hoop_sq = exp(2 b), same values as cell_values."""
    x0 = hoop_sq**(-2)
    x1 = 1/det_a
    x2 = det_a*kappa - kappa - x1
    x3 = det_a**2
    x4 = (1/2)*x0*x3
    x5 = (1/2)*kappa
    x6 = mu + q + x3*x5 - x5 + 1/2
    return (det_a*x0 + x2, hoop_sq*x1 + x2, -hoop_sq + sigma + x4 + x6, -1/2*sigma - x4 + x6,)


def cell_partials_exp(q, det_a, hoop_sq, kappa):
    """d/dq and d/db of T_R, T_theta, m_R, m_theta, in that order (they do not depend on mu and sigma); in q, det_a = exp(q) and hoop_sq = exp(2 b), same values as cell_partials."""
    x0 = hoop_sq**(-2)
    x1 = det_a*x0
    x2 = 1/det_a
    x3 = det_a*kappa + x2
    x4 = hoop_sq*x2
    x5 = det_a**2
    x6 = x0*x5
    x7 = kappa*x5 + 1
    x8 = 2*x6
    return (x1 + x3, -4*x1, x3 - x4, 2*x4, x6 + x7, -2*hoop_sq - x8, -x6 + x7, x8,)
