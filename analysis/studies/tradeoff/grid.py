"""The grid of settings: what is run on which workload, and the quantities measured.

A *setting* (:class:`Setting`) is one point: a workload of :data:`analysis.studies.WORKLOADS`,
grid cells ``N``, an integrator and a tolerance. A grid (:data:`GRIDS`) lists, per workload,
product blocks of ``(N, rtol, methods)``, the reference tolerance, the extrapolation ladder and
the time limit per setting; :func:`settings_of` expands it, adding the runs of the reference
integrator that the references need. A :class:`Quantity` names what is measured on a workload.

Not full products everywhere: grid error (``N``) and integration error (tolerance at fixed ``N``)
are measured apart. The two grids, ``quick`` and ``full`` (the command line's default), what
each contains and what it costs: docs/tradeoff.md, "The grids".
"""

from __future__ import annotations

from dataclasses import dataclass

from spheroid.model.scenarios import FIG6
from symbolic.errors import ParameterError, check_int, check_real

from .. import WORKLOADS

__all__ = ["ASSUMED_ORDER", "BOUNDARY_CHI", "BOUNDARY_SIGMA", "GRIDS", "QUANTITIES",
           "REFERENCE_METHOD", "Quantity", "Setting", "grid_spec", "plain_spec",
           "reference_method", "settings_of"]

#: the integrator of the references (and the one run first)
REFERENCE_METHOD = "BDF-DAE"
#: the boundary problem: the Fig. 6 scenario's ``chi`` and ``sigma*``
BOUNDARY_CHI, BOUNDARY_SIGMA = FIG6.params.chi, FIG6.params.sigma
#: the quantities measured on each workload
QUANTITIES = {"fig6": ("volume_ratio", "hoop_stress_edge"),
              "fig6-core": ("volume_ratio", "hoop_stress_edge"),
              "boundary": ("mu_survival", "mu_collapse"),
              "continuation": ("mu_fold",), "continuation-sigma": ()}
#: the order assumed by the extrapolation of each quantity (None: the observed order)
ASSUMED_ORDER = {"volume_ratio": 2.0, "hoop_stress_edge": 2.0, "mu_survival": None,
                 "mu_collapse": None, "mu_fold": None}
_ALL_METHODS = ("BDF-DAE", "BDF", "Radau", "LSODA", "RK45", "DOP853", "RK23")

#: the grids; each workload lists product blocks of (n, rtol, methods), the reference tolerance,
#: the extrapolation ladder and its time limit per setting (seconds)
GRIDS = {
    "quick": {
        "repeat": 3,
        "workloads": {
            "fig6": {"blocks": [{"n": (12, 25, 50), "rtol": (1e-3, 1e-6),
                                 "methods": ("BDF-DAE", "LSODA")},
                                {"n": (25,), "rtol": (1e-6,), "methods": ("RK45",)}],
                     "ref_rtol": 1e-8, "ref_n": (50, 100, 200), "timeout": 120},
            "fig6-core": {"blocks": [{"n": (12, 25, 50), "rtol": (1e-3, 1e-6),
                                      "methods": ("BDF-DAE", "LSODA")},
                                     {"n": (50,), "rtol": (1e-6,), "methods": ("RK45",)}],
                          "ref_rtol": 1e-10, "ref_n": (100, 200, 400), "timeout": 120},
            "boundary": {"blocks": [{"n": (12,), "rtol": (1e-4,), "methods": ("BDF-DAE",)}],
                         "ref_rtol": 1e-6, "ref_n": (12, 16), "tol": 1e-2,
                         "sides": ("survival", "collapse"), "timeout": 240},
            "continuation": {"blocks": [{"n": (12, 25, 50), "rtol": (1e-3, 1e-6, 1e-10),
                                         "methods": ("continuation",)}],
                             "ref_rtol": 1e-10, "ref_n": (12, 25, 50), "timeout": 120},
            "continuation-sigma": {"n": (12, 25), "timeout": 120},
        },
    },
    "full": {
        "repeat": 5,
        "workloads": {
            "fig6": {"blocks": [{"n": (12, 25, 50, 100, 200, 400),
                                 "rtol": (1e-3, 1e-4, 1e-6, 1e-8, 1e-10),
                                 "methods": _ALL_METHODS}],
                     "ref_rtol": 1e-10, "ref_n": (100, 200, 400), "timeout": 300},
            "fig6-core": {"blocks": [{"n": (12, 25, 50, 100, 200, 400),
                                      "rtol": (1e-3, 1e-4, 1e-6, 1e-8, 1e-10),
                                      "methods": _ALL_METHODS}],
                          "ref_rtol": 1e-10, "ref_n": (100, 200, 400), "timeout": 300},
            "boundary": {"blocks": [{"n": (12, 25, 50, 100, 200), "rtol": (1e-6,),
                                     "methods": ("BDF-DAE",)},
                                    {"n": (25,), "rtol": (1e-3, 1e-4, 1e-6),
                                     "methods": _ALL_METHODS},
                                    {"n": (25,), "rtol": (1e-8,), "methods": ("BDF-DAE",)}],
                         "ref_rtol": 1e-6, "ref_n": (25, 50, 100, 200), "tol": 2e-4,
                         "sides": ("survival", "collapse"),
                         "timeout": {"BDF-DAE": 2400, "*": 600}},
            "continuation": {"blocks": [{"n": (12, 25, 50, 100, 200, 400),
                                         "rtol": (1e-3, 1e-4, 1e-6, 1e-8, 1e-10),
                                         "methods": ("continuation",)}],
                             "ref_rtol": 1e-10, "ref_n": (100, 200, 400), "timeout": 300},
            "continuation-sigma": {"n": (12, 25, 50, 100), "timeout": 300},
        },
    },
}


