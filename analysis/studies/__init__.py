"""Studies of the software itself: what it costs and how accurate it is.

* :mod:`analysis.studies.bench` -- benchmarks (``sizecontrol bench``), never run as timed tests;
* :mod:`analysis.studies.speed` -- the solver before and after the compiled kernels, and the
  whole ``sizecontrol simulate`` process against an earlier checkout (``sizecontrol bench
  speed``, docs/speed.md);
* :mod:`analysis.studies.end_to_end` -- the Fig. 7B sweep and the figure builds against an
  earlier checkout (``sizecontrol bench end-to-end``);
* :mod:`analysis.studies.boundary_runs` -- runs per boundary point of the bracket strategies
  (``python -m analysis.studies.boundary_runs``, the table of docs/boundaries.md);
* :mod:`analysis.studies.convergence` -- one parameter point on several grids, with observed
  orders and a verdict (``sizecontrol convergence``, docs/numerics.md);
* :mod:`analysis.studies.ell_law` -- the well-posed model's collapse line as a law of its length
  (``python -m analysis.studies.ell_law``, ``sizecontrol convergence --lengths``, docs/numerics.md);
* :mod:`analysis.studies.wellposed` -- models of the resorbed centre compared on grids
  (``python -m analysis.studies.wellposed``, docs/wellposed_study.md);
* :mod:`analysis.studies.gradient_speed` -- the cost of the gradient regularisation in the
  compiled kernels (``python -m analysis.studies.gradient_speed``, docs/gradient_kernels.md);
* :mod:`analysis.studies.elastic_folds` -- folds of the elastic equilibrium in a run and an
  independent check of the state the body snaps to (``python -m analysis.studies.elastic_folds``,
  docs/stability_map.md);
* :mod:`analysis.studies.tradeoff` -- accuracy against cost over grid size, tolerance and
  integrator on the :data:`WORKLOADS` (``sizecontrol tradeoff``).

Importing this package is free (it imports nothing).
"""

#: the workloads of the trade-off study: the Fig. 6 run, the same regularised, a sigma* = 0.15
#: boundary point by bisection, and the collapse fold by continuation at sigma* = 0 and 0.15
WORKLOADS = ("fig6", "fig6-core", "boundary", "continuation", "continuation-sigma")
