"""The result of a spheroid run and its observables.

Profiles are cell values at the cells' volume centroids; radii are current radii. Edge values are
extrapolated linearly from the last two cells (second order for smooth fields). The *centre*
values are those of the innermost living cell (cells resorbed at the centre carry no material,
only the crushed remnant of it): for ``sigma* != 0`` the radial stress diverges at the centre
(docs/design.md, point 5), so these values depend on the grid and are reported as such, not as limits.

A *resorbed core* is the set of cells from the centre outwards whose ``|G|`` fell below
``OutcomeOptions.resorbed_size``; its initial radius says how far a collapse front ran before it
stopped (0: none). ``resorbed_fraction`` and ``resorbed_region`` describe every resorbed cell
(with ``sigma* < 0`` a front can run inwards from the edge and leave a living core). The *necrotic core* is the resorbed core together with the connected shrinking
region around it, ``d log|G|/dt < -necrotic_tol`` (paper, section 6: ``d|G|/dt < 0``; the small
tolerance keeps round-off near a steady state from counting).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from enum import IntEnum

import numpy as np

from symbolic.errors import ParameterError, check_real

from ..model.discretization import Discretization, Grid
from ..model.elastic import EquilibriumSolver
from ..model.layout import LR, LT, SLOTS, WORK_COLUMNS, combine
from .grid_dependence import grid_dependence
from ..integrate.outcome import OutcomeOptions
from ..model.parameters import SpheroidParameters

__all__ = ["RunStatus", "Profiles", "MaterialPoints", "SpheroidRun"]


class RunStatus(IntEnum):
    """Why a run stopped, as the ``status`` of scipy's ``solve_ivp`` (negative: the solver
    stopped it).

    ``SOLVER_FAILURE = -1``
        the integrator or the elastic solve failed (``outcome`` is ``undecided``; the
        ``message`` says what failed).
    ``STEP_LIMIT = -2``
        ``max_steps`` accepted steps without a decision (``undecided``).
    ``END_TIME = 0``
        ``t_end`` reached without a terminal condition (``undecided``: run longer).
    ``TERMINAL = 1``
        a terminal condition decided the outcome (``collapse``, ``size_control`` or
        ``unbounded``): ``success`` is true exactly then.
    """

    SOLVER_FAILURE = -1
    STEP_LIMIT = -2
    END_TIME = 0
    TERMINAL = 1

    @classmethod
    def of(cls, outcome: str, reason: str) -> "RunStatus":
        """The status of a run that ended with ``outcome`` for ``reason`` (the reasons
        :func:`spheroid.solver.simulate` writes)."""
        if outcome != "undecided":
            return cls.TERMINAL
        if reason.startswith("solver failure"):
            return cls.SOLVER_FAILURE
        if reason.startswith("step limit"):
            return cls.STEP_LIMIT
        return cls.END_TIME


@dataclass(frozen=True)
class SolverStats:
    """Work done by a run."""

    steps: int
    nfev: int
    njev: int
    newton_iterations: int
    elastic_solves: int
    seconds: float
    lu_factorizations: int = 0
    fallback_at: float | None = None

    @property
    def newton_per_solve(self) -> float:
        return self.newton_iterations / max(self.elastic_solves, 1)

    @property
    def newton_per_step(self) -> float:
        return self.newton_iterations / max(self.steps, 1)


@dataclass(frozen=True)
class Profiles:
    """Radial profiles of one state.

    Attributes
    ----------
    R : initial radius of the cell centroids.
    r : current radius of the cell centroids.
    r_nodes : current radius of the nodes ``R_0 = 0 ... R_N = 1``.
    t_r, t_theta : Cauchy stresses ``T_R``, ``T_theta``.
    det_a, det_g : ``|A|``, ``|G|``.
    alpha_r, alpha_theta : elastic stretches.
    growth_rate : ``d log|G| / dt``.
    load : the external pressure of this state.
    """

    R: np.ndarray
    r: np.ndarray
    r_nodes: np.ndarray
    t_r: np.ndarray
    t_theta: np.ndarray
    det_a: np.ndarray
    det_g: np.ndarray
    alpha_r: np.ndarray
    alpha_theta: np.ndarray
    growth_rate: np.ndarray
    load: float
    resorbed_size: float = 1e-6

    @property
    def living(self) -> np.ndarray:
        """Cells that still carry material (``|G| >= resorbed_size``)."""
        return self.det_g >= self.resorbed_size

    @property
    def resorbed_fraction(self) -> float:
        """Fraction of the initial (reference) volume that is resorbed, wherever it lies."""
        n = self.det_g.size
        volumes = np.diff((np.arange(n + 1) / n) ** 3)  # uniform nodes in R
        return float(np.sum(volumes[~self.living]))

    @property
    def resorbed_region(self) -> str:
        """Where the resorbed cells are: ``"none"``, ``"core"`` (contiguous from the centre),
        ``"shell"`` (contiguous to the edge), ``"all"`` or ``"mixed"``."""
        dead = ~self.living
        if not np.any(dead):
            return "none"
        if np.all(dead):
            return "all"
        k = int(np.sum(dead))
        if np.all(dead[:k]):
            return "core"
        if np.all(dead[-k:]):
            return "shell"
        return "mixed"

    @property
    def resorbed_cells(self) -> int:
        """Number of contiguous resorbed cells from the centre."""
        living = np.flatnonzero(self.living)
        return int(living[0]) if living.size else self.det_g.size

    @property
    def resorbed_core_radius(self) -> float:
        """Initial radius ``R`` of the outer edge of the resorbed core (0: no resorbed core)."""
        k = self.resorbed_cells
        if k == 0:
            return 0.0
        n = self.det_g.size
        return k / n  # nodes are uniform in R

    @property
    def hoop_stress_edge(self) -> float:
        """``T_theta`` at ``R = 1``: ``p_ext + (T_theta - T_R)`` extrapolated from the last cells."""
        d = self.t_theta - self.t_r
        slope = (d[-1] - d[-2]) / (self.R[-1] - self.R[-2])
        return float(self.load + d[-1] + slope * (1.0 - self.R[-1]))

    @property
    def _centre(self) -> int:
        return min(self.resorbed_cells, self.det_g.size - 1)

    @property
    def hoop_stress_centre(self) -> float:
        """``T_theta`` of the innermost living cell (grid-dependent when ``sigma* != 0``)."""
        return float(self.t_theta[self._centre])

    @property
    def radial_stress_centre(self) -> float:
        """``T_R`` of the innermost living cell (grid-dependent when ``sigma* != 0``)."""
        return float(self.t_r[self._centre])

    @property
    def radius(self) -> float:
        return float(self.r_nodes[-1])


@dataclass(frozen=True)
class MaterialPoints:
    """Current radius ``r[t, i]`` of material points marked at initial radius ``R[i]``."""

    R: np.ndarray
    t: np.ndarray
    r: np.ndarray
    polar: np.ndarray  # polar angle of each point, for drawing snapshots (cross-section)


@dataclass(frozen=True)
class SpheroidRun:
    """A simulated trajectory: recorded states, outcome and work statistics.

    Attributes
    ----------
    t : recorded times; ``y`` the growth state and ``z`` the elastic state at each.
    outcome : ``collapse``, ``size_control``, ``unbounded`` or ``undecided``.
    reason : why the run ended (always set); also :attr:`message`.
    volume0 : initial current volume (over ``4 pi``).
    stats : :class:`SolverStats`.
    status : :class:`RunStatus`, why the run stopped (by default from ``outcome`` and
        ``reason``); :attr:`success` is ``status == RunStatus.TERMINAL``.
    t_stop : time at which the integration stopped (by default the last recorded time; with
        ``t_eval`` the run may stop after it); also :attr:`t_final`.
    observe_at : the observation time of a finite-horizon run (``simulate(observe_at=T)``), or
        None; :meth:`horizon` reads the state there.
    resorbed_at : time at which each cell was resorbed (``inf``: not resorbed), from the
        accepted steps (:class:`spheroid.results.horizon.ResorptionClock`); None for an archive
        written without it.
    model : the :class:`~spheroid.model.discretization.Discretization` the run was computed
        with (for a run read from an archive, the one of its grid and parameters); the profiles
        and the necrotic core are its views of the recorded states.
    """

    params: SpheroidParameters
    grid: Grid
    method: str
    rtol: float
    atol: float
    outcome_options: OutcomeOptions
    t: np.ndarray
    y: np.ndarray
    z: np.ndarray
    volume0: float
    outcome: str
    reason: str
    stats: object
    status: RunStatus | None = None
    t_stop: float | None = None
    observe_at: float | None = None
    resorbed_at: np.ndarray | None = None
    model: Discretization | None = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if self.model is None:
            object.__setattr__(self, "model", Discretization(self.grid, self.params))
        status = RunStatus.of(self.outcome, self.reason) if self.status is None else self.status
        object.__setattr__(self, "status", RunStatus(status))
        if self.t_stop is None and len(self.t):
            object.__setattr__(self, "t_stop", float(self.t[-1]))

    # ------------------------------------------------------------------ basics
    def save(self, path) -> str:
        """Write the run to ``path`` (``.npz``; format in :mod:`spheroid.results.io`, with the
        provenance of :func:`spheroid.results.provenance.provenance` under ``"provenance"``); returns
        it."""
        from .io import write_archive
        from spheroid.results.provenance import provenance

        metadata = {"params": asdict(self.params), "n": self.grid.n, "method": self.method,
                    "provenance": provenance(self.params),
                    "rtol": self.rtol, "atol": self.atol,
                    "outcome_options": asdict(self.outcome_options), "volume0": self.volume0,
                    "outcome": self.outcome, "reason": self.reason, "stats": asdict(self.stats),
                    "status": int(self.status), "t_stop": self.t_stop,
                    "observe_at": self.observe_at,
                    "resorbed_at": None if self.resorbed_at is None else
                    [None if math.isinf(v) else float(v) for v in self.resorbed_at]}
        return write_archive(path, {"t": self.t, "y": self.y, "z": self.z}, metadata)

    @classmethod
    def load(cls, path) -> "SpheroidRun":
        """The run saved at ``path`` by :meth:`save` (arrays bit for bit), every field checked
        before use (:func:`spheroid.results.io.read_archive`, :func:`spheroid.results.io.check_metadata`);
        anything else is refused with one :class:`~symbolic.errors.ParameterError` naming
        ``path``."""
        from .io import check_metadata, read_archive

        arrays, meta = read_archive(path)
        check_metadata(path, arrays, meta)
        try:
            known = {f.name for f in fields(SolverStats)}
            stats = SolverStats(**{k: v for k, v in meta["stats"].items() if k in known})
            resorbed_at = meta.get("resorbed_at")
            if resorbed_at is not None:
                resorbed_at = np.array([np.inf if v is None else v for v in resorbed_at],
                                       dtype=float)
            return cls(params=SpheroidParameters(**meta["params"]), grid=Grid(meta["n"]),
                       method=meta["method"], rtol=meta["rtol"], atol=meta["atol"],
                       outcome_options=OutcomeOptions(**meta["outcome_options"]),
                       volume0=meta["volume0"], outcome=meta["outcome"], reason=meta["reason"],
                       stats=stats, status=meta.get("status"), t_stop=meta.get("t_stop"),
                       observe_at=meta.get("observe_at"), resorbed_at=resorbed_at, **arrays)
        except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as exc:
            # a ParameterError of a field's own check (`mu` out of range, say) included
            raise ParameterError(f"`path`: cannot load a run from {path} ({exc})") from None

    @property
    def success(self) -> bool:
        """Whether a terminal condition decided the outcome (``outcome != "undecided"``)."""
        return self.outcome != "undecided"

    @property
    def message(self) -> str:
        """Why the run ended (``reason``), as scipy's results say it."""
        return self.reason

    @property
    def t_final(self) -> float:
        """Time at which the integration stopped."""
        return float(self.t[-1]) if self.t_stop is None else float(self.t_stop)

    @property
    def n(self) -> int:
        return self.grid.n

    @property
    def volume_ratio(self) -> np.ndarray:
        """``V(t)/V(0)`` at every recorded time."""
        return np.exp(3.0 * self.z[:, -1]) / self.volume0

    def horizon(self, observe_at: float | None = None):
        """The finite-horizon state (:class:`spheroid.results.horizon.HorizonState`): resorbed
        fraction, interpolated front and ``V/V0`` at the observation time.

        ``observe_at`` defaults to the run's own (``simulate(observe_at=T)``), else its end
        time. Another value must not be before the last recorded state, nor after it when the
        run stopped at its end time undecided (the state there is not known); a run that a
        terminal condition decided, or that failed, is read at its last state (the state's
        ``status`` says which).
        """
        from .horizon import horizon_state

        if observe_at is None:
            observe_at = self.t_final if self.observe_at is None else self.observe_at
        observe_at = check_real("observe_at", observe_at, lower=0.0, lower_open=True)
        last = float(self.t[-1])
        if self.status == RunStatus.END_TIME and observe_at > last:
            raise ParameterError(f"`observe_at` = {observe_at:g} is after the last recorded "
                                 f"state (t = {last:g}) of a run that stopped undecided at its "
                                 "end time: its state there is not known")
        if observe_at < last:
            raise ParameterError(f"`observe_at` = {observe_at:g} is before the last recorded "
                                 f"state (t = {last:g}): simulate with observe_at to read an "
                                 "earlier state")
        return horizon_state(self, observe_at)

    def profiles(self, index: int = -1) -> Profiles:
        """Profiles of the recorded state ``index`` (default: the last)."""
        return self._profiles(self.model, self.y[index], self.z[index])

    def _profiles(self, disc: Discretization, y: np.ndarray, z: np.ndarray) -> Profiles:
        lin = disc.linearize(y, z)
        n = disc.n
        rho = lin.rho
        rho_in = np.concatenate(([-np.inf], rho[:-1]))
        r_centroid = np.exp((np.logaddexp(3 * rho_in, 3 * rho) - math.log(2.0)) / 3.0)
        rates = disc.rates(lin)
        return Profiles(
            R=disc.grid.centroids, r=r_centroid, r_nodes=np.concatenate(([0.0], np.exp(rho))),
            t_r=lin.t_r, t_theta=lin.t_theta, det_a=np.exp(lin.q), det_g=np.exp(lin.log_g),
            alpha_r=np.exp(lin.q - 2 * lin.b), alpha_theta=np.exp(lin.b),
            growth_rate=rates[:n] + 2 * rates[n:], load=disc.load,
            resorbed_size=self.outcome_options.resorbed_size)

    def unloaded(self, index: int = -1) -> Profiles:
        """The growth fields of state ``index`` re-equilibrated with ``p_ext = 0``: the residual
        stress (paper, Fig. 6D)."""
        disc = self.model.with_load(0.0)
        # the banded LU of the model's kernels (no scipy)
        eq = EquilibriumSolver(disc, kernels=disc.kernels).solve(self.y[index], self.z[index])
        return self._profiles(disc, self.y[index], eq.z)

    # ------------------------------------------------------------------ necrotic core
    def _living(self) -> np.ndarray:
        """``(m, n)``: the cells that carry material at every record (``Profiles.living``)."""
        n = self.n
        return (self.y[:, :n] + 2.0 * self.y[:, n:]
                >= math.log(self.outcome_options.resorbed_size))

    def resorbed_core_radii(self) -> np.ndarray:
        """``Profiles.resorbed_core_radius`` (initial radius of the resorbed core's outer edge, 0:
        none) at every recorded time, from the growth state alone."""
        living = self._living()
        n = self.n
        return np.where(living.any(axis=1), np.argmax(living, axis=1), n) / n

    def necrotic_radius(self, necrotic_tol: float = 1e-4) -> np.ndarray:
        """Current radius of the necrotic core at every recorded time (see the module
        docstring); 0 when the centre grows."""
        # the residual's rate rows are the growth rates, for all records at once
        disc = self.model
        n, m = self.n, len(self.t)
        x = combine(self.y, self.z)
        w, phi, scale = np.empty((n, WORK_COLUMNS)), np.empty((m, SLOTS * n)), np.empty(SLOTS * n)
        for i in range(m):
            disc.kernels.dae_residual(x[i], *disc.arrays, w, phi[i], scale)
        rho = self.z[:, 1::2]
        rho_in = np.concatenate((np.full((m, 1), -np.inf), rho[:, :-1]), axis=1)
        r = np.exp((np.logaddexp(3 * rho_in, 3 * rho) - math.log(2.0)) / 3.0)
        living = self._living()
        return _necrotic_radii(r, phi[:, LR::SLOTS] + 2 * phi[:, LT::SLOTS], living, np.exp(rho[:, -1]),
                               necrotic_tol)

    # ------------------------------------------------------------------ material points
    def material_points(self, count: int = 100, seed: int = 0) -> MaterialPoints:
        """Paths of ``count`` points placed uniformly at random in the initial ball (seeded)."""
        from .views import material_paths

        return MaterialPoints(*material_paths(self, count, seed))

    # ------------------------------------------------------------------ export
    #: fields of :meth:`to_xarray` over ``(t, cell)``: name -> (long name, units). Each name is
    #: the :class:`Profiles` attribute of the field, so profiles, the dataset and its tables
    #: (``to_dataframe()``) name a field alike; the model is non-dimensional (shear modulus 1,
    #: lengths in the initial radius, time of the growth law)
    FIELDS = {
        "r": ("current radius of the cell centroid", "initial radius"),
        "t_r": ("radial Cauchy stress T_R", "shear modulus"),
        "t_theta": ("hoop Cauchy stress T_theta", "shear modulus"),
        "det_g": ("growth |G|", "1"),
        "det_a": ("elastic volume change |A|", "1"),
        "alpha_r": ("radial elastic stretch alpha_R", "1"),
        "alpha_theta": ("hoop elastic stretch alpha_theta", "1"),
        "growth_rate": ("d log|G| / dt", "1 / time"),
    }

    def to_xarray(self):
        """The run as an :class:`xarray.Dataset` of fields over time x cell.

        Dimensions ``t`` (the recorded times) and ``cell`` (0 at the centre); coordinates
        ``t``, ``cell`` and ``R`` (initial radius of the cell centroids, over ``cell``). Data
        variables over ``(t, cell)``: the growth state ``log_gamma_r``, ``log_gamma_theta``
        and the profiles of :data:`FIELDS` (:meth:`profiles` at every recorded time, under the
        names of the :class:`Profiles` attributes: ``t_r``, ``det_g``, ...); over ``t``:
        ``volume_ratio`` and ``radius`` (the current edge radius). Every variable has
        ``long_name`` and ``units`` attributes (non-dimensional: ``units`` names the scale);
        the dataset's attributes hold the parameters (``param_mu``, ...), ``n``, ``method``,
        ``rtol``, ``atol``, ``outcome``, ``status``, ``message``, ``t_final``, ``volume0`` and
        the provenance (``sizecontrol_version``, ``model``:
        :func:`spheroid.results.provenance.provenance`).

        Needs xarray (the ``xarray`` extra); ``to_xarray().to_dataframe()`` is the tidy table
        and ``to_netcdf(path)`` a netCDF file.

        Raises
        ------
        ImportError
            if xarray is not installed (the message says how to install it).
        """
        from .views import to_xarray

        return to_xarray(self)

    # ------------------------------------------------------------------ summaries
    def __repr__(self) -> str:
        """A few lines: parameters, model, grid, outcome and size (not the arrays)."""
        from spheroid.results.display import run_text

        return run_text(self)

    def _repr_html_(self) -> str:
        """The summary as a small HTML table (Jupyter)."""
        from spheroid.results.display import run_html

        return run_html(self)

    def as_dict(self) -> dict:
        """The JSON form of ``sizecontrol simulate`` (docs/design.md); a finite-horizon run
        (``observe_at``) has its :meth:`horizon` state under ``"horizon"`` too."""
        final = self.profiles()
        unloaded = self.unloaded()
        data = {
            "outcome": self.outcome,
            "t_final": self.t_final,
            "volume_ratio": float(self.volume_ratio[-1]),
            "hoop_stress_edge": final.hoop_stress_edge,
            "radial_stress_centre": final.radial_stress_centre,
            "unloaded": {"hoop_stress_edge": unloaded.hoop_stress_edge,
                         "hoop_stress_centre": unloaded.hoop_stress_centre},
            "necrotic_core_max_radius": float(np.max(self.necrotic_radius())),
            "resorbed_core_radius": final.resorbed_core_radius,
            "resorbed_cells": final.resorbed_cells,
            "resorbed_fraction": final.resorbed_fraction,
            "resorbed_region": final.resorbed_region,
            "n": self.n,
            "seconds": self.stats.seconds,
            "reason": self.reason,
            "not_grid_converged": grid_dependence(self.params, n=self.n, outcome=self.outcome,
                                                  resorbed_cells=final.resorbed_cells),
        }
        if self.observe_at is not None:
            data["horizon"] = self.horizon().as_dict()
        return data

    def plot(self, axes=None, *, snapshots: int = 5):
        """Four panels as in the paper's Fig. 6: volume, ``|G|`` and ``|A|``, stresses, unloaded
        stresses.

        The profiles are drawn at ``snapshots`` recorded times spaced logarithmically
        (:func:`spheroid.results.views.snapshot_indices`), not at equal times: the transient of the
        first time unit shows as well as the final state.
        The figure's title names the parameters and the model
        (:func:`spheroid.results.provenance.model_label`). Returns the array of Axes.
        """
        from .views import plot

        return plot(self, axes, snapshots)


