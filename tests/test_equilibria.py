"""Stretches of the loaded bar and sphere on the physical branch, against an independent solve.

The reference solves the paper's printed balance equations (eq:implicit-alpha-alphaZ,
eq:detA-positive-root) with mpmath at 30 digits by continuation in the load from the unloaded
state, which follows the physical branch by construction; c_hat comes from the printed
eq:c-bar-definition and eq:c-definition.
"""

import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from analysis.reduced.equilibria import bar_branch_interval, bar_equilibrium, sphere_equilibrium
from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import regions
from symbolic.errors import NoEquilibriumError, ParameterError

mp.mp.dps = 30


def reference_bar(kappa, force, steps=40):
    k = mp.mpf(kappa)

    def equations(a, az):
        det = a**2 * az
        return [(a**2 - 1) / det + k * (det - 1),
                (az**2 - 1) / det + k * (det - 1) - mp.mpf(f) / a**2]

    a, az = mp.mpf(1), mp.mpf(1)
    for f in np.linspace(0.0, force, steps + 1)[1:]:
        a, az = mp.findroot(equations, (a, az))
    det = a**2 * az
    c_hat = (-(2 * a**2 + az**2 - 3) / 2 - k / 2 * (det - 1) ** 2 + mp.log(det)
             + az * mp.mpf(force))
    return float(a), float(az), float(c_hat)


def reference_sphere(kappa, pressure, steps=40):
    k = mp.mpf(kappa)
    det = mp.mpf(1)
    for p in np.linspace(0.0, pressure, steps + 1)[1:]:
        det = mp.findroot(lambda j: (j ** (mp.mpf(2) / 3) - 1) / j + k * (j - 1) - mp.mpf(p), det)
    c_hat = ((-3 * det ** (mp.mpf(2) / 3) + 2 * mp.log(det) + 3) / 2 - k / 2 * (det - 1) ** 2
             + det * mp.mpf(pressure))
    return float(det), float(c_hat)


@pytest.mark.parametrize("kappa, force", [(1, -1), (1, 1), (0.1, -3), (10, 2), (100, -10), (0, -1)])
def test_bar_against_mpmath(kappa, force):
    state = bar_equilibrium(kappa, force)
    a, az, c_hat = reference_bar(kappa, force)
    assert state.alpha == pytest.approx(a, rel=1e-12)
    assert state.alpha_z == pytest.approx(az, rel=1e-12)
    assert ReducedModel("bar", kappa=kappa, load=force).c_hat == pytest.approx(c_hat, abs=1e-12)


@pytest.mark.parametrize("kappa, pressure", [(1, -1), (1, 0.5), (0.01, -2), (100, -10), (0, 0.2)])
def test_sphere_against_mpmath(kappa, pressure):
    state = sphere_equilibrium(kappa, pressure)
    det, c_hat = reference_sphere(kappa, pressure)
    assert state.det_a == pytest.approx(det, rel=1e-12)
    assert ReducedModel("sphere", kappa=kappa, load=pressure).c_hat == pytest.approx(c_hat, abs=1e-12)


def test_paper_v_diagrams_against_independent_computation():
    """Acceptance: the bar and the sphere at kappa = 1, load = -1 for chi = 0, 1, 5, to 1e-8."""
    chi = np.array([0.0, 1.0, 5.0])
    _, _, c_bar = reference_bar(1.0, -1.0)
    _, c_sphere = reference_sphere(1.0, -1.0)
    for model, c_ref in ((ReducedModel("bar", kappa=1, load=-1), c_bar),
                         (ReducedModel("sphere", kappa=1, load=-1), c_sphere)):
        diagram = regions(model, chi)
        np.testing.assert_allclose(diagram.mu_collapse, -5 * chi / 54 - c_ref, rtol=0, atol=1e-8)
        np.testing.assert_allclose(diagram.mu_unbounded, chi / 2 - c_ref, rtol=0, atol=1e-8)


@given(kappa=st.floats(1e-3, 1e4), force=st.floats(-1e3, 1e6))
def test_bar_branch_solves_balance_and_is_continuous_with_unloaded_state(kappa, force):
    """Physical branch: positive stretches, balance satisfied, J monotone in the load."""
    try:
        state = bar_equilibrium(kappa, force)
    except NoEquilibriumError:
        branch = bar_branch_interval(kappa)
        assert branch.lo_is_fold and force < 0
        return
    a, az = state.alpha, state.alpha_z
    assert a > 0 and az > 0
    det = a * a * az
    scale = 1 + kappa * det
    assert abs((a * a - 1) / det + kappa * (det - 1)) <= 1e-10 * scale
    assert abs(((az * az - 1) / det + kappa * (det - 1)) * a * a - force) <= 1e-10 * (scale + abs(force))
    # on the branch: the sign of J - 1 is the sign of the force (continuity with F = 0, J = 1)
    assert (det - 1) * force >= -1e-15


@given(kappa=st.floats(1e-3, 1e4), pressure=st.floats(-1e3, 1e3))
def test_sphere_branch_solves_balance(kappa, pressure):
    try:
        state = sphere_equilibrium(kappa, pressure)
    except NoEquilibriumError as exc:
        assert pressure > 0 and kappa < 4 / 729
        assert "`load`" in str(exc)
        return
    a = state.a
    residual = (a * a - 1) / a**3 + kappa * (a**3 - 1) - pressure
    assert abs(residual) <= 1e-10 * (1 + kappa * a**3 + abs(pressure) + 1 / a**3)
    assert (a - 1) * pressure >= 0


def test_sphere_tension_limit():
    """For kappa < 4/729 the physical branch ends at a fold; at kappa = 0 at a = sqrt(3)."""
    limit = 2 / (3 * math.sqrt(3))  # p(sqrt(3)) for kappa = 0
    assert sphere_equilibrium(0.0, limit * (1 - 1e-9)).a == pytest.approx(math.sqrt(3), rel=1e-4)
    with pytest.raises(NoEquilibriumError, match="limit load is 0.3849"):
        sphere_equilibrium(0.0, limit * (1 + 1e-6))
    # just above the critical kappa there is no limit
    assert sphere_equilibrium(4 / 729 * 1.01, 100.0).a > 1


def test_bar_compressive_limit_load():
    branch = bar_branch_interval(100.0)
    assert branch.lo_is_fold and 0.3 < branch.lo < 0.35
    with pytest.raises(NoEquilibriumError, match="bar"):
        bar_equilibrium(100.0, -1e4)
    assert bar_equilibrium(100.0, -1000.0).alpha_z > 0


@pytest.mark.parametrize("bad", [dict(kappa=-1.0), dict(kappa=float("nan")), dict(load=float("inf"))])
def test_bad_parameters_name_the_argument(bad):
    name = next(iter(bad))
    with pytest.raises(ParameterError, match=f"`{name}`"):
        ReducedModel("sphere", **bad)
