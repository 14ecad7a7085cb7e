"""The BDF-DAE integrator of :mod:`spheroid.integrate.dae` on small semi-explicit index-1 systems with
known solutions: accuracy against the tolerance, the order of that dependence, step-size and
order control, a nonlinear algebraic constraint, and a fold of the constraint.

The systems are :class:`~spheroid.integrate.dae.DAEProblem` subclasses, so the integrator runs through
exactly the code the spheroid runs through. With error-per-step control the local error of a
BDF step of order ``q`` is ``O(h^(q+1))``, so the step count grows like ``rtol^(-1/(q+1))`` and
the global error like ``rtol^(q/(q+1))`` (tolerance proportionality, slope just below 1 in a
log-log fit).
"""

import math

import numpy as np
import pytest

from spheroid.integrate.dae import BDFDAE, MAX_ORDER, DAEProblem, SpheroidDAE
from spheroid.model.discretization import Discretization, Grid
from spheroid.model.initial import initial_growth
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import GrowthSystem
from symbolic.errors import SolverError

RTOLS = 10.0 ** -np.arange(3, 10)  # 1e-3 ... 1e-9, atol = 1e-3 rtol


def banded(dense: np.ndarray, lower: int, upper: int) -> np.ndarray:
    """LAPACK band storage ``ab[upper + i - j, j] = a[i, j]`` of a dense matrix."""
    size = dense.shape[0]
    ab = np.zeros((lower + upper + 1, size))
    for i in range(size):
        for j in range(max(0, i - lower), min(size, i + upper + 1)):
            ab[upper + i - j, j] = dense[i, j]
    return ab


class RotatingDecay(DAEProblem):
    """A linear DAE whose differential part is a decaying rotation:

    .. math:: y_1' = -\\tfrac12 y_1 - 2 y_2, \\quad y_2' = y_1 - \\tfrac32 y_2 + z,
              \\quad 0 = z - (y_1 + y_2),

    so ``y' = [[-1/2, -2], [2, -1/2]] y``, ``y(t) = e^{-t/2} R(2t) y(0)``, ``z = y_1 + y_2``.
    """

    size, lower, upper = 3, 2, 2
    differential = np.array([True, True, False])
    matrix = np.array([[-0.5, -2.0, 0.0], [1.0, -1.5, 1.0], [-1.0, -1.0, 1.0]])

    def residual(self, x):
        return self.matrix @ x

    def jacobian_banded(self, x):
        return banded(self.matrix, self.lower, self.upper)

    @staticmethod
    def exact(t, y0):
        c, s = math.cos(2.0 * t), math.sin(2.0 * t)
        y = math.exp(-0.5 * t) * np.array([c * y0[0] - s * y0[1], s * y0[0] + c * y0[1]])
        return y, np.array([y[0] + y[1]])


class Decay(DAEProblem):
    """``y' = -2k y + z``, ``0 = z - k y``: ``y = y0 e^{-kt}``, ``z = k y``."""

    size, lower, upper = 2, 1, 1
    differential = np.array([True, False])

    def __init__(self, k):
        self.k = k

    def residual(self, x):
        return np.array([-2.0 * self.k * x[0] + x[1], x[1] - self.k * x[0]])

    def jacobian_banded(self, x):
        return banded(np.array([[-2.0 * self.k, 1.0], [-self.k, 1.0]]), 1, 1)


class Quadratic(DAEProblem):
    """A nonlinear algebraic constraint: ``y' = -z``, ``0 = z - y^2``, so
    ``y = y0 / (1 + y0 t)``, ``z = y^2`` and ``z' = -2 y^3``."""

    size, lower, upper = 2, 1, 1
    differential = np.array([True, False])

    def residual(self, x):
        return np.array([-x[1], x[1] - x[0] ** 2])

    def jacobian_banded(self, x):
        return banded(np.array([[0.0, -1.0], [-2.0 * x[0], 1.0]]), 1, 1)


class Fold(DAEProblem):
    """``y' = -1``, ``0 = z^2 - y`` from ``(1, 1)``: ``z = sqrt(1 - t)`` ends at a fold at
    ``t = 1`` (``dg/dz = 2z = 0``); beyond it the constraint has no real solution."""

    size, lower, upper = 2, 1, 1
    differential = np.array([True, False])

    def residual(self, x):
        return np.array([-1.0, x[1] ** 2 - x[0]])

    def jacobian_banded(self, x):
        return banded(np.array([[0.0, 0.0], [-1.0, 2.0 * x[1]]]), 1, 1)


