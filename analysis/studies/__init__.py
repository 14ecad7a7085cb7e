"""Studies of the software itself: what it costs and how accurate it is.

* :mod:`analysis.studies.bench` -- benchmarks (``sizecontrol bench``), never run as timed tests;
* :mod:`analysis.studies.speed`, :mod:`analysis.studies.end_to_end`,
  :mod:`analysis.studies.gradient_speed` -- speed (``sizecontrol bench speed``, ``sizecontrol
  bench end-to-end``; docs/speed.md, docs/gradient_kernels.md);
* :mod:`analysis.studies.boundary_runs` -- runs per boundary point (docs/boundaries.md);
* :mod:`analysis.studies.convergence`, :mod:`analysis.studies.ell_law` -- grid convergence with
  a verdict, and the collapse line as a law of its length (``sizecontrol convergence``,
  docs/numerics.md);
* :mod:`analysis.studies.wellposed` -- models of the resorbed centre (docs/wellposed_study.md);
* :mod:`analysis.studies.elastic_folds` -- folds of the elastic equilibrium in a run
  (docs/stability_map.md);
* :mod:`analysis.studies.tradeoff` -- accuracy against cost (``sizecontrol tradeoff``).

Each study's command (``python -m analysis.studies.<name>``) and page: docs/numerics.md, "The
studies (`analysis/studies/`)". Importing this package is free (it imports nothing).
"""

#: the workloads of the trade-off study: the Fig. 6 run, the same regularised, a sigma* = 0.15
#: boundary point by bisection, and the collapse fold by continuation at sigma* = 0 and 0.15
WORKLOADS = ("fig6", "fig6-core", "boundary", "continuation", "continuation-sigma")
