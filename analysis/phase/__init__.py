"""Phase boundaries of the full spheroid (:mod:`spheroid`), where the reduced models do not apply.

* :mod:`analysis.phase.boundary` -- :class:`~analysis.phase.boundary.BoundaryProblem`, verified
  brackets of long-time outcomes (secant on a per-run indicator, or bisection), sweeps over
  ``chi`` with warm starts;
* :mod:`analysis.phase.bench_boundary` -- runs per boundary point of those strategies;
* :mod:`analysis.phase.fold` -- the collapse fold of the steady branch in ``mu*``, found by
  continuation and confirmed or bypassed by time integration;
* :mod:`analysis.phase.continuation` -- boundaries from that fold, as rows like a bisection's;
* :mod:`analysis.phase.stability_map` -- runs at the extremes of the parameters, each of which
  must end classified and finite.
"""