def integrate(problem, y0, z0, t_end, rtol, atol=None):
    """Run to ``t_end``; returns the stepper, the first step size, and per accepted step its
    end time and the BDF order it used."""
    atol = 1e-3 * rtol if atol is None else atol
    stepper = BDFDAE(problem, 0.0, np.asarray(y0, float), np.asarray(z0, float), t_end,
                     rtol=rtol, atol=atol)
    first_step, times, orders = stepper.h, [], []
    while stepper.status == "running":
        orders.append(stepper.order)
        stepper.step()
        times.append(stepper.t)
    return stepper, first_step, np.array(times), np.array(orders)


@pytest.fixture(scope="module")
def rotation_runs():
    y0 = np.array([1.0, 0.0])
    runs = [integrate(RotatingDecay(), y0, [1.0], 2.0, rtol) for rtol in RTOLS]
    errors = []
    for stepper, *_ in runs:
        y, z = RotatingDecay.exact(stepper.t, y0)
        errors.append(max(np.max(np.abs(stepper.y - y)), np.max(np.abs(stepper.z - z))))
    return runs, np.array(errors)


# ---------------------------------------------------------------------- accuracy and order
def test_linear_dae_error_is_a_small_multiple_of_rtol(rotation_runs):
    runs, errors = rotation_runs
    for (stepper, *_), rtol, err in zip(runs, RTOLS, errors):
        assert stepper.t == 2.0 and stepper.status == "finished"
        assert err < 20.0 * rtol, f"rtol {rtol:.0e}: error {err:.2e}"


def test_linear_dae_error_follows_rtol_with_slope_near_one(rotation_runs):
    _, errors = rotation_runs
    slope = np.polyfit(np.log(RTOLS), np.log(errors), 1)[0]
    # measured 0.83; orders 4-5 give q/(q+1) = 0.80-0.83
    assert 0.7 < slope < 1.05


# ---------------------------------------------------------------------- step-size control
def test_step_count_grows_like_rtol_to_minus_one_over_order_plus_one(rotation_runs):
    """Past the start-up (``t > 1``, where the order has settled) the step count follows
    ``rtol^(-1/(q+1))`` for the mean order ``q`` used there."""
    runs, _ = rotation_runs
    assert np.all(np.diff([len(times) for _, _, times, _ in runs]) > 0)
    late = [times > 1.0 for _, _, times, _ in runs]
    steps = np.array([np.count_nonzero(m) for m in late])
    order = np.mean([np.mean(orders[m]) for (*_, orders), m in zip(runs, late)])
    slope = np.polyfit(np.log(RTOLS), np.log(steps), 1)[0]
    # measured -0.159 at mean order 4.97 (-1/(q+1) = -0.168)
    assert order > 4.5
    assert slope == pytest.approx(-1.0 / (order + 1.0), abs=0.02)


@pytest.mark.parametrize("k", [0.1, 1.0, 10.0, 1000.0])
def test_first_step_adapts_to_the_rate_and_the_tolerance(k):
    """The first step tried is ``0.01 |y| / |y'|`` in the scaled norm, ``0.01 / k`` for a decay
    at rate ``k``. At order 1 its local error ``(k h)^2 / 2`` exceeds ``rtol = 1e-6``, so it is
    rejected and shrunk to ``k h`` just below ``sqrt(2 rtol)``; the steps then grow by two orders
    of magnitude on the smooth solution."""
    rtol = 1e-6
    stepper, first_step, times, _ = integrate(Decay(k), [1.0], [k], 5.0 / k, rtol)
    assert first_step == pytest.approx(0.01 / k, rel=1e-12)
    accepted = times[0]
    assert 0.5 * math.sqrt(2 * rtol) < k * accepted < math.sqrt(2 * rtol)  # measured 0.84
    assert np.max(np.diff(times)) > 50 * accepted
    assert abs(stepper.y[0] - math.exp(-5.0)) < 20 * (1e-9 + rtol)  # global error, |y| <= 1
    assert len(times) < 80


def test_first_step_limits():
    """Capped at the interval; ``1e-6`` from a state at rest (nothing to scale by)."""
    assert integrate(Decay(1.0), [1.0], [1.0], 1e-3, 1e-6)[1] == 1e-3
    assert integrate(Decay(1.0), [0.0], [0.0], 1.0, 1e-6)[1] == 1e-6


