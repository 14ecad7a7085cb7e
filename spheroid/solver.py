"""Growth integration of the spheroid: method of lines with the elastic solve inside the RHS.

The ODE state is ``y = (log gamma_R, log gamma_theta)`` per cell (log-growth variables: a cell can
be resorbed, ``|G| -> 0``, or grow without bound without overflow). Every evaluation of
``dy/dt`` solves the elastic equilibrium (:mod:`spheroid.model.elastic`) warm-started from the previous
evaluation. Implicit integrators get the exact Jacobian by the implicit-function theorem,

.. math:: \\frac{dF}{dy} = F_y - F_z\\, E_z^{-1} E_y ,

with one banded factorisation and ``2N`` banded solves. The driver steps a
:class:`scipy.integrate.OdeSolver` one step at a time, checks the terminal conditions of
:mod:`spheroid.integrate.outcome` after every step, and records the state (thinned to at most
``max_records``).

Time is the time of the tensor growth law; with ``sigma* = 0`` and a uniform start the volume
follows the homogeneous-sphere ODE ``d log|G|/dt = 3 (mu + chi h + c_hat)`` exactly
(docs/design.md, point 3; ``tests/test_spheroid_dynamics.py``).
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np

from symbolic.errors import (
    ParameterError,
    SolverError,
    check_choice,
    check_instance,
    check_int,
    check_real,
    check_seed,
)

from .integrate.dae import BDFDAE
from .integrate.methods import IMPLICIT_METHODS, METHODS
from .integrate.observers import notify_run
from .integrate.options import KERNELS, RunOptions
from .integrate.outcome import OutcomeOptions, classify_state
from .integrate.output_times import STORED_VALUES_MAX, T_EVAL_MAX, OutputTimes, check_t_eval
from .integrate.progress import progress_bar
from .integrate.stepping import Stepper
from .model.discretization import Discretization, Grid
from .model.elastic import Equilibrium, EquilibriumSolver, TensionLimitPassed
from .model.initial import initial_growth
from .model.layout import LOWER, UPPER, model_arrays
from .model.limits import check_homogeneous_load
from .model.parameters import SpheroidParameters
from .results.horizon import ResorptionClock
from .results.run import RunStatus, SolverStats

__all__ = ["METHODS", "KERNELS", "GrowthSystem", "simulate", "simulate_to_outcome",
           "T_EVAL_MAX", "STORED_VALUES_MAX"]

_IMPLICIT = set(IMPLICIT_METHODS)
#: steps taken on the nested formulation after BDF-DAE meets a fold, before returning to it
_DETOUR_STEPS = 20
#: first step of that detour (scipy's own choice probes a far state whose equilibrium may fail)
_DETOUR_FIRST_STEP = 1e-4


class GrowthSystem:
    """``dy/dt = F(y)`` of the discrete spheroid, with a warm-started elastic solve.

    Attributes
    ----------
    nfev, njev : right-hand-side and Jacobian evaluations.
    solver : the elastic :class:`EquilibriumSolver` (counts Newton iterations).
    """

    def __init__(self, disc: Discretization, solver: EquilibriumSolver | None = None):
        self.disc = disc
        self.solver = solver or EquilibriumSolver(disc)
        self.nfev = 0
        self.njev = 0
        self._z: np.ndarray | None = None
        self._y: np.ndarray | None = None
        self._last: Equilibrium | None = None

    def warm_start(self, y: np.ndarray, z: np.ndarray) -> None:
        """Take ``z``, the elastic state of ``y``, as the warm start of the next solve."""
        self._z, self._y, self._last = np.array(z, dtype=float), np.array(y, dtype=float), None

    def equilibrium(self, y: np.ndarray, guess: np.ndarray | None = None) -> Equilibrium:
        """Elastic equilibrium at ``y``, warm-started from the last one computed (and returned
        as is when ``y`` is that same state); ``guess``: a first Newton start tried before it
        (:meth:`spheroid.model.elastic.EquilibriumSolver.solve`)."""
        if self._last is not None and np.array_equal(y, self._y):
            return self._last
        eq = self.solver.solve(y, self._z, self._y, guess=guess)
        self._z, self._y, self._last = eq.z, y.copy(), eq
        return eq

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        self.nfev += 1
        return self.disc.rates(self.equilibrium(y).lin)

    def jac(self, t: float, y: np.ndarray) -> np.ndarray:
        self.njev += 1
        lin = self.equilibrium(y).lin
        f_y, f_z = self.disc.rate_jacobians(lin)
        e_y = self.disc.residual_growth_jacobian(lin)
        from scipy.linalg import solve_banded

        dz_dy = solve_banded((self.disc.LOWER, self.disc.UPPER), self.disc.jacobian_banded(lin),
                             e_y, check_finite=False)
        return f_y - f_z @ dz_dy


class _BandedJacobian:
    r"""``dF/dy`` of the nested formulation kept implicit, as the banded ``dPhi/dx`` of the
    combined system at ``(y, z(y))`` (:func:`spheroid.kernels.compiled.dae_jacobian`).

    scipy's BDF only forms ``I - c J``, factorises it and solves with it. ``c J`` and
    ``I - c J`` are represented here by ``(band, c)``: by the implicit-function theorem,
    ``(I - c F_y + c F_z E_z^{-1} E_y) v = b`` is the growth part of the banded system

    .. math:: \begin{pmatrix} I - c F_y & -c F_z \\ E_y & E_z \end{pmatrix}
              \begin{pmatrix} v \\ w \end{pmatrix} = \begin{pmatrix} b \\ 0 \end{pmatrix},

    the iteration matrix of the combined BDF-DAE in the per-cell ordering (``O(N)`` to
    factorise, where the dense ``2N x 2N`` matrix costs ``O(N^3)``).
    """

    __array_ufunc__ = None  # ``ndarray - self`` and ``float * self`` come here

    def __init__(self, band: np.ndarray, c: float = 1.0):
        self.band, self.c = band, c

    def __rmul__(self, c):
        return _BandedJacobian(self.band, self.c * float(c))


class _BandedIdentity:
    """The ``I`` of scipy's ``I - c J`` for a :class:`_BandedJacobian` ``J``."""

    def __sub__(self, scaled: _BandedJacobian):
        return scaled


