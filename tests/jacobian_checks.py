"""Checks of analytic Jacobians against central differences, shared by the tests of the
discretisation's model variants (``tests/test_spheroid_anisotropy.py``,
``tests/test_growth_gradient.py``)."""

import numpy as np


def central(fun, x, j, h=1e-6):
    """Central difference of ``fun`` in the coordinate ``j`` of ``x``."""
    up, down = x.copy(), x.copy()
    up[j] += h
    down[j] -= h
    return (fun(up) - fun(down)) / (2 * h)


def dense_from_band(ab, upper, size):
    """The dense matrix of band storage ``ab`` (``upper`` superdiagonals, LAPACK's layout)."""
    dense = np.zeros((size, size))
    for row_in_ab in range(ab.shape[0]):
        offset = upper - row_in_ab
        for col in range(max(0, offset), min(size, size + offset)):
            dense[col - offset, col] = ab[row_in_ab, col]
    return dense


def assert_jacobians_match_central_differences(disc, y, z):
    """``dF/dy`` and ``dF/dz`` of the rates (:meth:`Discretization.rate_jacobians`) and the
    banded ``d Phi/d x`` of the combined system (:meth:`Discretization.dae_jacobian_banded`),
    at ``(y, z)``, each against central differences to ``1e-7`` of its largest entry."""
    lin = disc.linearize(y, z)
    f_y, f_z = disc.rate_jacobians(lin)
    for analytic, fun, x in (
        (f_y, lambda yy: disc.rates(disc.linearize(yy, z)), y),
        (f_z, lambda zz: disc.rates(disc.linearize(y, zz)), z),
    ):
        numeric = np.column_stack([central(fun, x, j) for j in range(x.size)])
        np.testing.assert_allclose(analytic, numeric, atol=1e-7 * np.max(np.abs(analytic)))
    xx = disc.combine(y, z)
    phi = lambda v: disc.dae_residual(disc.linearize(*disc.split(v)))[0]  # noqa: E731
    numeric = np.column_stack([central(phi, xx, j) for j in range(xx.size)])
    dense = dense_from_band(disc.dae_jacobian_banded(lin), disc.DAE_UPPER, xx.size)
    np.testing.assert_allclose(dense, numeric, atol=1e-7 * np.max(np.abs(dense)))
