"""The exact reduced models: one scalar ODE ``d log g/dt = mu* + chi h(g) + c_hat`` each.

* :mod:`analysis.reduced.model` -- :class:`~analysis.reduced.model.ReducedModel` (no mechanics,
  uniaxial bar, homogeneous sphere), ``h(g)`` and the growth rate;
* :mod:`analysis.reduced.equilibria` -- the elastic state of the bar and the sphere under load
  (``c_hat``), on the physical branch;
* :mod:`analysis.reduced.roots` -- the bracketed Newton solver they use;
* :mod:`analysis.reduced.regions` -- the analytic phase regions (collapse, size control,
  unbounded growth) and their boundaries in ``(chi, mu*)``;
* :mod:`analysis.reduced.fixed_points` -- fixed points, their stability, the final size and the
  basin of attraction;
* :mod:`analysis.reduced.trajectories` -- time courses of the scalar ODE;
* :mod:`analysis.reduced.diagrams` -- the region diagrams of the three models as image files.
"""
