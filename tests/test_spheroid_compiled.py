"""The compiled kernels (spheroid.kernels.compiled, spheroid.kernels.dae_compiled) against the numpy reference of
spheroid.model.discretization and spheroid.integrate.dae."""

import numpy as np
import pytest

from spheroid.model.discretization import Discretization, Grid
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic.errors import ParameterError

numba = pytest.importorskip("numba")
compiled = pytest.importorskip("spheroid.kernels.compiled")


def _state(disc, rng, resorbed):
    """A random state; the first cells resorbed (``log|G|`` below the floor, in its damping band
    and just above it) when ``resorbed``."""
    n = disc.n
    y = rng.normal(0.0, 0.3, 2 * n)
    if resorbed:
        floor = disc.log_floor
        for k, log_g in enumerate((floor - 3.0, floor + 0.5, floor + 2.0, floor + 4.0, -8.0)):
            y[k], y[n + k] = log_g + 0.1, -0.05  # log|G| = lR + 2 lT
    z = disc.uniform_guess(y) + rng.normal(0.0, 0.05, 2 * n)
    return y, z


def _compiled_system(x, per_cell, par):
    """The compiled residual, its row scales and its banded Jacobian at ``x`` (each kernel
    reporting finite values)."""
    n = per_cell.shape[1]
    w, phi, scale = np.empty((n, 12)), np.empty(4 * n), np.empty(4 * n)
    ab = np.empty((11, 4 * n))
    assert compiled.dae_residual(x, per_cell, par, w, phi, scale)
    assert compiled.dae_jacobian(x, per_cell, par, w, ab)
    return phi, scale, ab


@pytest.mark.parametrize("resorbed", [False, True])
@pytest.mark.parametrize("core_radius, anisotropy", [(0.0, {}), (0.3, {}),
                                                     (0.0, {"anisotropy": "current", "ell": 0.3}),
                                                     (0.3, {"anisotropy": "current", "ell": 0.1})])
@pytest.mark.parametrize("gradient", [{}, {"growth_gradient": 0.2},
                                      {"growth_gradient": 0.05, "necrotic_floor": 1e-3}])
def test_residual_and_jacobian_agree_with_numpy(rng, resorbed, core_radius, anisotropy,
                                                gradient):
    """On random states, with cells resorbed (below the floor, in its damping band and just
    above it) and the gradient regularisation of the growth law."""
    params = SpheroidParameters(sigma=0.3, core_radius=core_radius, mu=-1.0, **anisotropy,
                                **gradient)
    disc = Discretization(Grid(12), params)
    per_cell, par = compiled.model_arrays(disc)
    damped = 0
    for _ in range(5):
        y, z = _state(disc, rng, resorbed)
        x = disc.combine(y, z)
        with np.errstate(all="ignore"):
            lin = disc.linearize(y, z)
            phi, scale = disc.dae_residual(lin)
            ab = disc.dae_jacobian_banded(lin)
            _, factor, _ = disc.damping(lin)
        damped += np.count_nonzero((factor > 0) & (factor < 1))
        phi_c, scale_c, ab_c = _compiled_system(x, per_cell, par)
        # relative to the size of the terms each row balances
        assert np.all(np.abs(phi_c - phi) <= 1e-12 * (np.abs(phi) + scale))
        np.testing.assert_allclose(scale_c, scale, rtol=1e-12)
        np.testing.assert_allclose(ab_c, ab, rtol=1e-12, atol=1e-12 * np.max(np.abs(ab)))
    if resorbed:
        assert damped > 0  # the resorption damping was exercised


def test_cells_beyond_the_linear_range_agree_with_numpy(rng):
    """A cell whose |A| (q = 160) or node radius (rho = 210, and so its outer neighbour) is
    beyond the range of the linear-space form is taken in logarithms, with the same values."""
    disc = Discretization(Grid(12), SpheroidParameters(sigma=0.3, mu=-1.0))
    per_cell, par = compiled.model_arrays(disc)
    y, z = _state(disc, rng, False)
    z[2 * 3] = 160.0
    z[2 * 7 + 1] = 210.0
    x = disc.combine(y, z)
    with np.errstate(all="ignore"):
        lin = disc.linearize(y, z)
        phi, scale = disc.dae_residual(lin)
        ab = disc.dae_jacobian_banded(lin)
    phi_c, scale_c, ab_c = _compiled_system(x, per_cell, par)
    assert np.all(np.abs(phi_c - phi) <= 1e-12 * (np.abs(phi) + scale))
    np.testing.assert_allclose(scale_c, scale, rtol=1e-12)
    # column by column, relative to the largest entry of the column
    tol = 1e-12 * np.max(np.abs(ab), axis=0)
    assert np.all(np.abs(ab_c - ab) <= tol)


