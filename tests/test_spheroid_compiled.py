"""The one definition of the physics (spheroid.kernels.assembly) compiled by numba against the
same source run uncompiled by Python (NUMBA_DISABLE_JIT=1, one subprocess for all states), its
fast linear-space cell form against its logarithmic form, the banded LU against LAPACK, and the
compiled BDF step (spheroid.kernels.dae_compiled) against the Python stepper
(spheroid.integrate.dae)."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from spheroid.model.discretization import Discretization, Grid
from spheroid.model.layout import LOWER, UPPER, TABLE_COLUMNS, WORK_COLUMNS
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic.errors import ParameterError

numba = pytest.importorskip("numba")
from spheroid.kernels import assembly, banded  # noqa: E402

#: the model variants the comparisons cover
VARIANTS = [dict(core_radius=c, **a, **g)
            for c, a in [(0.0, {}), (0.3, {}), (0.0, {"anisotropy": "current", "ell": 0.3}),
                         (0.3, {"anisotropy": "current", "ell": 0.1})]
            for g in [{}, {"growth_gradient": 0.2},
                      {"growth_gradient": 0.05, "necrotic_floor": 1e-3}]]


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


def _evaluate(x, per_cell, par):
    """Residual, row scales, banded Jacobian and per-cell table at ``x`` (each finite)."""
    n = per_cell.shape[1]
    w, phi, scale = np.empty((n, WORK_COLUMNS)), np.empty(4 * n), np.empty(4 * n)
    ab, table = np.empty((LOWER + UPPER + 1, 4 * n)), np.empty((n, TABLE_COLUMNS))
    assert assembly.dae_residual(x, per_cell, par, w, phi, scale)
    assert assembly.dae_jacobian(x, per_cell, par, w, ab)
    assert assembly.cell_table(x, per_cell, par, table)
    return phi, scale, ab, table


_UNCOMPILED = """
import json, sys
import numpy as np
from spheroid.kernels import assembly
from spheroid.model.layout import LOWER, TABLE_COLUMNS, UPPER, WORK_COLUMNS
cases = json.load(sys.stdin)
out = []
for x, per_cell, par in cases:
    x, per_cell, par = np.array(x), np.array(per_cell), np.array(par)
    n = per_cell.shape[1]
    w, phi, scale = np.empty((n, WORK_COLUMNS)), np.empty(4 * n), np.empty(4 * n)
    ab, table = np.empty((LOWER + UPPER + 1, 4 * n)), np.empty((n, TABLE_COLUMNS))
    assembly.dae_residual(x, per_cell, par, w, phi, scale)
    assembly.dae_jacobian(x, per_cell, par, w, ab)
    assembly.cell_table(x, per_cell, par, table)
    out.append([a.tolist() for a in (phi, scale, ab, table)])
