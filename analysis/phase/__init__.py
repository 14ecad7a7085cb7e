"""Phase boundaries of the full spheroid (:mod:`spheroid`), where the reduced models do not apply.

* :mod:`analysis.phase.boundary` -- :class:`~analysis.phase.boundary.BoundaryProblem`, one
  boundary point as a verified bracket of long-time outcomes (secant on a per-run indicator, or
  bisection);
* :mod:`analysis.phase.sweep` -- sweeps of boundary points over ``chi``, with warm starts along
  chains of neighbours, on any executor;
* :mod:`analysis.phase.fold` -- the collapse fold of the steady branch in ``mu*``, found by
  continuation and confirmed or bypassed by time integration;
* :mod:`analysis.phase.continuation` -- boundaries from that fold, as rows like a bisection's;
* :mod:`analysis.phase.fold_curve` -- the well-posed model's fold from a Newton start, its
  witness run, and the fold followed in ``chi`` or ``growth_gradient``;
* :mod:`analysis.phase.stability_cells` -- the cells of the stability map (parameters, grid,
  end time) and the quick and full maps;
* :mod:`analysis.phase.stability_map` -- runs those cells, each of which must end decided (or
  undecided for a documented reason), finite and in time.
"""

#: the searches of a boundary point's verified bracket (:func:`analysis.phase.boundary.find_boundary`):
#: a secant step on a per-run indicator, safeguarded by bisection (the default), or bisection
STRATEGIES = ("secant", "bisection")