def test_band_lu_matches_lapack(rng):
    from scipy.linalg import solve_banded

    size, kl, ku = 40, 4, 5
    ab = rng.normal(size=(kl + ku + 1, size))
    ab[ku] += 0.1  # weak diagonal: pivoting happens
    lu = np.zeros((2 * kl + ku + 1, size))
    lu[kl:] = ab
    piv = np.zeros(size, dtype=np.int64)
    assert compiled.band_factor(lu, piv, kl, ku) == 0
    b = rng.normal(size=size)
    x = b.copy()
    compiled.band_solve(lu, piv, kl, ku, x)
    np.testing.assert_allclose(x, solve_banded((kl, ku), ab, b), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("size", [43, 12])
@pytest.mark.parametrize("pivoting", [False, True])
def test_column_band_lu_matches_lapack(rng, pivoting, size):
    """The BDF-DAE's LU in column-major band storage (bandwidths fixed to LOWER, UPPER) against
    LAPACK, with and without row exchanges, on an odd size (the short last columns) and on one
    too small for the solve's unrolled loops."""
    from scipy.linalg import solve_banded

    kl, ku = compiled.LOWER, compiled.UPPER
    ab = rng.normal(size=(kl + ku + 1, size))
    ab[ku] += 0.1 if pivoting else 20.0
    lut = np.zeros((size, compiled.BAND_ROWS))
    lut[:, kl:] = ab.T
    piv = np.zeros(size, dtype=np.int64)
    assert compiled.band_factor_columns(lut, piv) == 0
    assert np.any(piv != np.arange(size)) == pivoting
    b = rng.normal(size=size)
    x = b.copy()
    compiled.band_solve_columns(lut, piv, x)
    np.testing.assert_allclose(x, solve_banded((kl, ku), ab, b), rtol=1e-10, atol=1e-12)
    singular = np.zeros((size, compiled.BAND_ROWS))
    singular[:, kl:] = ab.T
    singular[5, kl:] = 0.0  # column 5 is zero
    assert compiled.band_factor_columns(singular, piv) == 6


def test_block_exponential_matches_math_exp(rng):
    """The vectorised exponential of the residual within an ulp or so of math.exp over the
    range it is used in (|x| <= 700), including exact powers of two and the ends."""
    import math

    x = np.concatenate((rng.uniform(-700.0, 700.0, 20000), rng.uniform(-1.0, 1.0, 2000),
                        [0.0, -700.0, 700.0, math.log(2.0), -math.log(2.0), 1e-300]))
    v = x.copy()
    compiled._exp_block(v)
    reference = np.array([math.exp(t) for t in x])
    np.testing.assert_allclose(v, reference, rtol=5e-16, atol=0.0)


def test_kinematic_residual_series_matches_the_logarithm():
    """The kinematic residual near a solution (its series in t = outer / r^3 - 1, |t| < 1e-2)
    and away from one (the logarithm) against rho - log(outer) / 3."""
    import math

    for rho in (-4.0, -0.3, 0.0, 1.5):
        r = math.exp(rho)
        for t in (-0.5, -1.1e-2, -9e-3, -1e-6, 0.0, 3e-9, 1e-4, 9.9e-3, 0.02, 3.0):
            outer = r**3 * (1.0 + t)
            expected = rho - math.log(outer) / 3.0
            assert abs(compiled._kinematic(rho, r, outer) - expected) <= 4e-16 * (1.0 + abs(rho))


def test_compiled_run_matches_numpy_run():
    params = SpheroidParameters()
    runs = [simulate(params, n=12, t_end=60.0, kernels=k) for k in ("numpy", "numba")]
    reference, fast = (r.as_dict() for r in runs)
    assert runs[0].stats.steps == runs[1].stats.steps
    for key in ("hoop_stress_edge",):
        assert fast[key] == pytest.approx(reference[key], rel=1e-9)
    assert runs[1].volume_ratio[-1] == pytest.approx(runs[0].volume_ratio[-1], rel=1e-9)
    assert runs[1].outcome == runs[0].outcome


def test_kernels_argument_is_checked():
    with pytest.raises(ParameterError, match="`kernels`"):
        simulate(n=8, t_end=1.0, kernels="fortran")
    with pytest.raises(ParameterError, match="`kernels`"):
        simulate(n=8, t_end=1.0, method="RK45", kernels="numba")


def test_ida_matches_bdf_dae():
    pytest.importorskip("sksundae")
    params = SpheroidParameters()
    runs = [simulate(params, n=12, t_end=60.0, method=m) for m in ("BDF-DAE", "IDA")]
    assert runs[1].volume_ratio[-1] == pytest.approx(runs[0].volume_ratio[-1], rel=1e-5)
    assert runs[1].outcome == runs[0].outcome


def test_banded_nested_solve_matches_dense_jacobian(rng):
    """The banded iteration matrix of the nested BDF detour solves ``(I - c dF/dy) v = b`` with
    the dense implicit-function Jacobian ``F_y - F_z E_z^{-1} E_y``."""
    from spheroid.solver import GrowthSystem, _BandedIdentity, _BandedNested

    disc = Discretization(Grid(16), SpheroidParameters())
    system = GrowthSystem(disc)
    y = 0.05 * rng.standard_normal(32)
    dense = system.jac(0.0, y)
    nested = _BandedNested(system)
    c = 0.3
    factors = nested.lu(_BandedIdentity() - c * nested.jac(0.0, y))
    b = rng.standard_normal(32)
    expected = np.linalg.solve(np.eye(32) - c * dense, b)
    np.testing.assert_allclose(nested.solve_lu(factors, b), expected, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("mu, sigma, chi, load", [(4.5, 0.49, 10.0, 0.0), (0.5, 0.15, 6.5, -1.0)])
def test_necrotic_radius_from_the_compiled_residual_equals_the_profiles(monkeypatch, mu, sigma,
                                                                         chi, load):
    """The necrotic core over time from the compiled rates, all records at once, is the
    reference computed profile by profile (a core that grows, and one that fills the body)."""
    import spheroid.results.run as result

    run = simulate(SpheroidParameters(mu=mu, sigma=sigma, chi=chi, load=load), n=25, t_end=5.0,
                   kernels="numba")
    fast = run.necrotic_radius()
    monkeypatch.setattr(result, "_compiled_residual", lambda: None)
    reference = run.necrotic_radius()
    assert np.count_nonzero(reference) > 10
    np.testing.assert_allclose(fast, reference, rtol=1e-10, atol=1e-12)
