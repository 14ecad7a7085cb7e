"""The gradient regularisation of the growth law (``growth_gradient = ell_g``): the operator
(the tensor Laplacian of ``log G``), its Jacobian terms against central differences, the
parameter, the kernels that run it, and the default that leaves the paper's model alone."""

import numpy as np
import pytest
from jacobian_checks import (
    assert_jacobians_match_central_differences,
    central,
    dense_from_band,
)

from spheroid.model.discretization import Discretization, Grid
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic.errors import ParameterError


def test_parameter_is_validated():
    assert SpheroidParameters().growth_gradient == 0.0
    assert SpheroidParameters(growth_gradient=0.05).growth_gradient == 0.05
    for bad in (-0.1, float("nan"), "0.1", 2.0):
        with pytest.raises(ParameterError, match="`growth_gradient`"):
            SpheroidParameters(growth_gradient=bad)


def test_default_adds_nothing(rng):
    disc = Discretization(Grid(12), SpheroidParameters())
    y = 0.3 * rng.standard_normal(24)
    lin = disc.linearize(y, disc.uniform_guess(y))
    assert not np.any(disc.gradient_rates(lin))
    assert not np.any(disc.gradient_jacobian())


def _operator(n, ell):
    """The regularisation's rates as a function of ``y`` alone (it does not depend on ``z``)."""
    disc = Discretization(Grid(n), SpheroidParameters(growth_gradient=ell))
    z = disc.uniform_guess(np.zeros(2 * n))
    return disc, lambda y: disc.gradient_rates(disc.linearize(y, z))


def test_operator_is_the_tensor_laplacian():
    """Uniform isotropic growth is left alone; ``log|G|`` is conserved (no flux through
    ``R = 0`` and ``R = 1``); the operator is symmetric and dissipative in the metric
    ``V0 (dlR^2 + 2 dlT^2)``; on smooth fields it tends to ``Delta lR - 4 d/R^2``,
    ``Delta lT + 2 d/R^2`` at second order away from the centre."""
    disc, op = _operator(20, 0.3)
    n = disc.n
    assert np.max(np.abs(op(np.full(2 * n, 0.7)))) < 1e-12
    rng = np.random.default_rng(3)
    y = rng.standard_normal(2 * n)
    rates = op(y)
    v0 = disc.grid.volumes
    assert abs(np.sum(v0 * (rates[:n] + 2 * rates[n:]))) < 1e-12
    metric = np.concatenate((v0, 2 * v0))
    a = metric[:, None] * disc.gradient_jacobian()
    np.testing.assert_allclose(a, a.T, atol=1e-12 * np.max(np.abs(a)))
    assert np.max(np.linalg.eigvalsh(a)) < 1e-12 * np.max(np.abs(a))
    errors = []
    for n in (20, 40, 80):
        disc, op = _operator(n, 1.0)
        R = 0.5 * (disc.grid.nodes[:-1] + disc.grid.nodes[1:])
        # lR = cos(pi R), lT = lR - R^2 sin R, compared away from the centre and the edge
        # (the edge has no flux, the fields do)
        l_r = np.cos(np.pi * R)
        d = R**2 * np.sin(R)
        l_t = l_r - d
        lap_lr = -np.pi**2 * np.cos(np.pi * R) - 2 * np.pi * np.sin(np.pi * R) / R
        # the scalar Laplacian d'' + 2 d'/R of d = R^2 sin R
        lap_d = (2 * np.sin(R) + 4 * R * np.cos(R) - R**2 * np.sin(R)
                 + 2 / R * (2 * R * np.sin(R) + R**2 * np.cos(R)))
        exact_r = lap_lr - 4 * d / R**2
        exact_t = lap_lr - lap_d + 2 * d / R**2
        rates = op(np.concatenate((l_r, l_t)))
        inside = (R > 0.2) & (R < 0.8)
        errors.append(max(np.max(np.abs(rates[:n] - exact_r)[inside]),
                          np.max(np.abs(rates[n:] - exact_t)[inside])))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.8), (errors, orders)


