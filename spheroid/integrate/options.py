"""The numerical options of a spheroid run: :class:`RunOptions`, one object with every default.

The physics is :class:`spheroid.model.parameters.SpheroidParameters`; everything else that fixes a run
(grid, tolerances, end time, steady-state threshold, integrator, kernels, step budget) is here,
and nowhere else has a default of its own: :func:`spheroid.solver.simulate`, the boundary
problem, the convergence study and the command line all read these fields (the command line
builds its flags, help texts and valid ranges from the fields' metadata). ``None`` in ``n``,
``rtol``, ``atol`` or ``steady_rate`` means "from the accuracy preset"
(:mod:`spheroid.integrate.presets`); :meth:`RunOptions.resolved` fills them in.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from symbolic.errors import ATOL_MIN, N_MAX, check_real

from ..model.fields import parameter, validate
from .methods import METHODS
from .presets import PRESETS, preset

__all__ = ["RunOptions", "KERNELS"]

#: model kernels: compiled (ahead-of-time, else numba's just-in-time) if possible, or the numpy
#: reference (:func:`spheroid.solver.simulate`)
KERNELS = ("auto", "aot", "numba", "numpy")


@dataclass(frozen=True)
class RunOptions:
    """Grid, tolerances, end time and integrator of a run; defaults defined once, here.

    ``n``, ``rtol``, ``atol`` and ``steady_rate`` left at ``None`` come from the ``accuracy``
    preset. ``max_t_end`` is used by the long-time studies (phase boundaries, convergence): a run
    still undecided at ``t_end`` is repeated with the end time multiplied by 4 up to it.
    """

    accuracy: str = parameter("default", "preset of grid and tolerances",
                              choices=tuple(PRESETS))
    n: int | None = parameter(None, "grid cells (default from the accuracy preset)",
                              lower=8, upper=N_MAX, kind=int)
    rtol: float | None = parameter(None, "relative tolerance of the integrator (default from "
                                   "the accuracy preset)", lower=1e-13, upper=0.1)
    atol: float | None = parameter(None, "absolute tolerance of the integrator (default from "
                                   "the accuracy preset)", lower=ATOL_MIN, upper=1.0)
    steady_rate: float | None = parameter(None, "steady-state threshold on max |d log gamma/dt|"
                                          " (default from the accuracy preset)",
                                          lower=0.0, lower_open=True, upper=1.0)
    t_end: float = parameter(500.0, "end time; the run stops earlier at a decided outcome",
                             lower=0.0, lower_open=True)
    max_t_end: float = parameter(32000.0, "largest end time of the long-time studies, which "
                                 "repeat an undecided run with 4x the end time",
                                 lower=0.0, lower_open=True)
    method: str = parameter(METHODS[0], "integrator (BDF-DAE: growth and equilibrium solved "
                            "together)", choices=METHODS)
    kernels: str = parameter("auto", "model kernels: compiled if possible (auto), or numpy",
                             choices=KERNELS)
    max_steps: int = parameter(200_000, "step limit of one run", lower=1, kind=int)

    def __post_init__(self):
        validate(self)
        check_real("max_t_end", self.max_t_end, lower=self.t_end)

    def resolved(self) -> "RunOptions":
        """The same options with the preset's values in place of every ``None``."""
        settings = preset(self.accuracy)
        return replace(self, **{name: getattr(settings, name)
                                for name in ("n", "rtol", "atol", "steady_rate")
                                if getattr(self, name) is None})

    def updated(self, **changes) -> "RunOptions":
        """``dataclasses.replace`` that ignores the changes given as ``None`` (keyword
        arguments of a function that mean "not given")."""
        return replace(self, **{k: v for k, v in changes.items() if v is not None})


def run_option_names() -> tuple[str, ...]:
    """The field names of :class:`RunOptions`."""
    return tuple(f.name for f in fields(RunOptions))

