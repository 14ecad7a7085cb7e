"""Long-time outcome of a spheroid run, decided by terminal conditions checked after every step.

* ``collapse``: every cell resorbed (``|G| < resorbed_size`` and not growing), or steady with
  every cell below ``resorbed_size``, or (if ``collapse_volume > 0``) ``V < collapse_volume V0``;
* ``unbounded``: ``V > unbounded_volume V0``, or growth certain to go on in every living cell
  (its rates positive even with the growth penalty at its infimum);
* ``size_control``: every living cell's rates below ``steady_rate``; resorbed cells are left out
  of the test and reported (how much, and where);
* ``undecided``: none of these by the end time, or the solver failed; ``reason`` says which.

The rules in full, the defaults and their measurements: docs/numerics.md, "Outcome rules and
their measurements".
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