@pytest.mark.parametrize("anisotropy", ["paper", "current"])
def test_jacobians_match_central_differences(rng, anisotropy):
    """``dF/dy`` of the rates and the banded ``d Phi/d x`` of the combined system, with cells
    in the resorption damping band (their rates are mixed by the damping, the regularisation's
    are not)."""
    n = 10
    kw = {"ell": 0.3} if anisotropy == "current" else {}
    params = SpheroidParameters(sigma=0.4, load=-0.7, kappa=2.0, growth_gradient=0.2,
                                necrotic_floor=1e-3, anisotropy=anisotropy, **kw)
    disc = Discretization(Grid(n), params)
    y = 0.2 * rng.standard_normal(2 * n)
    y[n + 1] -= 2.6  # cells 1 and 2 in the damping band of the floor 1e-3
    y[n + 2] -= 2.9
    z = disc.uniform_guess(y, 0.8) + 0.05 * rng.standard_normal(2 * n)
    lin = disc.linearize(y, z)
    raw, factor, _ = disc.damping(lin)
    assert np.sum(factor < 1) >= 2  # the damping acts
    assert_jacobians_match_central_differences(disc, y, z)
    xx = disc.combine(y, z)
    # the compiled Jacobian against central differences of the compiled residual
    compiled = pytest.importorskip("spheroid.kernels.compiled")
    per_cell, par = compiled.model_arrays(disc)
    w, scale, band = np.empty((n, 12)), np.empty(4 * n), np.empty((11, 4 * n))

    def phi_compiled(v):
        out = np.empty(4 * n)
        assert compiled.dae_residual(v, per_cell, par, w, out, scale)
        return out

    numeric = np.column_stack([central(phi_compiled, xx, j) for j in range(xx.size)])
    assert compiled.dae_jacobian(xx, per_cell, par, w, band)
    dense = dense_from_band(band, compiled.UPPER, 4 * n)
    np.testing.assert_allclose(dense, numeric, atol=1e-7 * np.max(np.abs(dense)))


@pytest.mark.parametrize("floor", [1e-9, 1e-3])
def test_compiled_run_matches_numpy_run(floor):
    """The compiled BDF-DAE (numba's kernels; "auto" takes compiled kernels too) against the
    numpy reference: same steps, same states."""
    pytest.importorskip("numba")
    params = SpheroidParameters(mu=1.0, growth_gradient=0.1, necrotic_floor=floor)
    ref = simulate(params, n=12, t_end=40.0, kernels="numpy")
    fast = simulate(params, n=12, t_end=40.0, kernels="numba")
    assert fast.stats.steps == ref.stats.steps
    np.testing.assert_allclose(fast.y, ref.y, rtol=1e-9, atol=1e-9)
    assert fast.volume_ratio[-1] == pytest.approx(ref.volume_ratio[-1], rel=1e-9)
    assert fast.outcome == ref.outcome
    from spheroid.kernels import aot

    auto = simulate(params, n=12, t_end=40.0)
    assert "numpy" not in aot.status(), aot.status()
    np.testing.assert_allclose(auto.y, fast.y, rtol=1e-12, atol=1e-12)


def test_default_leaves_the_compiled_kernels_alone(rng):
    """``growth_gradient = 0`` is the paper's model in the compiled kernels: the parameter
    vector holds 0 and no term is added, so the residual equals, bit for bit, that of a
    regularised model at a uniform isotropic state (where the regularisation is exactly 0)."""
    compiled = pytest.importorskip("spheroid.kernels.compiled")
    n = 12
    y = np.full(2 * n, 0.3)  # lR = lT = 0.3 in every cell
    base = Discretization(Grid(n), SpheroidParameters(sigma=0.3, mu=-1.0))
    z = base.uniform_guess(y) + 0.05 * rng.standard_normal(2 * n)
    x = base.combine(y, z)
    out = []
    for ell_g in (0.0, 0.2):
        disc = Discretization(Grid(n), SpheroidParameters(sigma=0.3, mu=-1.0,
                                                          growth_gradient=ell_g))
        per_cell, par = compiled.model_arrays(disc)
        assert par[-1] == ell_g
        phi, scale = np.empty(4 * n), np.empty(4 * n)
        assert compiled.dae_residual(x, per_cell, par, np.empty((n, 12)), phi, scale)
        out.append(phi)
    np.testing.assert_array_equal(out[0], out[1])


def test_regularisation_changes_the_centre_only_slightly_when_small():
    """Fig. 6 at N = 25, a short run: ``ell_g = 0.02`` moves V/V0 by little, and the growth
    anisotropy of the central cell is pulled towards 0 (isotropic centre)."""
    base = simulate(SpheroidParameters(), n=25, t_end=20.0, kernels="numpy")
    reg = simulate(SpheroidParameters(growth_gradient=0.02), n=25, t_end=20.0)
    assert abs(reg.volume_ratio[-1] / base.volume_ratio[-1] - 1) < 1e-2
    n = 25
    aniso = lambda run: abs(run.y[-1, 0] - run.y[-1, n])  # noqa: E731
    assert aniso(reg) < aniso(base)


def test_fig6_volume_converges_at_second_order():
    """Fig. 6 with ``ell_g = 0.1`` resorbs nothing and its steady V/V0 converges at second
    order (docs/wellposed_study.md; a tight steady threshold, else it limits the differences)."""
    from spheroid.integrate.outcome import OutcomeOptions

    values = []
    for n in (25, 50, 100):
        run = simulate(SpheroidParameters(growth_gradient=0.1), n=n, t_end=500.0, rtol=1e-8,
                       outcome=OutcomeOptions(steady_rate=1e-10))
        assert run.outcome == "size_control"
        assert run.profiles().resorbed_fraction == 0.0
        values.append(run.volume_ratio[-1])
    d = np.diff(values)
    assert 3.5 < d[0] / d[1] < 4.5, values