# ---------------------------------------------------------------------- index-1, nonlinear
@pytest.mark.parametrize("rtol", [1e-4, 1e-6, 1e-8])
def test_nonlinear_constraint_y_and_z_to_tolerance(rtol):
    y0, t_end = 2.0, 5.0
    stepper, *_ = integrate(Quadratic(), [y0], [y0**2], t_end, rtol)
    y = y0 / (1.0 + y0 * t_end)
    # measured up to 9.9 rtol for y and 20 rtol for z = y^2 (twice y's relative error)
    assert stepper.y[0] == pytest.approx(y, rel=20 * rtol)
    assert stepper.z[0] == pytest.approx(y**2, rel=40 * rtol)


def test_nonlinear_constraint_consistent_start_and_path():
    """The initial derivative solves ``dg/dy y' + dg/dz z' = 0`` (``z'(0) = -2 y0^3``), and
    every accepted state satisfies the constraint to the Newton tolerance."""
    y0 = 2.0
    stepper = BDFDAE(Quadratic(), 0.0, np.array([y0]), np.array([y0**2]), 5.0,
                     rtol=1e-6, atol=1e-9)
    xdot = stepper.differences[1] / stepper.h
    np.testing.assert_allclose(xdot, [-y0**2, -2.0 * y0**3], rtol=1e-14)
    while stepper.status == "running":
        stepper.step()
        y, z = stepper.y[0], stepper.z[0]
        assert abs(z - y**2) < 1e-6 * z


# ---------------------------------------------------------------------- order control
def test_order_rises_above_one_on_a_smooth_problem(rotation_runs):
    runs, _ = rotation_runs
    for (*_, orders), rtol in zip(runs, RTOLS):
        assert orders[0] == 1
        assert max(orders) >= (4 if rtol <= 1e-6 else 3)
        assert max(orders) <= MAX_ORDER


# ---------------------------------------------------------------------- failure at a fold
def test_fold_is_followed_up_to_the_fold_then_raises_and_keeps_the_last_state():
    """After a Newton failure the Jacobian is taken again at each halved step: the algebraic rows
    of the iteration matrix do not tend to I as h -> 0, so a Jacobian kept from the failed step
    stopped this problem at t = 0.22, far from its fold at t = 1. The stepper then stops with a
    SolverError at the fold and keeps the last accepted state, on the constraint to atol."""
    stepper = BDFDAE(Fold(), 0.0, np.array([1.0]), np.array([1.0]), 2.0, rtol=1e-6, atol=1e-9)
    with pytest.raises(SolverError, match="step size fell below"):
        while stepper.status == "running":
            stepper.step()
    assert 0.999 < stepper.t < 1.0
    assert stepper.z[0] == pytest.approx(math.sqrt(1.0 - stepper.t), abs=1e-9)


# ---------------------------------------------------------------------- the contract
def test_default_combine_split_follow_the_mask():
    problem = RotatingDecay()
    x = problem.combine(np.array([1.0, 2.0]), np.array([3.0]))
    np.testing.assert_array_equal(x, [1.0, 2.0, 3.0])
    y, z = problem.split(x)
    np.testing.assert_array_equal(y, [1.0, 2.0])
    np.testing.assert_array_equal(z, [3.0])
    with pytest.raises(NotImplementedError):
        BDFDAE(problem, 0.0, y, z, 1.0).observed()


def test_wrong_state_size_is_an_error():
    with pytest.raises(ValueError, match="unknowns"):
        BDFDAE(RotatingDecay(), 0.0, np.array([1.0, 0.0]), np.array([1.0, 2.0]), 1.0)


def test_a_discretization_is_wrapped_as_spheroid_dae():
    disc = Discretization(Grid(8), SpheroidParameters())
    y = initial_growth(disc.grid, 1.0, 0.0, None)
    z = GrowthSystem(disc).equilibrium(y).z
    problem = SpheroidDAE(disc)
    assert problem.size == 32 and (problem.lower, problem.upper) == (5, 5)
    np.testing.assert_array_equal(np.flatnonzero(problem.differential) % 4 < 2,
                                  np.ones(16, dtype=bool))
    for part, expected in zip(problem.split(problem.combine(y, z)), (y, z)):
        np.testing.assert_array_equal(part, expected)
    wrapped, explicit = (BDFDAE(p, 0.0, y, z, 1.0) for p in (disc, problem))
    assert isinstance(wrapped.problem, SpheroidDAE) and wrapped.disc is disc
    wrapped.step()
    explicit.step()
    assert wrapped.t == explicit.t and wrapped.h == explicit.h
    np.testing.assert_array_equal(wrapped.x, explicit.x)
