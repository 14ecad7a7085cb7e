"""Scalar cell kernels generated from the symbolic model. DO NOT EDIT.

Written by ``python -m symbolic.codegen`` from the same expressions as
:mod:`symbolic._generated`, as scalar :mod:`math` functions returning tuples, for the
compiled kernels of :mod:`spheroid.compiled`; ``tests/test_codegen.py`` checks that this
file matches a fresh generation.
"""

# ruff: noqa
from math import exp

__all__ = ['h_logistic', 'log_slope_logistic', 'cell_values', 'cell_partials']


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
