"""The named parameter points of the paper and of this package's studies, defined once.

Every figure, benchmark, study and command-line default that runs one of these imports it from
here. A :class:`Scenario` is a point in parameter space with the end time its runs use; grids and
tolerances come from :mod:`spheroid.integrate.presets`.

* :data:`FIG6` -- the paper's realistic scenario (Fig. 6): ``kappa = 1, chi = 6.5, mu* = 2,
  sigma* = 0.15, p_ext = -1``; these are also the defaults of :class:`SpheroidParameters`.
* :data:`FIG6_CORE` -- the same with the optional centre regularisation ``core_radius = 0.1``.
* :data:`COLLAPSE_FRONT` -- Fig. 6 at ``mu* = 0.5``: a collapse front runs out from the centre
  (size control when ``sigma* = 0``).
* :data:`FIG8A`, :data:`FIG8B` -- Fig. 8: ``chi = 10, kappa = 1, p_ext = 0``, A at
  ``(mu*, sigma*) = (4.5, 0.49)`` (size-control side), B at ``(6.5, 0.52)`` (unbounded growth).
* :data:`FIG7_SIGMAS`, :data:`FIG7_MARK` -- the two anisotropies of Fig. 7 and its black dot
  ``(mu*, chi)``, at the loads of :data:`FIG6`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .parameters import SpheroidParameters

__all__ = ["Scenario", "FIG6", "FIG6_CORE", "COLLAPSE_FRONT", "FIG8A", "FIG8B", "FIG7_SIGMAS",
           "FIG7_MARK", "SCENARIOS"]


@dataclass(frozen=True)
class Scenario:
    """A named parameter point: its physical parameters and the end time of its runs."""

    name: str
    params: SpheroidParameters
    t_end: float

    def with_params(self, **changes) -> "Scenario":
        """The same scenario with some parameters changed (``dataclasses.replace`` on them)."""
        return replace(self, params=replace(self.params, **changes))


FIG6 = Scenario("fig6", SpheroidParameters(), t_end=500.0)
FIG6_CORE = Scenario("fig6-core", replace(FIG6.params, core_radius=0.1), t_end=FIG6.t_end)
COLLAPSE_FRONT = Scenario("collapse-front", replace(FIG6.params, mu=0.5), t_end=FIG6.t_end)
FIG8A = Scenario("fig8a", SpheroidParameters(mu=4.5, chi=10.0, sigma=0.49, kappa=1.0, load=0.0),
                 t_end=10.0)
FIG8B = Scenario("fig8b", replace(FIG8A.params, mu=6.5, sigma=0.52), t_end=50.0)
FIG7_SIGMAS = (0.15, -0.4)
FIG7_MARK = (FIG6.params.mu, FIG6.params.chi)

SCENARIOS = {s.name: s for s in (FIG6, FIG6_CORE, COLLAPSE_FRONT, FIG8A, FIG8B)}
