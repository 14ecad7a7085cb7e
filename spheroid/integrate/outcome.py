"""Long-time outcome of a spheroid run, decided by terminal conditions checked after every step.

* ``collapse``: every cell is resorbed (``|G| < resorbed_size`` and not growing), or the state
  passes the steady test of ``size_control`` below with every cell below ``resorbed_size``
  (cells whose volume still creeps up slower than the steady test can see count as living for
  the first rule: in the gradient-regularised model a crushed body balanced such dead cells for
  ever, and its "steady state" had a volume of about 1e-10 V0, docs/wellposed_study.md), or, if
  ``collapse_volume > 0``, the volume fell below ``collapse_volume`` times the initial volume.
  A volume threshold is off by default because it cannot separate collapse from a *partial*
  collapse: with ``sigma* = -0.4`` a front runs inwards from the edge and a living core of a few
  cells survives; at ``N = 25`` a threshold of ``1e-3 V0`` put the "boundary" where that core's
  volume crossed the threshold (measured), and one surviving cell at ``N = 400`` holds a volume
  fraction of ``1e-8``.
* ``unbounded``: the volume rose above ``unbounded_volume`` times the initial volume, or growth is
  *certain* to continue: every living cell has ``|G| >= certain_growth_size`` and a positive
  growth rate even with the growth penalty replaced by its infimum, i.e.
  ``min_i (d log gamma_i/dt - chi (h(|G|) - h(inf))) > 0`` in every living cell. For
  ``sigma* = 0`` the mechanical part of the rate is constant and this test is exact; otherwise it
  is a sufficient condition as long as the stress state keeps its sign (see the measurements in
  the documentation of :mod:`analysis.phase.boundary`).
* ``size_control``: every living cell grows or shrinks slower than ``steady_rate``
  (``max |d log gamma_i/dt|``). Cells whose ``|G|`` fell below ``resorbed_size`` and whose
  volume does not grow (``d log|G|/dt < steady_rate``, whatever the rates of their shape) are
  *resorbed*: they no longer carry volume and are excluded from the steady test and from the
  certain-growth test. (A test on both rates instead of ``d log|G|/dt`` counted the crushed
  shell around a growing living core as living, since the core stretches it tangentially at a
  constant volume: the certain-growth test never fired, and the core grew until the shell's
  thickness was below round-off of the radii, where the integrators' step size collapsed;
  docs/numerics.md, "Why the survival rows stayed undecided".)
  The result reports how much of the body was resorbed and where (a core, a shell, or both), so
  a size-controlled body with a resorbed region is told apart from an intact one.
* ``undecided``: none of the above by the end time, or the solver failed; ``reason`` says which.

Defaults: ``steady_rate = 1e-6`` resolves the final volume to about ``1e-6 / lambda`` relative,
where ``lambda`` is the slowest relaxation rate; continuing runs declared steady until every rate
is below ``1e-12`` changed neither the volume (8 digits) nor the resorbed cells (measured, Fig. 6
parameters, N = 50 and 100). The BDF integrators leave rates far below it near a steady state;
explicit methods do not (see :func:`spheroid.solver.simulate`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symbolic.errors import check_real

__all__ = ["OUTCOMES", "OutcomeOptions", "Verdict", "classify_state"]

OUTCOMES = ("collapse", "size_control", "unbounded", "undecided")


@dataclass(frozen=True)
class OutcomeOptions:
    """Thresholds of the terminal conditions (see the module docstring)."""

    collapse_volume: float = 0.0
    unbounded_volume: float = 1e4
    certain_growth_size: float = 10.0
    steady_rate: float = 1e-6
    resorbed_size: float = 1e-6

    def __post_init__(self):
        limits = {"collapse_volume": dict(lower=0.0, upper=1.0),
                  "unbounded_volume": dict(lower=1.0, lower_open=True),
                  "certain_growth_size": dict(lower=0.0, lower_open=True),
                  "steady_rate": dict(lower=0.0, lower_open=True),
                  "resorbed_size": dict(lower=0.0, lower_open=True, upper=1.0)}
        for name, bounds in limits.items():  # stored as floats: the cache keys hold them
            object.__setattr__(self, name, check_real(name, getattr(self, name), **bounds))


@dataclass(frozen=True)
class Verdict:
    outcome: str | None  # None: keep integrating
    reason: str
    resorbed: np.ndarray  # boolean mask of resorbed cells


def classify_state(volume_ratio: float, rates: np.ndarray, log_g: np.ndarray,
                   asymptotic_rates: np.ndarray, options: OutcomeOptions) -> Verdict:
    """Decide whether a state is terminal.

    Parameters
    ----------
    volume_ratio : current volume over initial volume.
    rates : ``(d log gamma_R/dt, d log gamma_theta/dt)`` per cell, shape ``(2, n)``.
    log_g : ``log|G|`` per cell.
    asymptotic_rates : rates with ``chi h(|G|)`` replaced by ``chi h(inf)``, shape ``(2, n)``.
    """
    # "not growing" is about the cell's volume, d log|G|/dt = rate_R + 2 rate_theta, below
    # steady_rate (a rate the steady test takes for zero). It includes a zero rate: below the
    # floor of spheroid.model.discretization a shrinking cell's rates are damped to exactly 0 (a start
    # below the floor, g0 = 1e-9, is such a cell). The shape of a dead cell does not count: a
    # crushed shell around a growing core is stretched tangentially (d log gamma_theta/dt > 0)
    # at a constant volume and is still resorbed
    not_growing = rates[0] + 2.0 * rates[1] < options.steady_rate
    resorbed = (log_g < np.log(options.resorbed_size)) & not_growing
    living = ~resorbed
    if options.collapse_volume > 0 and volume_ratio < options.collapse_volume:
        return Verdict("collapse", f"volume fell below {options.collapse_volume:g} V0", resorbed)
    if volume_ratio > options.unbounded_volume:
        return Verdict("unbounded", f"volume rose above {options.unbounded_volume:g} V0", resorbed)
    if not np.any(living):
        return Verdict("collapse", "every cell is resorbed", resorbed)
    if (np.min(log_g[living]) >= np.log(options.certain_growth_size)
            and np.min(asymptotic_rates[:, living]) > 0):
        return Verdict("unbounded", "every living cell grows even at the infimum of the growth "
                       "penalty", resorbed)
    fastest = float(np.max(np.abs(rates[:, living])))
    if fastest < options.steady_rate:
        if np.all(log_g < np.log(options.resorbed_size)):  # module docstring: a dead steady body
            return Verdict("collapse", f"steady (max |d log gamma/dt| = {fastest:.3g}) with "
                           f"every cell below |G| = {options.resorbed_size:g}",
                           np.ones_like(resorbed))
        return Verdict("size_control", f"max |d log gamma/dt| = {fastest:.3g} < "
                       f"{options.steady_rate:g} in every living cell", resorbed)
    return Verdict(None, "", resorbed)