class _BandedNested:
    """Banded Jacobian, factorisation and solve of the nested formulation for scipy's BDF,
    evaluated with compiled kernels (:class:`spheroid.kernels.aot.Kernels`, default numba's)."""

    def __init__(self, system: GrowthSystem, kernels=None):
        from .kernels import aot

        kernels = aot.kernels("numba") if kernels is None else kernels
        self.system, self._compiled, self._factor = system, kernels, kernels.iteration_matrix
        disc = system.disc
        self._per_cell, self._par = model_arrays(disc)
        self._w = np.empty((disc.n, 12))
        self._size = 4 * disc.n

    def jac(self, t: float, y: np.ndarray) -> _BandedJacobian:
        system, compiled = self.system, self._compiled
        system.njev += 1
        eq = system.equilibrium(y)
        x = system.disc.combine(y, eq.z)
        band = np.zeros((LOWER + UPPER + 1, self._size))
        if not compiled.dae_jacobian(x, self._per_cell, self._par, self._w, band):
            raise SolverError("nested BDF: the Jacobian overflowed (a cell is stretched or "
                              "crushed beyond floating-point range)")
        return _BandedJacobian(band)

    def lu(self, matrix: _BandedJacobian):
        lu = np.zeros((2 * LOWER + UPPER + 1, self._size))
        piv = np.zeros(self._size, dtype=np.int64)
        if self._factor(matrix.band, matrix.c, lu, piv) != 0:
            raise SolverError("nested BDF: singular iteration matrix (zero pivot in the "
                              "banded LU)")
        return lu, piv

    def solve_lu(self, factors, b: np.ndarray) -> np.ndarray:
        lu, piv = factors
        n = self.system.disc.n
        rhs = np.zeros(self._size)
        rhs[0::4], rhs[1::4] = b[:n], b[n:]
        self._compiled.band_solve(lu, piv, LOWER, UPPER, rhs)
        return np.concatenate((rhs[0::4], rhs[1::4]))