print(json.dumps(out))
"""


@pytest.fixture(scope="module")
def states():
    """States of every model variant, with and without resorbed cells, and the uncompiled
    evaluation of each."""
    rng = np.random.default_rng(20261218)
    cases = []
    for variant in VARIANTS:
        disc = Discretization(Grid(12), SpheroidParameters(sigma=0.3, mu=-1.0, **variant))
        for resorbed in (False, True):
            for _ in range(2):
                y, z = _state(disc, rng, resorbed)
                cases.append((disc, disc.combine(y, z)))
    payload = json.dumps([[x.tolist(), d.arrays[0].tolist(), d.arrays[1].tolist()]
                          for d, x in cases])
    done = subprocess.run([sys.executable, "-c", _UNCOMPILED], input=payload, text=True,
                          capture_output=True, timeout=600,
                          env=dict(os.environ, NUMBA_DISABLE_JIT="1"))
    assert done.returncode == 0, done.stderr[-2000:]
    reference = [[np.array(a) for a in r] for r in json.loads(done.stdout)]
    return cases, reference


def test_compiled_kernels_agree_with_the_same_code_uncompiled(states):
    """Residual, scales, Jacobian and table, to 1e-12 of the terms each row balances."""
    damped = 0
    for (disc, x), (phi, scale, ab, table) in zip(*states):
        phi_c, scale_c, ab_c, table_c = _evaluate(x, *disc.arrays)
        assert np.all(np.abs(phi_c - phi) <= 1e-12 * (np.abs(phi) + scale))
        np.testing.assert_allclose(scale_c, scale, rtol=1e-12)
        np.testing.assert_allclose(ab_c, ab, rtol=1e-12, atol=1e-12 * np.max(np.abs(ab)))
        np.testing.assert_allclose(table_c, table, rtol=1e-12, atol=1e-12)
        damped += np.count_nonzero((table[:, 15] > 0) & (table[:, 15] < 1))
    assert damped > 0  # the resorption damping was exercised


def _log_form(disc, x):
    """Per cell, ``(b, U, r_k^2, kinematic residual, T_R, T_theta, m_R, m_theta, theta, phi)``
    from the logarithmic form of the cell (:func:`assembly._cell_in_logs`)."""
    per_cell, par = disc.arrays
    n, rho_in, out = disc.n, -math.inf, []
    for k in range(n):
        l_r, l_t, q, rho = x[4 * k: 4 * k + 4]
        log_v = q + l_r + 2.0 * l_t + per_cell[0, k]
        out.append(assembly._cell_in_logs(l_t, q, rho_in, rho, log_v, per_cell[1, k],
                                          per_cell[2, k], par[0], par[1], par[6]))
        rho_in = rho
    return np.array(out)


@pytest.mark.parametrize("variant", VARIANTS[:4], ids=str)
def test_the_linear_space_cell_form_agrees_with_the_logarithmic_form(rng, variant):
    """The fast form (four exponentials a cell, products and quotients) against the form in
    logarithms that it falls back to beyond its range: the same cell values to 1e-12."""
    disc = Discretization(Grid(12), SpheroidParameters(sigma=0.3, mu=-1.0, **variant))
    for _ in range(3):
        x = disc.combine(*_state(disc, rng, False))
        table = _evaluate(x, *disc.arrays)[3]
        # the table's b, U, r^2, kinematic, T_R, T_theta, m_R, m_theta, theta, phi
        fast = table[:, [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]]
        np.testing.assert_allclose(fast, _log_form(disc, x), rtol=1e-12, atol=1e-13)


def test_cells_beyond_the_linear_range_are_taken_in_logarithms(rng):
    """A cell whose |A| (q = 160) or node radius (rho = 210, and so its outer neighbour) is
    beyond the range of the linear-space form: finite values, those of the logarithmic form."""
    disc = Discretization(Grid(12), SpheroidParameters(sigma=0.3, mu=-1.0))
    y, z = _state(disc, rng, False)
    z[2 * 3] = 160.0
    z[2 * 7 + 1] = 210.0
    x = disc.combine(y, z)
    phi, scale, ab, table = _evaluate(x, *disc.arrays)
    logs = _log_form(disc, x)
    for k in (3, 7, 8):
        np.testing.assert_allclose(table[k, [5, 6, 7, 8]], logs[k, 4:8], rtol=1e-12)


def test_band_lu_matches_lapack(rng):
    from scipy.linalg import solve_banded

    size, kl, ku = 40, 4, 5
    ab = rng.normal(size=(kl + ku + 1, size))
    ab[ku] += 0.1  # weak diagonal: pivoting happens
    lu = np.zeros((2 * kl + ku + 1, size))
    lu[kl:] = ab
    piv = np.zeros(size, dtype=np.int64)
    assert banded.band_factor(lu, piv, kl, ku) == 0
    b = rng.normal(size=size)
    x = b.copy()
    banded.band_solve(lu, piv, kl, ku, x)
    np.testing.assert_allclose(x, solve_banded((kl, ku), ab, b), rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("size", [43, 12])
@pytest.mark.parametrize("pivoting", [False, True])
def test_column_band_lu_matches_lapack(rng, pivoting, size):
    """The BDF-DAE's LU in column-major band storage (bandwidths fixed to LOWER, UPPER) against
    LAPACK, with and without row exchanges, on an odd size (the short last columns) and on one
    too small for the solve's unrolled loops."""
    from scipy.linalg import solve_banded

    from spheroid.model.layout import LOWER as kl, UPPER as ku
    ab = rng.normal(size=(kl + ku + 1, size))
    ab[ku] += 0.1 if pivoting else 20.0
    lut = np.zeros((size, banded.BAND_ROWS))
    lut[:, kl:] = ab.T
    piv = np.zeros(size, dtype=np.int64)
    assert banded.band_factor_columns(lut, piv) == 0
    assert np.any(piv != np.arange(size)) == pivoting
    b = rng.normal(size=size)
    x = b.copy()
    banded.band_solve_columns(lut, piv, x)
    np.testing.assert_allclose(x, solve_banded((kl, ku), ab, b), rtol=1e-10, atol=1e-12)
    singular = np.zeros((size, banded.BAND_ROWS))
    singular[:, kl:] = ab.T
    singular[5, kl:] = 0.0  # column 5 is zero
    assert banded.band_factor_columns(singular, piv) == 6


def test_block_exponential_matches_math_exp(rng):
    """The vectorised exponential of the residual within an ulp or so of math.exp over the
    range it is used in (|x| <= 700), including exact powers of two and the ends."""
    import math

    x = np.concatenate((rng.uniform(-700.0, 700.0, 20000), rng.uniform(-1.0, 1.0, 2000),
                        [0.0, -700.0, 700.0, math.log(2.0), -math.log(2.0), 1e-300]))
    v = x.copy()
    assembly._exp_block(v)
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
            assert abs(assembly._kinematic(rho, r, outer) - expected) <= 4e-16 * (1.0 + abs(rho))


def test_compiled_step_matches_the_python_stepper():
    """The compiled BDF step against the Python stepper of spheroid.integrate.dae
    (``kernels="numpy"``), on the same physics kernels."""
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
    from spheroid.integrate.nested import GrowthSystem, _BandedIdentity, _BandedNested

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
def test_necrotic_radius_of_all_records_equals_the_profiles(mu, sigma, chi, load):
    """The necrotic core over time from the residual's rate rows, all records at once, is the
    one computed profile by profile (a core that grows, and one that fills the body)."""
    from spheroid.results.run import necrotic_radius

    run = simulate(SpheroidParameters(mu=mu, sigma=sigma, chi=chi, load=load), n=25, t_end=5.0,
                   kernels="numba")
    fast = run.necrotic_radius()
    reference = np.array([necrotic_radius(run.profiles(i)) for i in range(len(run.t))])
    assert np.count_nonzero(reference) > 10
    np.testing.assert_allclose(fast, reference, rtol=1e-10, atol=1e-12)
