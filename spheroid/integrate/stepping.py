"""The contract between :func:`spheroid.solver.simulate` and its integrators.

Every integrator of the growth/equilibrium system (the combined BDF-DAE of :mod:`spheroid.integrate.dae`,
its compiled twin :mod:`spheroid.kernels.dae_compiled`, SUNDIALS IDA in :mod:`spheroid.integrate.ida`, scipy's
integrators on the nested formulation in :mod:`spheroid.solver`) is a :class:`Stepper`: the
driver calls :meth:`Stepper.step` until a terminal condition of :mod:`spheroid.integrate.outcome` holds,
and reads only the attributes listed here (as scipy's ``OdeSolver`` states its own).
"""

from __future__ import annotations

import numpy as np

__all__ = ["Stepper"]


class Stepper:
    """An integrator that advances the discrete spheroid one accepted step at a time.

    Attributes
    ----------
    t : float
        Time of the current state.
    y, z : numpy.ndarray
        Growth state ``(log gamma_R, log gamma_theta)`` per cell (length ``2n``) and its elastic
        state ``(q_1, rho_1, q_2, ...)`` (length ``2n``) at ``t``; ``E(y, z) = 0`` to the
        integrator's tolerance.
    status : str
        ``"running"``, or ``"finished"`` once ``t`` has reached the end time.
    nfev, njev, nlu, newton_iterations : int
        Residual (or right-hand-side) evaluations, Jacobian evaluations, LU factorisations and
        Newton iterations so far.
    """

    t: float
    status: str
    nfev: int = 0
    njev: int = 0
    nlu: int = 0
    newton_iterations: int = 0

    def step(self) -> None:
        """Advance by one accepted step, or raise :class:`~symbolic.errors.SolverError` if that
        is impossible (the state is then the last accepted one)."""
        raise NotImplementedError

    def observed(self) -> tuple[float, np.ndarray, np.ndarray]:
        """What the outcome test judges after a step: ``(rho_N, rates, log_g)``, the log edge
        radius, the growth rates ``(d log gamma_R/dt, d log gamma_theta/dt)`` (shape ``(2, n)``,
        ``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta``) and ``log|G|`` per cell, at
        the current state or at an iterate within the Newton tolerance of it."""
        raise NotImplementedError

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """``(y, z)``, new arrays (the driver stores them)."""
        return self.y.copy(), self.z.copy()

    def may_be_terminal(self, volume0: float, options, chi: float) -> bool:
        """``False`` only if :func:`spheroid.integrate.outcome.classify_state` certainly decides nothing at
        :meth:`observed` (with initial volume ``volume0``, thresholds ``options`` and growth
        penalty ``chi``): a cheap pre-test a compiled stepper may offer. Default ``True``."""
        return True

    @property
    def counts(self) -> tuple[int, int, int, int]:
        """``(nfev, njev, nlu, newton_iterations)``."""
        return self.nfev, self.njev, self.nlu, self.newton_iterations
