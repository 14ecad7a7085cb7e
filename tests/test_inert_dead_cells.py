"""Dead tissue is inert: at the resorption floor a cell's whole growth tensor freezes."""

import numpy as np
import pytest

from spheroid.model.discretization import Discretization, Grid
from spheroid.model.parameters import SpheroidParameters
from symbolic.errors import ParameterError


def _band_state(disc, offsets):
    """Cells 0.. placed at ``log|G| = log g_floor + offset`` with a strong anisotropy."""
    n = disc.n
    y = np.zeros(2 * n)
    for k, offset in enumerate(offsets):
        log_g, aniso = disc.log_floor + offset, -3.0
        y[n + k] = (log_g - aniso) / 3.0
        y[k] = y[n + k] + aniso
    return y, disc.uniform_guess(y, det_a=1e-3)


def test_growth_tensor_shape_is_frozen_in_the_lower_half_of_the_band():
    disc = Discretization(Grid(12), SpheroidParameters(sigma=0.3, mu=-1.0))
    n = disc.n
    offsets = (1e-3, 0.3, 1.5, 4.0)
    y, z = _band_state(disc, offsets)
    lin = disc.linearize(y, z)
    raw, factor, _ = disc.damping(lin)
    rates = disc.rates(lin)
    k = np.arange(len(offsets))
    assert np.all(raw[0, k] + 2 * raw[1, k] < 0)  # shrinking: damped
    assert np.all(factor[k] < 1) and np.all(factor[k] > 0)
    volumetric = rates[k] + 2 * rates[n + k]
    deviatoric = rates[k] - rates[n + k]
    np.testing.assert_allclose(volumetric, factor[k] * (raw[0, k] + 2 * raw[1, k]), rtol=1e-12)
    dev, _ = disc.deviatoric_factor(lin.log_g[k], factor[k])
    np.testing.assert_allclose(deviatoric, dev * (raw[0, k] - raw[1, k]), rtol=1e-8, atol=1e-12)
    # lower half of the band (offsets 1e-3, 0.3, 1.5 < log(100)/2): no deviatoric drift at all,
    # both rates have the sign of the volumetric one; upper half (4.0): partly damped
    assert np.all(deviatoric[:3] == 0.0)
    assert np.all(rates[:3] < 0) and np.all(rates[n:n + 3] < 0)
    assert 0.0 < dev[3] < 1.0
    # above the band nothing changes
    assert np.all(factor[len(offsets):] == 1.0)


def test_damped_jacobian_matches_finite_differences():
    disc = Discretization(Grid(10), SpheroidParameters(sigma=0.3, mu=-1.0))
    y, z = _band_state(disc, (0.2, 1.0, 2.5))
    x = disc.combine(y, z)

    def phi(xx):
        return disc.dae_residual(disc.linearize(*disc.split(xx)))[0]

    ab = disc.dae_jacobian_banded(disc.linearize(y, z))
    size, upper = x.size, disc.DAE_UPPER
    dense = np.zeros((size, size))
    for row in range(ab.shape[0]):
        offset = upper - row
        for col in range(max(0, offset), min(size, size + offset)):
            dense[col - offset, col] = ab[row, col]
    fd = np.empty((size, size))
    for j in range(size):
        step = 1e-7 * max(1.0, abs(x[j]))
        up, down = x.copy(), x.copy()
        up[j] += step
        down[j] -= step
        fd[:, j] = (phi(up) - phi(down)) / (2 * step)
    rate_rows = np.sort(np.concatenate((4 * np.arange(3), 4 * np.arange(3) + 1)))
    np.testing.assert_allclose(dense[rate_rows], fd[rate_rows], rtol=1e-5,
                               atol=1e-6 * np.max(np.abs(fd[rate_rows])))


def _rate_rows_by_fd(disc, x, cells):
    """Rate rows of ``dPhi/dx`` for ``cells``: banded analytic and central differences."""
    ab = disc.dae_jacobian_banded(disc.linearize(*disc.split(x)))
    size, upper = x.size, disc.DAE_UPPER
    dense = np.zeros((size, size))
    for row in range(ab.shape[0]):
        offset = upper - row
        for col in range(max(0, offset), min(size, size + offset)):
            dense[col - offset, col] = ab[row, col]
    fd = np.empty((size, size))
    for j in range(size):
        step = 1e-7 * max(1.0, abs(x[j]))
        up, down = x.copy(), x.copy()
        up[j] += step
        down[j] -= step
        fd[:, j] = (disc.dae_residual(disc.linearize(*disc.split(up)))[0]
                    - disc.dae_residual(disc.linearize(*disc.split(down)))[0]) / (2 * step)
    rows = np.sort(np.concatenate((4 * cells, 4 * cells + 1)))
    return dense[rows], fd[rows]


