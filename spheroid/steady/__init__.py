"""Steady states of the discrete spheroid and their continuation in ``mu*`` (beyond the paper).

* :mod:`spheroid.steady.system` -- the steady-state system (S1), its banded Jacobian, resorbed
  cells, and the linear stability (S2) of a steady state;
* :mod:`spheroid.steady.newton` -- :func:`~spheroid.steady.newton.solve_steady`, Newton's method
  on (S1), and its result :class:`~spheroid.steady.newton.SteadyState`;
* :mod:`spheroid.steady.continuation` -- pseudo-arclength continuation (S3)-(S4) of a branch in
  ``mu*`` and the location of its folds (S5);
* :mod:`spheroid.steady.fold` -- a fold solved directly as a zero of the minimally augmented
  system (S6), and found from a steady state by long steps and that solve.

None of them runs the time integrator; the search for the collapse fold that does is
:func:`analysis.phase.fold.collapse_fold`. What the resorbed centre of the paper's model does to
(S1), with measurements, is in docs/numerics.md ("Steady states").
"""
