"""The state of a spheroid run at a stated observation time ``T`` (finite horizon).

For ``sigma* != 0`` the long-time state of the paper's model depends on the grid without limit
(docs/numerics.md, "A well-posed anisotropy"); the state at a fixed time converges.
:func:`spheroid.solver.simulate` with ``observe_at=T`` records the time at which every cell was
resorbed; :meth:`spheroid.results.run.SpheroidRun.horizon` reads the state of this module from it.
A front from the centre that has resorbed ``k`` contiguous cells, the last two at times
``t_{k-1} < t_k``, is placed at

.. math:: R_f(T) = (k - \\tfrac12) h + h \\min\\left(1, \\frac{T - t_k}{t_k - t_{k-1}}\\right).

The resorption times, the interpolated front and resorbed fraction (``h = 1/N``, the mirror
image for a front from the edge): docs/numerics.md, "Resorption times and the interpolated
front (`spheroid/results/horizon.py`)"; measured convergence: docs/numerics.md, "Finite horizon".
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["HORIZON_STATUSES", "HorizonState", "ResorptionClock", "front_distance"]

#: what the state of :class:`HorizonState` is (see there)
HORIZON_STATUSES = ("observed", "steady", "collapse", "unbounded", "failed")


class ResorptionClock:
    """First time at which each cell's ``log|G|`` fell below ``threshold`` (``inf``: not yet).

    ``update(t, log_g)`` after every accepted step; cells below the threshold at the start are
    resorbed at the start time.
    """

    def __init__(self, t0: float, log_g0: np.ndarray, threshold: float):
        self.threshold = float(threshold)
        self.times = np.where(log_g0 < self.threshold, float(t0), np.inf)
        self._open = np.isinf(self.times)  # cells not resorbed yet
        self._t, self._log_g = float(t0), np.array(log_g0, dtype=float)

    def update(self, t: float, log_g: np.ndarray) -> None:
        """Record the cells that crossed the threshold since the last call. ``log_g`` is kept
        (not copied) for the next call: pass a new array each time."""
        new = self._open & (log_g < self.threshold)
        if new.any():
            before, after = self._log_g[new], log_g[new]
            share = np.clip((before - self.threshold) / np.maximum(before - after, 1e-300),
                            0.0, 1.0)
            self.times[new] = self._t + (t - self._t) * share
            self._open &= ~new
        self._t, self._log_g = float(t), log_g


def front_distance(times: np.ndarray, at: float) -> float:
    """How far (in initial radius) a front has run into the cells ``times`` (their resorption
    times, ordered from where the front starts; ``inf``: not resorbed) by the time ``at``, by
    the interpolation of the module docstring; 0 if the first cell is not resorbed, 1 if all
    are."""
    n = times.size
    resorbed = np.isfinite(times) & (times <= at)
    k = n if resorbed.all() else int(np.argmin(resorbed))
    if k == 0:
        return 0.0
    if k == n:
        return 1.0
    h = 1.0 / n
    share = 0.0
    if k >= 2:
        last, before = np.sort(times[:k])[-2:]
        gap = before - last  # the last interval between resorptions (sorted: before >= last)
        share = 1.0 if gap <= 0 else min(1.0, (at - before) / gap)
    return (k - 0.5 + share) * h


@dataclass(frozen=True)
class HorizonState:
    """The state of a run at the observation time ``observe_at`` (module docstring).

    Attributes
    ----------
    observe_at : the observation time ``T``.
    t : time of the state read (``T``, or the time a terminal condition stopped the run).
    status : ``"observed"`` (the run reached ``T``), ``"steady"`` (size control before ``T``: the
        state holds at ``T`` to the steady-state threshold), ``"collapse"`` (every cell resorbed
        before ``T``: fraction 1), ``"unbounded"`` (certain unbounded growth before ``T``: the
        volume at ``T`` is larger than ``volume_ratio``, the state is the one at ``t``) or
        ``"failed"`` (solver failure or step limit before ``T``: the state at ``t``).
    volume_ratio : ``V/V0`` of the state.
    resorbed_fraction : interpolated resorbed fraction of the initial volume.
    resorbed_fraction_cells : the same by whole cells (``Profiles.resorbed_fraction``).
    core_radius : interpolated initial radius of the resorbed core's outer edge (0: none).
    shell_radius : interpolated initial radius of the resorbed shell's inner edge (1: none).
    front_radius : the front of the model's sign of ``sigma*``: ``core_radius`` for
        ``sigma* >= 0``, ``shell_radius`` for ``sigma* < 0``.
    interpolated : False when the run has no resorption times (an archive written without
        them): the radii are then the cell counts'.
    """

    observe_at: float
    t: float
    status: str
    volume_ratio: float
    resorbed_fraction: float
    resorbed_fraction_cells: float
    core_radius: float
    shell_radius: float
    front_radius: float
    interpolated: bool = True

    @property
    def at_observation_time(self) -> bool:
        """Does the state stand for the body at ``T`` (``observed``, ``steady``, ``collapse``)?"""
        return self.status in ("observed", "steady", "collapse")

    def as_dict(self) -> dict:
        return asdict(self)


def horizon_state(run, observe_at: float) -> HorizonState:
    """:class:`HorizonState` of the last recorded state of ``run`` (a
    :class:`~spheroid.results.run.SpheroidRun`), observed at ``observe_at``."""
    prof = run.profiles()
    n = run.n
    dead = ~prof.living
    status = {"collapse": "collapse", "unbounded": "unbounded", "size_control": "steady"}.get(
        run.outcome, "observed" if run.status.name == "END_TIME" else "failed")
    t = float(run.t[-1])
    times = run.resorbed_at
    if times is None:  # whole cells, from the state
        times = np.where(dead, t, np.inf)
        interpolated = False
    else:
        times = np.where(dead, np.minimum(times, t), np.inf)  # the state decides what is dead
        interpolated = True
    if interpolated:  # at t: a front stands still in a steady or certainly growing body
        core = front_distance(times, t)
        shell = 1.0 - front_distance(times[::-1], t)
    k = n if dead.all() else int(np.argmin(dead))  # contiguous resorbed cells at the centre
    m = n if dead.all() else int(np.argmin(dead[::-1]))  # ... and at the edge
    if not interpolated:
        core, shell = k / n, 1.0 - m / n
    if dead.all() or core >= shell:
        core, shell, fraction = 1.0, 0.0, 1.0
    else:
        volumes = np.diff((np.arange(n + 1) / n) ** 3)
        interior = float(np.sum(volumes[k:n - m][dead[k:n - m]]))  # in neither region
        fraction = min(core ** 3 + (1.0 - shell ** 3) + interior, 1.0)
    front = core if run.params.sigma >= 0 else shell
    return HorizonState(observe_at=float(observe_at), t=t, status=status,
                        volume_ratio=float(run.volume_ratio[-1]),
                        resorbed_fraction=float(fraction),
                        resorbed_fraction_cells=prof.resorbed_fraction,
                        core_radius=float(core), shell_radius=float(shell),
                        front_radius=float(front), interpolated=interpolated)