@pytest.mark.parametrize("floor", [1e-9, 1e-2])
def test_no_drift_at_the_floor(floor):
    """A shrinking cell at (or below) the floor has both rates exactly 0, and so have their
    Jacobian rows, analytically and by finite differences."""
    disc = Discretization(Grid(10), SpheroidParameters(sigma=0.3, mu=-1.0, necrotic_floor=floor))
    n = disc.n
    y, z = _band_state(disc, (0.0, -0.5, 1e-4))
    lin = disc.linearize(y, z)
    raw, _, _ = disc.damping(lin)
    assert np.all(raw[0, :3] + 2 * raw[1, :3] < 0)  # raw rates shrink them
    rates = disc.rates(lin)
    assert np.all(rates[:2] == 0.0) and np.all(rates[n:n + 2] == 0.0)
    assert np.all(np.abs(rates[[2, n + 2]]) < 1e-7 * np.max(np.abs(raw[:, 2])))
    dense, fd = _rate_rows_by_fd(disc, disc.combine(y, z), np.arange(2))
    assert np.all(dense == 0.0)
    # the smoothstep has zero slope at the floor: central differences of step h see O(h) there
    assert np.max(np.abs(fd)) < 1e-5 * max(1.0, float(np.max(np.abs(raw))))
    f_y, f_z = disc.rate_jacobians(lin)
    for cell in (0, 1):
        assert np.all(f_y[[cell, n + cell]] == 0.0) and np.all(f_z[[cell, n + cell]] == 0.0)


def test_band_jacobian_matches_finite_differences_with_a_necrotic_floor():
    disc = Discretization(Grid(10), SpheroidParameters(sigma=0.3, mu=-1.0, necrotic_floor=1e-2))
    w = disc.floor_width
    y, z = _band_state(disc, (0.1 * w, 0.4 * w, 0.7 * w))
    dense, fd = _rate_rows_by_fd(disc, disc.combine(y, z), np.arange(3))
    np.testing.assert_allclose(dense, fd, rtol=1e-5, atol=1e-6 * np.max(np.abs(fd)))


def test_necrotic_floor_parameter():
    with pytest.raises(ParameterError, match="`necrotic_floor`"):
        SpheroidParameters(necrotic_floor=0.0)
    with pytest.raises(ParameterError, match="`necrotic_floor`"):
        SpheroidParameters(necrotic_floor=0.9)
    paper = Discretization(Grid(8), SpheroidParameters())
    assert paper.log_floor == pytest.approx(np.log(1e-9))
    assert paper.floor_width == Discretization.FLOOR_WIDTH and paper.resorbed_size == 1e-6
    high = Discretization(Grid(8), SpheroidParameters(necrotic_floor=1e-2))
    # the band ends at sqrt(floor): a cell with |G| >= 0.1 is never damped
    assert np.exp(high.log_floor + high.floor_width) == pytest.approx(0.1)
    assert high.resorbed_size == pytest.approx(0.1)


@pytest.mark.parametrize("floor", [1e-9, 1e-2])
def test_compiled_damping_agrees_with_numpy(floor):
    compiled = pytest.importorskip("spheroid.kernels.compiled")
    disc = Discretization(Grid(10), SpheroidParameters(sigma=0.3, mu=-1.0, necrotic_floor=floor))
    w = disc.floor_width
    y, z = _band_state(disc, (-0.3, 0.0, 0.2 * w, 0.5 * w, 0.8 * w, 1.2 * w))
    x = disc.combine(y, z)
    lin = disc.linearize(y, z)
    phi, scale = disc.dae_residual(lin)
    ab = disc.dae_jacobian_banded(lin)
    per_cell, par = compiled.model_arrays(disc)
    n = disc.n
    work, phi_c, scale_c = np.empty((n, 12)), np.empty(4 * n), np.empty(4 * n)
    ab_c = np.empty((11, 4 * n))
    assert compiled.dae_residual(x, per_cell, par, work, phi_c, scale_c)
    assert compiled.dae_jacobian(x, per_cell, par, work, ab_c)
    assert np.all(np.abs(phi_c - phi) <= 1e-12 * (np.abs(phi) + scale))
    np.testing.assert_allclose(ab_c, ab, rtol=1e-12, atol=1e-12 * np.max(np.abs(ab)))