def test_collapse_is_complete_and_dead_cells_are_inert():
    """Below the collapse line the front crosses the body and the run ends ``collapse``: no
    cell in the lower half of the damping band grows (the regularisation fades out across the
    band), so every cell counts as resorbed."""
    run = simulate(SpheroidParameters(mu=0.0, growth_gradient=0.05), n=25, t_end=200.0)
    assert run.outcome == "collapse"
    disc = Discretization(run.grid, run.params)
    lin = disc.linearize(run.y[-1], run.z[-1])
    dead = lin.log_g < disc.log_floor + 0.5 * disc.floor_width
    rates = disc.rates(lin).reshape(2, -1)
    assert np.any(dead) and not np.any(rates[:, dead] > 0)


@pytest.mark.slow
def test_aot_run_equals_jit_run(monkeypatch, tmp_path):
    """The ahead-of-time module (built afresh) runs the regularised model as numba's kernels
    do."""
    pytest.importorskip("numba")
    from spheroid.kernels import aot

    monkeypatch.setenv("SIZECONTROL_AOT", "1")
    monkeypatch.setenv("SIZECONTROL_KERNELS", str(tmp_path / "kernels"))
    monkeypatch.setattr(aot, "_state", {"module": None, "loaded_key": None, "reason": ""})
    aot.build()
    params = SpheroidParameters(mu=1.0, growth_gradient=0.1, necrotic_floor=1e-3)
    runs = {k: simulate(params, n=25, t_end=200.0, kernels=k) for k in ("aot", "numba")}
    a, j = runs["aot"], runs["numba"]
    assert aot.loaded() is not None and aot.loaded().source == "aot"
    assert a.stats.steps == j.stats.steps
    np.testing.assert_allclose(a.y, j.y, rtol=1e-12, atol=1e-12)
    assert a.outcome == j.outcome


def test_rates_are_continuous_where_a_dead_cell_turns_from_shrinking_to_growing():
    """The damping switches with the sign of a band cell's volumetric rate; the rates must not
    jump there. (A regularisation damped by that switching factor did: its deviatoric share
    jumped by ``(1 - f) g_dev``, and a crushed body whose dead cells sat at the switch took
    steps of 1e-8 until the step limit, docs/numerics.md.) ``mu*`` moves the raw rates alone,
    so a scan in it crosses the switch at a fixed state."""
    n, cell = 10, 2
    rng = np.random.default_rng(3)
    y = 0.3 * rng.standard_normal(2 * n)
    y[cell] = y[n + cell] = -1.5  # log|G| = -4.5: in the band of the floor 1e-3 (-6.9 ... -3.5)
    y[cell + 1] += 0.4  # and a neighbour that gives the regularisation a deviatoric share

    def disc_at(mu):
        return Discretization(Grid(n), SpheroidParameters(mu=mu, sigma=0.4, growth_gradient=0.3,
                                                          necrotic_floor=1e-3))

    z = disc_at(1.0).uniform_guess(y, 0.8)

    def damped(mu):  # the switch: the cell's volumetric damping factor acts
        _, factor, _ = disc_at(mu).damping(disc_at(mu).linearize(y, z))
        return factor[cell] < 1.0

    lo, hi = -20.0, 20.0
    assert damped(lo) and not damped(hi)
    for _ in range(60):  # bisection to the switch
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if damped(mid) else (lo, mid)
    disc = disc_at(lo)
    lin = disc.linearize(y, z)
    assert disc.floor_width > lin.log_g[cell] - disc.log_floor > 0  # in the band
    gradient = disc.gradient_rates(lin)
    assert abs(gradient[cell] - gradient[n + cell]) > 1e-2  # a deviatoric share that could jump
    shrinking = disc.rates(lin)
    growing = disc_at(hi).rates(disc_at(hi).linearize(y, z))
    jump = np.max(np.abs(growing - shrinking))
    assert jump < 1e-9, jump


def test_a_crushed_body_collapses_on_a_fine_grid():
    """The run that took 200000 steps of ~1e-8 at t = 10.8 (sigma* = -0.4, chi = 6, N = 200,
    below the collapse line at mu* = 0.5815) now ends ``collapse``."""
    run = simulate(SpheroidParameters(mu=0.47, chi=6.0, sigma=-0.4, growth_gradient=0.1),
                   n=200, t_end=32000.0, max_steps=40_000)
    assert run.outcome == "collapse", run.reason
    assert run.stats.steps < 20_000
