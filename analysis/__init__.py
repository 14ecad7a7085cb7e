"""Dynamical-systems analysis of growing tissues, on top of :mod:`symbolic` and :mod:`spheroid`.

Sub-packages, one concept each:

* :mod:`analysis.reduced` -- the exact scalar reduced models (no mechanics, bar, homogeneous
  sphere): equilibria, analytic phase regions, fixed points and their stability, trajectories and
  their diagrams;
* :mod:`analysis.phase` -- phase boundaries of the full spheroid: bisection on long-time
  outcomes, steady-state continuation and its fold search, the stability map at the extremes;
* :mod:`analysis.runtime` -- how the work runs: parallel execution on any executor, the on-disk
  result cache and the fingerprint of the code a cached result depends on;
* :mod:`analysis.studies` -- studies of the software itself: benchmarks, speed against accuracy;
* :mod:`analysis.cli` -- the ``sizecontrol`` command line.

Importing this package imports none of them.
"""