class _NestedStepper(Stepper):
    """A scipy OdeSolver on the nested formulation as a :class:`~spheroid.integrate.stepping.Stepper`
    (its evaluations are counted by the :class:`GrowthSystem`). With ``banded``, compiled
    kernels (:class:`spheroid.kernels.aot.Kernels`), scipy's BDF works with the banded matrices of
    :class:`_BandedNested` in place of the dense
    ``dF/dy`` (same linear systems, so the same steps to round-off)."""

    def __init__(self, method, system: GrowthSystem, t0, y0, t_end, rtol, atol,
                 first_step=None, banded=None):
        from scipy import integrate

        kwargs = {"rtol": rtol, "atol": atol}
        if first_step is not None:  # skip scipy's probing of a far trial state
            kwargs["first_step"] = min(first_step, t_end - t0)
        kernels, banded = banded, banded is not None and method == "BDF"
        if method in _IMPLICIT:
            # a placeholder for the banded path: the real Jacobian is installed below
            kwargs["jac"] = (lambda t, y: np.zeros((y.size, y.size))) if banded else system.jac
        self.system = system
        self.solver = getattr(integrate, method)(system.rhs, t0, y0, t_end, **kwargs)
        if banded:
            nested, solver = _BandedNested(system, kernels), self.solver
            solver.jac = nested.jac
            solver.J = nested.jac(t0, solver.y)
            solver.lu, solver.solve_lu, solver.I = nested.lu, nested.solve_lu, _BandedIdentity()
        eq = system.equilibrium(y0)
        self.lin, self.z = eq.lin, eq.z

    def step(self) -> None:
        message = self.solver.step()
        if self.solver.status == "failed":
            raise SolverError(f"integrator failed at t = {self.solver.t:g}: {message}")
        eq = self.system.equilibrium(self.solver.y)
        self.lin, self.z = eq.lin, eq.z

    def observed(self):
        disc, lin = self.system.disc, self.lin
        return float(lin.rho[-1]), disc.rates(lin).reshape(2, disc.n), lin.log_g

    t = property(lambda self: self.solver.t)
    y = property(lambda self: self.solver.y)
    status = property(lambda self: self.solver.status)


def _use_compiled(kernels: str, method: str):
    """The compiled kernels the run evaluates the model with (:class:`spheroid.kernels.aot.Kernels`),
    or None for the numpy reference of :mod:`spheroid.model.discretization`."""
    check_choice("kernels", kernels, KERNELS)
    if method not in ("BDF-DAE", "IDA") or kernels == "numpy":
        if kernels in ("numba", "aot"):
            raise ParameterError(f"`kernels` = {kernels!r} needs method BDF-DAE or IDA, got "
                                 f"{method!r}")
        return None
    from .kernels import aot

    if method == "IDA" and kernels == "auto":
        kernels = "numba"  # IDA calls the residual and Jacobian from Python: numba's kernels
    try:
        return aot.kernels(kernels)
    except ImportError:
        if kernels == "numba":
            raise ParameterError("`kernels` = 'numba' needs numba (pip install sizecontrol[fast])"
                                 ) from None
        return None
    except RuntimeError as exc:
        raise ParameterError(f"`kernels` = 'aot' is not available: {exc}") from None