@dataclass(frozen=True)
class Quantity:
    """What is measured: a quantity ``name`` of :data:`QUANTITIES` on a ``workload``.

    Its text form ``"workload:name"`` (:attr:`key`) names the Pareto fronts and presets in
    the JSON payload; :meth:`parse` reads it back.
    """

    workload: str
    name: str

    @property
    def key(self) -> str:
        return f"{self.workload}:{self.name}"

    @property
    def side(self) -> str:
        """The boundary side (``"collapse"`` for ``mu_collapse``); empty off ``boundary``."""
        return self.name[3:] if self.workload == "boundary" else ""

    @classmethod
    def parse(cls, key: str) -> Quantity:
        workload, sep, name = key.partition(":")
        if not sep or not name:
            raise ParameterError(f"`key` must read 'workload:quantity', got {key!r}")
        return cls(workload, name)

    def __str__(self) -> str:
        return self.key


@dataclass(frozen=True)
class Setting:
    """One point of the grid.

    ``rtol`` is the integrator's relative tolerance (``atol = 1e-3 rtol``); for ``continuation``
    it is the fold tolerance ``tol_mu``. ``side`` is the boundary side (``boundary`` only);
    ``tol`` the bisection's bracket width. ``role`` is ``"grid"`` (fully measured),
    ``"reference"`` (only needed for the references: one timed run, no memory run) or
    ``"status"`` (``continuation-sigma``: what the method reports).
    """

    workload: str
    n: int
    method: str
    rtol: float
    side: str = ""
    tol: float = 0.0
    role: str = "grid"

    @property
    def key(self) -> tuple:
        """What identifies the setting in a grid and in a checkpoint (not its role)."""
        return (self.workload, self.side, self.n, self.method, float(self.rtol))

    @property
    def atol(self) -> float:
        return 1e-3 * self.rtol

    @property
    def quantities(self) -> tuple[Quantity, ...]:
        """The quantities this setting measures (a boundary setting: its side's)."""
        if self.workload == "boundary":
            return (Quantity(self.workload, f"mu_{self.side}"),)
        return tuple(Quantity(self.workload, q) for q in QUANTITIES[self.workload])

    def label(self) -> str:
        side = f" {self.side}" if self.side else ""
        return f"{self.workload}{side} N={self.n} {self.method} rtol={self.rtol:g}"


def reference_method(workload: str) -> str:
    """The method of a workload's references: the continuation itself, or the default
    integrator."""
    return "continuation" if workload == "continuation" else REFERENCE_METHOD


def grid_spec(grid) -> dict:
    """The grid of that name in :data:`GRIDS`, or ``grid`` itself if it is a dict of that form."""
    if isinstance(grid, str):
        if grid not in GRIDS:
            raise ParameterError(f"`grid` must be one of {', '.join(GRIDS)}, got {grid!r}")
        return GRIDS[grid]
    if not isinstance(grid, dict) or "workloads" not in grid:
        raise ParameterError("`grid` must be a name of GRIDS or a dict with `workloads`")
    return grid


def plain_spec(spec):
    """A grid as JSON data: its tuples as lists, recursively."""
    if isinstance(spec, dict):
        return {k: plain_spec(v) for k, v in spec.items()}
    if isinstance(spec, (list, tuple)):
        return [plain_spec(v) for v in spec]
    return spec


def settings_of(grid) -> list[Setting]:
    """Every setting of a grid (a name of :data:`GRIDS` or a dict of the same form): the product
    blocks, plus ``BDF-DAE`` at the reference tolerance on every grid size and ladder size."""
    spec = grid_spec(grid)
    out: dict[tuple, Setting] = {}
    for workload, w in spec["workloads"].items():
        if workload not in WORKLOADS:
            raise ParameterError(f"unknown workload {workload!r}; one of {', '.join(WORKLOADS)}")
        if workload == "continuation-sigma":
            for n in w["n"]:
                s = Setting(workload, check_int("n", n, lower=8), "continuation", 1e-9,
                            role="status")
                out[s.key] = s
            continue
        sides = tuple(w.get("sides", ("",)))
        tol = float(w.get("tol", 0.0))
        sizes = set(w.get("ref_n", ()))
        for block in w["blocks"]:
            for n in block["n"]:
                sizes.add(n)
                for rtol in block["rtol"]:
                    for method in block["methods"]:
                        for side in sides:
                            s = Setting(workload, check_int("n", n, lower=8), method,
                                        check_real("rtol", rtol, lower=1e-13, upper=0.1),
                                        side, tol)
                            out[s.key] = s
        for n in sorted(sizes):
            for side in sides:
                s = Setting(workload, n, reference_method(workload), float(w["ref_rtol"]), side,
                            tol, role="reference")
                out.setdefault(s.key, s)
    return list(out.values())