def necrotic_radius(p: Profiles, necrotic_tol: float = 1e-4) -> float:
    """Outer current radius of the necrotic core of one state: the resorbed core and the connected
    region around it where ``d log|G|/dt < -necrotic_tol``; 0 if the centre grows."""
    return _necrotic_radius(p.r, p.growth_rate, p.living, p.radius, necrotic_tol)


def _necrotic_radius(r, growth_rate, living, radius: float, necrotic_tol: float) -> float:
    """:func:`necrotic_radius` from the cell centroids' radii ``r``, the volume growth rates and
    the living cells of one state, and the body's radius."""
    necrotic = ~living | (growth_rate < -necrotic_tol)
    if not necrotic[0]:
        return 0.0
    outside = np.flatnonzero(~necrotic)
    if outside.size == 0:
        return radius
    k = int(outside[0])
    # interpolate where the rate crosses -necrotic_tol between the last necrotic cell and the next
    r0, r1 = r[k - 1], r[k]
    f0, f1 = growth_rate[k - 1] + necrotic_tol, growth_rate[k] + necrotic_tol
    if not living[k - 1] or f1 == f0:
        return float(r1 if not living[k - 1] else r0)
    return float(r0 + (r1 - r0) * np.clip(-f0 / (f1 - f0), 0.0, 1.0))


def _necrotic_radii(r, growth_rate, living, radius, necrotic_tol: float) -> np.ndarray:
    """:func:`_necrotic_radius` of every row (record) of the 2-D arrays at once."""
    necrotic = ~living | (growth_rate < -necrotic_tol)
    rows = np.arange(len(r))
    k = np.argmax(~necrotic, axis=1)  # the first cell outside the core (0 if there is none)
    out = np.where(necrotic.all(axis=1), radius, 0.0)
    inside = necrotic[:, 0] & ~necrotic.all(axis=1)
    i, k = rows[inside], k[inside]
    r0, r1 = r[i, k - 1], r[i, k]
    f0, f1 = growth_rate[i, k - 1] + necrotic_tol, growth_rate[i, k] + necrotic_tol
    dead = ~living[i, k - 1]
    flat = f1 == f0
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing = r0 + (r1 - r0) * np.clip(-f0 / np.where(flat, 1.0, f1 - f0), 0.0, 1.0)
    out[i] = np.where(dead, r1, np.where(flat, r0, crossing))
    return out