class _Integration:
    """The steppers of one run: the chosen method, with a detour on the nested formulation over
    a fold of the elastic equilibrium where the combined DAE integrator cannot follow it (module
    docstring of :mod:`spheroid.integrate.dae`)."""

    def __init__(self, method, compiled, system, y0, z0, t_end, rtol, atol):
        self.method, self.compiled, self.system = method, compiled, system
        self.t_end, self.rtol, self.atol = t_end, rtol, atol
        self.finished_counts = np.zeros(4, dtype=int)  # counts of steppers already replaced
        self.fallback_at = None  # time of the first fold stepped over on the nested formulation
        self.detour_steps = 0
        self.stepper = self._dae(0.0, y0, z0) if method in ("BDF-DAE", "IDA") else \
            _NestedStepper(method, system, 0.0, y0, t_end, rtol, atol)

    def _dae(self, t, y, z) -> Stepper:
        disc, kw = self.system.disc, {"rtol": self.rtol, "atol": self.atol}
        if self.method == "IDA":
            from .integrate.ida import IDAStepper
            return IDAStepper(disc, t, y, z, self.t_end, compiled=self.compiled is not None,
                              **kw)
        if self.compiled is not None:
            from .integrate.dae_kernels import CompiledBDFDAE
            return CompiledBDFDAE(disc, t, y, z, self.t_end, kernels=self.compiled, **kw)
        return BDFDAE(disc, t, y, z, self.t_end, **kw)

    def _replace(self, new: Stepper) -> None:
        self.finished_counts += self.stepper.counts
        self.stepper = new

    def step(self) -> None:
        """One accepted step; a DAE stepper that fails is replaced by the nested BDF for
        ``_DETOUR_STEPS`` steps (raises :class:`SolverError` if that fails too)."""
        stepper = self.stepper
        try:
            stepper.step()
        except SolverError as exc:
            if isinstance(stepper, _NestedStepper):
                raise
            self.fallback_at = stepper.t if self.fallback_at is None else self.fallback_at
            self.system.warm_start(stepper.y, stepper.z)
            try:
                detour = _NestedStepper("BDF", self.system, stepper.t, stepper.y, self.t_end,
                                        self.rtol, self.atol, first_step=_DETOUR_FIRST_STEP,
                                        banded=self.compiled)
            except TensionLimitPassed:
                raise
            except SolverError as detour_failure:
                raise SolverError(f"{exc}; stepping over it failed: {detour_failure}") from None
            self._replace(detour)
            self.detour_steps = _DETOUR_STEPS
            self.stepper.step()
        if self.method in ("BDF-DAE", "IDA") and isinstance(self.stepper, _NestedStepper):
            self.detour_steps -= 1
            if self.detour_steps <= 0 and self.stepper.status == "running":
                s = self.stepper
                self._replace(self._dae(s.t, s.y, s.z))

    def counts(self) -> tuple[int, int, int, int]:
        """``(nfev, njev, nlu, newton_iterations)`` of all steppers and nested evaluations."""
        total = self.finished_counts + self.stepper.counts
        system = self.system
        return (int(total[0]) + system.nfev, int(total[1]) + system.njev, int(total[2]),
                int(total[3]) + system.solver.total_iterations)


class _Records:
    """The stored states, thinned by half whenever they exceed ``max_records``."""

    def __init__(self, max_records, t, y, z):
        self.max_records = max_records
        self.t, self.y, self.z = [t], [y.copy()], [z.copy()]

    def append(self, t, y, z):
        self.t.append(t)
        self.y.append(y)
        self.z.append(z)
        if len(self.t) > self.max_records:  # keep the first and last, thin the rest by half
            keep = list(range(0, len(self.t) - 1, 2)) + [len(self.t) - 1]
            self.t = [self.t[i] for i in keep]
            self.y = [self.y[i] for i in keep]
            self.z = [self.z[i] for i in keep]


#: largest ``log(V/V0)`` a stored state may have (``V/V0`` stays below 1e304)
_LOG_VOLUME_MAX = 700.0

