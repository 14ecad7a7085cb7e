"""Grid convergence of the outcomes of a spheroid run: ``sizecontrol convergence``.

The same parameter point is simulated on grids ``n = (n_1, n_2, ...)`` (each twice the previous
one is the intended use) and every quantity of the final state is reported with its successive
differences ``d_i = v_{i+1} - v_i``, the observed order ``p`` through the last three grids
(``v(N) = v_inf + C N^-p``), the Richardson estimate of ``v_inf`` (both from
:mod:`analysis.studies.tradeoff.numerics`) and a verdict.

Verdict rule
------------
A quantity is ``converged`` if

* its last difference is below the absolute floor, ``|d_last| <= atol + rtol |v_last|``
  (defaults ``atol = 1e-9``, ``rtol = 1e-7``: below the resolution of the steady-state test), or
* it has at least two differences, they have one sign, and each of the last two ratios of
  successive differences (the only one with three grids) is at least ``RATIO = 3`` for a
  doubling of ``N`` (second order gives 4, first order 2), with the ratio's threshold scaled as
  ``3^(log2(n_{i+1}/n_i))`` for other refinement factors;

else ``not_converged``. A quantity that is not finite on some grid is ``not_converged``.

Quantities: ``volume_ratio`` (V/V0), ``hoop_stress_edge``, ``radial_stress_centre`` (innermost
living cell), ``resorbed_fraction`` (by initial volume), ``front_radius`` (initial radius of the
outer edge of the resorbed core), all at the end of the run (a steady state, or ``t_end``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .tradeoff.numerics import observed_order, richardson

__all__ = ["QUANTITIES", "RATIO", "ConvergenceResult", "QuantityConvergence", "convergence",
           "verdict"]

#: the reported quantities and how each is read from a run
QUANTITIES = {
    "volume_ratio": lambda run, prof: float(run.volume_ratio[-1]),
    "hoop_stress_edge": lambda run, prof: prof.hoop_stress_edge,
    "radial_stress_centre": lambda run, prof: prof.radial_stress_centre,
    "resorbed_fraction": lambda run, prof: prof.resorbed_fraction,
    "front_radius": lambda run, prof: prof.resorbed_core_radius,
}

#: smallest ratio of successive differences per doubling of ``N`` for ``converged``
RATIO = 3.0


def verdict(n, values, *, atol: float = 1e-9, rtol: float = 1e-7) -> bool:
    """The rule of the module docstring: True for ``converged``."""
    v = np.asarray(values, dtype=float)
    if v.size < 2 or not np.all(np.isfinite(v)):
        return False
    d = np.diff(v)
    if abs(d[-1]) <= atol + rtol * abs(v[-1]):
        return True
    if d.size < 2 or np.any(d == 0.0) or np.any(np.sign(d) != np.sign(d[-1])):
        return False
    for i in range(max(0, d.size - 3), d.size - 1):
        needed = RATIO ** math.log2(float(n[i + 2]) / float(n[i + 1]))
        if abs(d[i]) / abs(d[i + 1]) < needed:
            return False
    return True


@dataclass(frozen=True)
class QuantityConvergence:
    """One quantity on the grids: values, differences, observed order, Richardson estimate and
    verdict."""

    name: str
    values: tuple
    differences: tuple
    observed_order: float | None
    richardson: float | None
    converged: bool

    def as_dict(self) -> dict:
        return {"values": list(self.values), "differences": list(self.differences),
                "observed_order": self.observed_order, "richardson": self.richardson,
                "converged": self.converged}


@dataclass(frozen=True)
class ConvergenceResult:
    """The study: grids, the runs' outcomes and one :class:`QuantityConvergence` per quantity."""

    n: tuple
    outcomes: tuple
    quantities: dict

    def as_dict(self) -> dict:
        return {"quantities": {k: q.as_dict() for k, q in self.quantities.items()},
                "n": list(self.n), "outcomes": list(self.outcomes)}


def _study(name, n, values, atol, rtol) -> QuantityConvergence:
    finite = all(math.isfinite(v) for v in values)
    order = observed_order(n[-3:], values[-3:]) if len(n) >= 3 and finite else None
    estimate = None
    if order is not None:
        estimate = float(richardson(n, values, order=order).value)
    return QuantityConvergence(name=name, values=tuple(values),
                               differences=tuple(float(d) for d in np.diff(values)),
                               observed_order=order, richardson=estimate,
                               converged=verdict(n, values, atol=atol, rtol=rtol))


def convergence(params=None, n=(25, 50, 100), quantities=None, t_end: float = 2000.0, *,
                atol: float = 1e-9, rtol: float = 1e-7, **simulate_options) -> ConvergenceResult:
    """Run :func:`spheroid.solver.simulate` on each grid of ``n`` and judge each quantity.

    Parameters
    ----------
    params : :class:`~spheroid.parameters.SpheroidParameters` (default: Fig. 6).
    n : grid sizes, increasing (at least two; three for an observed order).
    quantities : names from :data:`QUANTITIES` (default: all).
    t_end : end time of every run; quantities are read at the run's end.
    atol, rtol : the absolute floor of the verdict (module docstring).
    **simulate_options : passed to :func:`~spheroid.solver.simulate`.
    """
    from spheroid.solver import simulate
    from symbolic.errors import ParameterError

    grids = tuple(int(k) for k in n)
    if len(grids) < 2 or any(b <= a for a, b in zip(grids, grids[1:])):
        raise ParameterError(f"`n` must hold at least two increasing grid sizes, got {list(n)}")
    names = tuple(QUANTITIES) if quantities is None else tuple(quantities)
    unknown = [q for q in names if q not in QUANTITIES]
    if unknown:
        raise ParameterError(f"`quantities`: unknown {unknown[0]!r}; choose from "
                             f"{', '.join(QUANTITIES)}")
    values = {q: [] for q in names}
    outcomes = []
    for k in grids:
        run = simulate(params, n=k, t_end=t_end, **simulate_options)
        prof = run.profiles()
        outcomes.append(run.outcome)
        for q in names:
            values[q].append(float(QUANTITIES[q](run, prof)))
    studies = {q: _study(q, grids, values[q], atol, rtol) for q in names}
    return ConvergenceResult(n=grids, outcomes=tuple(outcomes), quantities=studies)
