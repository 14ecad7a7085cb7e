"""The detour of :func:`spheroid.solver.simulate` over a point where BDF-DAE cannot go on.

When the combined BDF-DAE stepper raises :class:`~symbolic.errors.SolverError` (its step size
collapses, as at a fold of the elastic equilibrium), ``simulate`` re-solves the equilibrium from
the last accepted state, takes a fixed number of steps with the nested BDF, and resumes with
BDF-DAE; ``run.stats.fallback_at`` records the time of the first such detour. The run must end
as it would have without one.
"""

import pytest

import spheroid.integrate.dae as dae
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic.errors import SolverError


def _kernels(name):
    if name == "numba":
        pytest.importorskip("numba")
    return name


@pytest.fixture(scope="module")
def stiff_nested():
    """``kappa = 100`` (Fig. 6 otherwise, N = 25) on the nested BDF throughout."""
    return simulate(SpheroidParameters(kappa=100), n=25, t_end=50.0, method="BDF")


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
def test_stiff_body_needs_no_detour_and_agrees_with_nested_bdf(kernels, stiff_nested):
    """At ``kappa = 100`` BDF-DAE's step size used to collapse at ``t = 8.1`` and send the run on
    a detour: after a failed Newton iteration the Jacobian was refreshed at the failed step's
    prediction and kept while the step was halved (``test_dae.py`` shows the mechanism on a toy
    problem). Refreshed after each halving, BDF-DAE steps through on its own and ends at the
    nested run's final volume to the tolerance."""
    run = simulate(SpheroidParameters(kappa=100), n=25, t_end=50.0, kernels=_kernels(kernels))
    assert run.stats.fallback_at is None
    assert run.outcome == stiff_nested.outcome == "size_control"
    assert run.t_final < 50.0
    assert run.volume_ratio[-1] == pytest.approx(stiff_nested.volume_ratio[-1], rel=run.rtol)


@pytest.mark.parametrize("kernels", ["numpy", "numba"])
def test_forced_failure_detours_and_resumes(kernels, monkeypatch):
    """A failure injected into the BDF-DAE stepper at the first step past ``t = 5`` of the
    Fig. 6 run: the fallback time is that of the last accepted state, BDF-DAE is built again
    after the detour, and the outcome and final volume are those of the undisturbed run."""
    kernels = _kernels(kernels)
    reference = simulate(n=25, kernels=kernels)
    assert reference.stats.fallback_at is None
    cls = dae.BDFDAE
    if kernels == "numba":
        from spheroid.integrate.dae_kernels import CompiledBDFDAE as cls
    original_step, original_init = cls.step, dae.BDFDAE.__init__
    failures, starts = [], []

    def step(self):
        if not failures and self.t > 5.0:
            failures.append(self.t)
            raise SolverError("injected failure")
        original_step(self)

    def init(self, *args, **kwargs):
        starts.append(args[1])  # t0
        original_init(self, *args, **kwargs)

    monkeypatch.setattr(cls, "step", step)
    monkeypatch.setattr(dae.BDFDAE, "__init__", init)
    run = simulate(n=25, kernels=kernels)
    assert run.stats.fallback_at == failures[0]
    assert len(starts) == 2 and starts[0] == 0.0 and starts[1] > failures[0]
    assert run.outcome == reference.outcome == "size_control"
    assert run.volume_ratio[-1] == pytest.approx(reference.volume_ratio[-1], rel=run.rtol)