def simulate(params: SpheroidParameters | None = None, options: RunOptions | None = None, *,
             n: int | None = None, t_end: float | None = None, g0: float = 1.0,
             noise: float = 0.0, seed: int | None = None, y0: np.ndarray | None = None,
             z0: np.ndarray | None = None, method: str | None = None, kernels: str | None = None,
             rtol: float | None = None, atol: float | None = None, accuracy: str | None = None,
             outcome: OutcomeOptions | None = None, max_steps: int | None = None,
             max_records: int | None = None, t_eval=None, progress: bool = False,
             raise_on_failure: bool = False, observe_at: float | None = None):
    """Simulate the growing spheroid until a terminal condition or ``t_end``.

    Parameters
    ----------
    params : physical parameters (default: the paper's Fig. 6 scenario).
    options : grid, tolerances, end time, integrator, kernels and step budget
        (:class:`spheroid.integrate.options.RunOptions`, whose defaults are the package's). The keyword
        arguments ``n``, ``t_end``, ``method``, ``kernels``, ``rtol``, ``atol``, ``accuracy``
        and ``max_steps`` override its fields when given (not None).
    n : number of grid cells (``>= 8``; default from ``accuracy``).
    t_end : end time (time of the tensor growth law; default ``RunOptions.t_end``, or
        ``observe_at``).
    g0, noise, seed : initial growth (see :func:`spheroid.model.initial.initial_growth`).
    y0 : explicit initial state ``(log gamma_R, log gamma_theta)`` per cell (overrides g0/noise).
    z0 : elastic state of ``y0`` (``SpheroidRun.z[-1]`` of the run that ended there), a warm
        start for continuing a run.
    method : integrator, one of :data:`METHODS`. The default, ``"BDF-DAE"``
        (:mod:`spheroid.integrate.dae`), integrates growth and equilibrium together; ``"IDA"``
        (:mod:`spheroid.integrate.ida`, needs scikit-sundae) is SUNDIALS' DAE integrator on the same
        residual and Jacobian; the others run scipy's integrators on the nested formulation.
        Implicit methods approach a stiff steady state cleanly; an explicit method runs at its
        stability limit there and leaves rates of about ``lambda_max * rtol`` (measured ``1e-5``
        at ``rtol = 1e-6`` for ``sigma* = -0.4``), above the steady-state threshold.
    kernels : ``"auto"`` (the default: the compiled kernels, ahead-of-time from the cache of
        :mod:`spheroid.kernels.aot` (built on first use; the process then loads neither numba nor
        scipy), else numba's just-in-time ones of :mod:`spheroid.kernels.compiled`, else numpy),
        ``"aot"`` or ``"numba"`` (either of these required) or ``"numpy"`` (the reference
        implementation of :mod:`spheroid.model.discretization`). Only BDF-DAE and IDA use them; IDA
        with ``"auto"`` takes numba's. All compiled kernels give the same run.
    rtol, atol : integrator tolerances on the log-growth variables (default from ``accuracy``).
    accuracy : ``"fast"``, ``"default"`` (the default) or ``"accurate"``
        (:mod:`spheroid.integrate.presets`); explicit ``n``, ``rtol``, ``atol`` override it.
    outcome : thresholds of the terminal conditions (default: :class:`OutcomeOptions` with the
        steady-state threshold of ``accuracy`` and ``resorbed_size`` raised to the top of the
        damping band for a high ``params.necrotic_floor``).
    max_steps : step limit (the run ends ``undecided`` beyond it).
    max_records : the stored states are thinned to at most this many (default, or None: 2000).
        It applies to the accepted steps only: given together with ``t_eval``, which stores
        exactly the requested times, it is refused.
    t_eval : times at which to store the state (a strictly increasing sequence in
        ``[0, t_end]``), as scipy's ``solve_ivp`` has it; None (the default): the accepted
        steps, thinned to ``max_records``. Between two accepted steps the growth and elastic
        states are the cubic Hermite interpolants of their states and time derivatives
        (microseconds per time, no solve). At most :data:`T_EVAL_MAX` times (10^6) and
        :data:`STORED_VALUES_MAX` stored values (10^8: times x 4 ``n``) are accepted. The run
        stores only the requested times it reached: a run that ends early by a terminal
        condition stops short of the last ones, and its
        :attr:`~spheroid.results.run.SpheroidRun.t_final` is the time it ended.
    progress : draw a progress bar on stderr (rate and time left; nothing when stderr is not
        a terminal).
    raise_on_failure : raise :class:`SolverError` instead of returning an ``undecided`` run
        when the integrator or the elastic solve fails.
    observe_at : observation time ``T > 0`` of a finite-horizon run (:mod:`spheroid.results.horizon`):
        the run ends at ``T`` (``t_end`` is ``T``; an explicit ``t_end`` must equal it, and
        ``t_eval`` must end at it), or earlier at a terminal condition, and
        :meth:`~spheroid.results.run.SpheroidRun.horizon` is its state at ``T``: the resorbed
        fraction, the interpolated front and ``V/V0``. A run that reaches ``T`` is ``undecided``
        (its long-time outcome is not known) with the reason ``observation time ... reached``.

    Returns
    -------
    spheroid.results.run.SpheroidRun
    """
    call = dict(locals())  # the arguments, for the observers of spheroid.integrate.observers
    from .results.run import SpheroidRun

    params = SpheroidParameters() if params is None else params
    if not isinstance(params, SpheroidParameters):
        raise ParameterError("`params` must be a SpheroidParameters")
    check_homogeneous_load(params.kappa, params.load)
    options = RunOptions() if options is None else check_instance("options", options, RunOptions)
    options = options.updated(n=n, method=method, kernels=kernels, rtol=rtol, atol=atol,
                              accuracy=accuracy, max_steps=max_steps).resolved()
    n, rtol, atol, method = options.n, options.rtol, options.atol, options.method
    kernels, max_steps = options.kernels, options.max_steps
    grid = Grid(n)
    if observe_at is not None:
        observe_at = check_real("observe_at", observe_at, lower=0.0, lower_open=True)
        if t_end is not None and check_real("t_end", t_end) != observe_at:
            raise ParameterError(f"`observe_at` = {observe_at:g} is the end time of the run; "
                                 f"`t_end` = {t_end:g} differs (give one of them)")
        t_end = observe_at
    t_end = check_real("t_end", options.t_end if t_end is None else t_end, lower=0.0,
                       lower_open=True)
    t_eval = check_t_eval(t_eval, t_end, grid.n)
    if observe_at is not None and t_eval is not None and t_eval[-1] != observe_at:
        raise ParameterError(f"`t_eval` must end at `observe_at` = {observe_at:g} (the state "
                             f"observed), got {t_eval[-1]:g}")
    if t_eval is not None and max_records is not None:
        raise ParameterError("`max_records` thins the accepted steps and has no meaning with "
                             "`t_eval` (the requested times are stored); give one or the other")
    max_records = check_int("max_records", 2000 if max_records is None else max_records,
                            lower=2)
    check_seed("seed", seed)
    compiled = _use_compiled(kernels, method)
    disc = Discretization(grid, params)
    outcome = (OutcomeOptions(steady_rate=options.steady_rate, resorbed_size=disc.resorbed_size)
               if outcome is None else outcome)
    check_instance("outcome", outcome, OutcomeOptions)
    y0 = _initial_state(grid, y0, g0, noise, seed)

    system = GrowthSystem(disc, EquilibriumSolver(disc, kernels=compiled))
    if z0 is not None:
        try:
            z0 = np.array(z0, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(f"`z0` must be {2 * n} finite values") from None
        if z0.shape != (2 * n,) or not np.all(np.isfinite(z0)):
            raise ParameterError(f"`z0` must be {2 * n} finite values")
        system.warm_start(y0, z0)
    start = time.perf_counter()
    first = system.equilibrium(y0)
    volume0 = float(np.exp(3.0 * first.z[-1]))
    run = _Integration(method, compiled, system, y0, first.z, t_end, rtol, atol)
    records = _Records(max_records, 0.0, y0, first.z)
    output = None if t_eval is None else OutputTimes(
        GrowthSystem(disc, EquilibriumSolver(disc, kernels=compiled)), t_eval, 0.0, y0, first.z)
    clock = ResorptionClock(0.0, y0[:n] + 2 * y0[n:], math.log(outcome.resorbed_size))
    verdict_outcome, reason, status, steps = None, "", None, 0
    bar = progress_bar(total=t_end, unit="t", enabled=progress)
    while verdict_outcome is None:
        if steps >= max_steps:
            verdict_outcome, reason = "undecided", f"step limit max_steps = {max_steps} reached"
            status = RunStatus.STEP_LIMIT
            break
        try:
            run.step()
        except SolverError as exc:
            if raise_on_failure:
                bar.close()
                raise
            kind = ("tension limit passed" if isinstance(exc, TensionLimitPassed)
                    else "solver failure")
            verdict_outcome, reason = "undecided", f"{kind}: {exc}"
            status = RunStatus.SOLVER_FAILURE
            break
        steps += 1
        stepper = run.stepper
        state = stepper.state()
        if 3.0 * state[1][-1] - math.log(volume0) > _LOG_VOLUME_MAX:
            # a huge tension grows the body past the float range in one step: unbounded, and
            # the state beyond it is not stored
            verdict_outcome, status = "unbounded", RunStatus.TERMINAL
            reason = (f"volume rose above {outcome.unbounded_volume:g} V0 within one step, "
                      f"past e^{_LOG_VOLUME_MAX:g} V0 (the state there is not stored)")
            break
        clock.update(stepper.t, state[0][:n] + 2 * state[0][n:])
        if output is None:
            records.append(stepper.t, *state)
        else:
            output.after_step(stepper.t, *state)
        if stepper.may_be_terminal(volume0, outcome, params.chi):
            rho_edge, rates, log_g = stepper.observed()
            asymptotic = rates - disc.penalty(log_g) - 0.5 * params.chi  # chi h(inf) = -chi/2
            log_ratio = min(3.0 * rho_edge - math.log(volume0), _LOG_VOLUME_MAX)
            verdict = classify_state(math.exp(log_ratio), rates, log_g, asymptotic, outcome)
            verdict_outcome, reason = verdict.outcome, verdict.reason
            status = None if verdict_outcome is None else RunStatus.TERMINAL
        if verdict_outcome is None and stepper.status == "finished":
            verdict_outcome, reason = "undecided", (
                f"end time t_end = {t_end:g} reached" if observe_at is None
                else f"observation time observe_at = {t_end:g} reached")
            status = RunStatus.END_TIME
        bar.update_to(min(stepper.t, t_end))
    bar.close()
    t_stop = float(run.stepper.t) if steps else 0.0
    if output is not None:
        records = output
    nfev, njev, nlu, newton = run.counts()
    stats = SolverStats(steps, nfev, njev, newton, system.solver.solves,
                        time.perf_counter() - start, nlu, run.fallback_at)
    def states(rows):  # (m, 2n), also for m = 0 (t_eval beyond the end of the run)
        return np.array(rows, dtype=float).reshape(len(rows), 2 * grid.n)

    run = SpheroidRun(params=params, grid=grid, method=method, rtol=rtol, atol=atol,
                      outcome_options=outcome, t=np.array(records.t, dtype=float),
                      y=states(records.y), z=states(records.z), volume0=volume0,
                      outcome=verdict_outcome, reason=reason, stats=stats, status=status,
                      t_stop=t_stop, observe_at=observe_at, resorbed_at=clock.times.copy())
    notify_run(run, call)
    return run


def simulate_to_outcome(params: SpheroidParameters | None = None,
                        options: RunOptions | None = None, **keywords):
    """:func:`simulate` until the long-time outcome is decided: a run that ends ``undecided`` at
    its end time is repeated with 4x the end time, from ``options.t_end`` up to
    ``options.max_t_end`` (the rule of the phase boundaries and the convergence study). The
    last run is returned, decided or not; ``keywords`` go to :func:`simulate` (not ``t_end``
    nor ``observe_at``)."""
    for name in ("t_end", "observe_at"):
        if keywords.get(name) is not None:
            raise ParameterError(f"`{name}`: simulate_to_outcome chooses the end time itself "
                                 "(from `options.t_end` up to `options.max_t_end`)")
    options = RunOptions() if options is None else options
    t_end = options.t_end
    while True:
        run = simulate(params, replace(options, t_end=t_end), **keywords)
        if run.status != RunStatus.END_TIME or 4.0 * t_end > options.max_t_end:
            return run
        t_end *= 4.0


def _initial_state(grid: Grid, y0, g0, noise, seed) -> np.ndarray:
    if y0 is None:
        return initial_growth(grid, g0, noise, seed)
    try:
        y0 = np.array(y0, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"`y0` must be {2 * grid.n} finite log-growth values") from None
    if y0.shape != (2 * grid.n,) or not np.all(np.isfinite(y0)):
        raise ParameterError(f"`y0` must be {2 * grid.n} finite log-growth values")
    return y0
