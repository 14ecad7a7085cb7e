"""The cells of the stability map: where each run lies in the parameter box, and the two maps.

A *cell* (:class:`MapCell`) is one run of :func:`spheroid.solver.simulate`: its physical
parameters (the paper's model, or the well-posed model with a growth gradient; any resorption
floor), its grid ``n`` and its end time ``t_end``. :func:`quick_map` and :func:`full_map` list
the cells; :mod:`analysis.phase.stability_map` runs them.

Every cell runs with ``max_steps = step_budget(n)`` (``STEP_BUDGET``,
``STEPS_PER_CELL``); cells are placed in ``mu*`` relative to the analytic ``sigma* = 0``
boundaries of the homogeneous sphere (``FAR``, ``NEAR``, ``MAGNITUDE_MAX``), and the tension is
``TENSION``, with ``kappa = 1e-3`` cells on both sides of the tension limit.

The wall-clock guard, where ``mu*`` lies and the tension limit: docs/numerics.md, "The cells of
the stability map (`analysis/phase/stability_cells.py`)".
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace

from analysis.reduced.equilibria import sphere_branch_interval
from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import regions
from analysis.runtime.fingerprint import code_fingerprint
from spheroid.integrate.outcome import OUTCOMES
from spheroid.integrate.presets import preset
from spheroid.model.discretization import Grid
from spheroid.model.parameters import GROWTH_GRADIENT_WELL_POSED, SpheroidParameters
from spheroid.model.scenarios import FIG6
from symbolic.errors import (
    KAPPA_MAX_FULL,
    KAPPA_MAX_REDUCED,
    MAGNITUDE_MAX,
    N_MAX,
    ParameterError,
    check_choice,
    check_instance,
    check_int,
    check_real,
)

__all__ = [
    "BASE",
    "BASE_N",
    "CACHE_KIND",
    "FAR",
    "KAPPA_NO_TENSION_LIMIT",
    "NEAR",
    "POSITIONS",
    "STATUSES",
    "STEPS_PER_CELL",
    "STEP_BUDGET",
    "TENSION",
    "MapCell",
    "analytic_boundaries",
    "full_map",
    "make_cell",
    "place_mu",
    "quick_map",
    "step_budget",
    "tension_limit",
    "wellposed_n",
]

#: kind of the cache entries
CACHE_KIND = "stability-cell"
#: layout of a cached cell result; bump it when :func:`_compute` reports something new
_FORMAT = 2
#: smallest step limit of a cell, the wall-clock guard (see the module docstring)
STEP_BUDGET = 20_000
#: steps allowed per grid cell, for the front that resorbs the cells one after another
STEPS_PER_CELL = 100
#: the base point: the paper's Fig. 6 scenario at N = 25
BASE = {name: getattr(FIG6.params, name) for name in ("mu", "chi", "sigma", "kappa", "load")}
BASE_N = 25
#: the parameters of the model (:class:`SpheroidParameters`), which a cell holds whole
_PHYSICAL = tuple(f.name for f in fields(SpheroidParameters))
#: cells per length of the well-posed model: a grid resolves its length ``ell`` with N ell >= 10
CELLS_PER_LENGTH = 10
#: distance in mu* of the "far" and the "near" cells from the analytic sigma* = 0 boundaries
FAR = 5.0
NEAR = 0.25
#: the tension used where the homogeneous sphere has no tension limit
TENSION = 0.3
#: smallest kappa for which the homogeneous sphere has an equilibrium under every tension
KAPPA_NO_TENSION_LIMIT = 4.0 / 729.0
#: where a cell lies in mu*, relative to the analytic boundaries (see the module docstring)
POSITIONS = ("far_below", "below", "inside", "above", "far_above")
#: what a cell can end with: an outcome of the solver, or a project error
STATUSES = OUTCOMES + ("error",)

@dataclass(frozen=True)
class MapCell:
    """One cell of a stability map: the parameters of a run, its grid and its end time.

    Parameters
    ----------
    params : the model and its point (:class:`spheroid.model.parameters.SpheroidParameters`);
        its fields read as attributes of the cell (``cell.kappa``). :meth:`of` builds a cell
        from the fields of both as keywords.
    n : grid cells (``>= 8``).
    t_end : end time of the run (it stops earlier at a decided outcome).
    max_steps : step limit, the wall-clock guard (default, or None: :func:`step_budget`).
    group, label : where the cell belongs in the map and what it varies (descriptive only).
    accuracy : the tolerance preset of the run (:mod:`spheroid.integrate.presets`: ``rtol``, ``atol`` and
        the steady-state threshold; the cell's ``n`` overrides the preset's grid).
    expect : the statuses (:data:`STATUSES`) the cell is expected to end with; empty: no
        expectation.
    """

    params: SpheroidParameters
    n: int = BASE_N
    t_end: float = 1e4
    max_steps: int | None = None
    group: str = ""
    label: str = ""
    expect: tuple[str, ...] = field(default=())
    accuracy: str = "default"

    def __post_init__(self):
        check_instance("params", self.params, SpheroidParameters)
        object.__setattr__(self, "n", Grid(self.n).n)
        object.__setattr__(self, "t_end", check_real("t_end", self.t_end, lower=0.0,
                                                     lower_open=True))
        max_steps = step_budget(self.n) if self.max_steps is None else self.max_steps
        object.__setattr__(self, "max_steps", check_int("max_steps", max_steps, lower=1))
        if not isinstance(self.group, str) or not isinstance(self.label, str):
            raise ParameterError("`group` and `label` must be strings")
        expect = (self.expect,) if isinstance(self.expect, str) else tuple(self.expect)
        unknown = [e for e in expect if e not in STATUSES]
        if unknown:
            raise ParameterError(f"`expect` must hold statuses among {', '.join(STATUSES)}, "
                                 f"got {unknown[0]!r}")
        object.__setattr__(self, "expect", expect)
        preset(self.accuracy)  # validates the name

    @classmethod
    def of(cls, **values) -> "MapCell":
        """A cell from keywords: the fields of ``SpheroidParameters`` go to ``params``, the
        others are the cell's."""
        physics = {k: values.pop(k) for k in list(values) if k in _PHYSICAL}
        return cls(SpheroidParameters(**physics), **values)

    def __getattr__(self, name):
        if name in _PHYSICAL:
            return getattr(self.params, name)
        raise AttributeError(f"'MapCell' object has no attribute {name!r}")

    def key(self) -> dict:
        """The cache key: everything that determines the run, and the solver's fingerprint."""
        return {**asdict(self.params), "n": self.n,
                "t_end": self.t_end, "max_steps": self.max_steps, "method": "BDF-DAE",
                "accuracy": self.accuracy, "format": _FORMAT,
                "fingerprint": code_fingerprint("analysis.phase.stability_map")}

    def as_dict(self) -> dict:
        return {"group": self.group, "label": self.label,
                **asdict(self.params), "n": self.n,
                "t_end": self.t_end, "max_steps": self.max_steps, "expect": list(self.expect),
                "accuracy": self.accuracy}


def step_budget(n: int) -> int:
    """The default step limit of a cell on ``n`` grid cells: ``max(STEP_BUDGET,
    STEPS_PER_CELL * n)``."""
    return max(STEP_BUDGET, STEPS_PER_CELL * check_int("n", n, lower=Grid.MIN_CELLS,
                                                        upper=N_MAX))


# ----------------------------------------------------------------------------- placing cells
def analytic_boundaries(chi: float, kappa: float, load: float) -> tuple[float, float]:
    """``(mu_collapse, mu_unbounded)`` of the homogeneous sphere (``sigma* = 0``).

    Raises
    ------
    NoEquilibriumError
        if ``load`` is a tension beyond the limit of the homogeneous sphere.
    """
    d = regions(ReducedModel("sphere", kappa=kappa, load=load), [chi])
    return float(d.mu_collapse[0]), float(d.mu_unbounded[0])


def place_mu(position: str, chi: float, kappa: float, load: float) -> float:
    """``mu*`` at ``position`` (one of :data:`POSITIONS`) relative to the analytic boundaries."""
    check_choice("position", position, POSITIONS)
    lo, hi = analytic_boundaries(chi, kappa, load)
    return {"far_below": lo - FAR, "below": lo - NEAR, "inside": 0.5 * (lo + hi),
            "above": hi + NEAR, "far_above": hi + FAR}[position]


def tension_limit(kappa: float) -> float:
    """The largest tension ``p_ext`` with a homogeneous equilibrium (``inf`` for
    ``kappa >= 4/729``)."""
    from symbolic import _generated as gen

    kappa = check_real("kappa", kappa, lower=0.0, lower_open=True, upper=KAPPA_MAX_REDUCED)
    branch = sphere_branch_interval(kappa)
    if not branch.hi_is_fold:
        return math.inf
    return float(gen.sphere_pressure(branch.hi, kappa))


_EXPECT = {"far_below": ("collapse",), "far_above": ("unbounded",)}


def make_cell(group: str, label: str, *, position: str | None = None, expect=None,
              length: float | None = None, **changes) -> MapCell:
    """A cell at the base point with ``changes``; ``position`` places ``mu*`` (then the far
    positions set the expected outcome, unless ``expect`` is given); ``length``: the
    well-posed model of that length (:meth:`SpheroidParameters.well_posed`)."""
    values = {**BASE, "n": BASE_N, **changes}
    if position is not None:
        values["mu"] = place_mu(position, values["chi"], values["kappa"], values["load"])
        label = f"{label}, mu {position}" if label else f"mu {position}"
        if expect is None:
            expect = _EXPECT.get(position, ())
    cell = MapCell.of(group=group, label=label, expect=() if expect is None else expect,
                      **values)
    return cell if length is None else replace(cell, params=cell.params.well_posed(length))


def _one_at_a_time(n: int, *, full: bool) -> list[MapCell]:
    group = "one-at-a-time" if n == BASE_N else f"one-at-a-time, N = {n}"
    cells = [make_cell(group, "base (Fig. 6)", n=n)]
    kappas = (1e-2, 1e-1, 10.0, 1e3)
    chis = (0.0, 1.0, 20.0, 100.0)
    loads = (-10.0, -3.0, 0.0, TENSION)
    sigmas = (-0.5, -0.25, 0.0, 0.3, 0.6)
    if full:
        kappas = (1e-2, 3e-2, 1e-1, 0.3, 3.0, 10.0, 1e2, 1e3)
        chis = (0.0, 0.5, 1.0, 3.0, 10.0, 20.0, 50.0, 100.0)
        loads = (-10.0, -5.0, -3.0, -0.3, 0.0, 0.1, TENSION)
        sigmas = (-0.5, -0.4, -0.25, -0.1, 0.0, 0.05, 0.3, 0.45, 0.6)
    cells += [make_cell(group, f"kappa = {k:g}", kappa=k, n=n) for k in kappas]
    cells += [make_cell(group, f"chi = {c:g}", chi=c, n=n) for c in chis]
    cells += [make_cell(group, f"p_ext = {p:g}", load=p, n=n) for p in loads]
    cells += [make_cell(group, f"sigma = {s:g}", sigma=s, n=n) for s in sigmas]
    cells += [make_cell(group, "", position=p, n=n) for p in POSITIONS]
    cells.append(make_cell(group, "mu = 0.5 (collapse front, DESIGN point 6)", mu=0.5, n=n))
    return cells


def _corners(n: int) -> list[MapCell]:
    group = "corners" if n == BASE_N else f"corners, N = {n}"
    return [make_cell(group, f"kappa = {k:g}, sigma = {s:g}", position=p, kappa=k, sigma=s, n=n)
            for k in (1e-2, 1.0, 1e3) for s in (-0.5, 0.0, 0.6)
            for p in ("far_below", "inside", "far_above")]


def _load_chi_corners(n: int) -> list[MapCell]:
    group = "load x chi corners" if n == BASE_N else f"load x chi corners, N = {n}"
    return [make_cell(group, f"chi = {c:g}, p_ext = {p:g}, kappa = {k:g}, sigma = {s:g}",
                      position="inside", chi=c, load=p, kappa=k, sigma=s, n=n)
            for c in (0.0, 100.0) for p in (-10.0, TENSION) for k in (1e-2, 1e3)
            for s in (-0.5, 0.6)]


def _stiff_anisotropic(n: int) -> list[MapCell]:
    group = "stiff x anisotropic" if n == BASE_N else f"stiff x anisotropic, N = {n}"
    return [make_cell(group, f"kappa = {k:g}, sigma = {s:g}", kappa=k, sigma=s, n=n)
            for k in (10.0, 1e2, 1e3) for s in (-0.5, 0.3, 0.6)]


def _tension_edge(*, full: bool = False) -> list[MapCell]:
    """``kappa = 1e-3``: tensions up to the limit of the homogeneous sphere and beyond it. With
    ``sigma* = 0.15`` and 0.99 x the limit the edge cell passes the fold of the load curve as it
    grows: the run ends ``undecided``, "tension limit passed" (docs/stability_map.md)."""
    kappa = 1e-3
    limit = tension_limit(kappa)
    group = "tension limit"
    cells = [make_cell(group, f"kappa = 1e-3, p_ext = {share:g} x limit ({share * limit:.4g})",
                       kappa=kappa, load=share * limit, sigma=0.0)
             for share in ((0.9, 0.99) if not full else (0.5, 0.9, 0.99))]
    cells.append(make_cell(group, "kappa = 1e-3, p_ext = 0.9 x limit, sigma = 0.15",
                           kappa=kappa, load=0.9 * limit))
    cells.append(make_cell(group, "kappa = 1e-3, p_ext = 0.99 x limit, sigma = 0.15",
                           kappa=kappa, load=0.99 * limit, expect=("undecided",)))
    cells.append(make_cell(group, f"kappa = 1e-3, p_ext = 1.1 x limit ({1.1 * limit:.4g})",
                           kappa=kappa, load=1.1 * limit, expect=("error",)))
    return cells


def _range_edges(*, full: bool = False) -> list[MapCell]:
    """The edges of the valid ranges (:data:`symbolic.errors.VALID_RANGES`) and of the box
    ``sigma*`` in ``[-0.6, 0.6]``, ``kappa`` in ``[1e-3, KAPPA_MAX_FULL]``; the quick map leaves
    out ``kappa = 1e4, sigma* = 0.6`` (its folds make it the slowest cell: 33 s on a loaded
    machine; ``kappa = 1e3, sigma* = 0.6`` is in the stiff x anisotropic set)."""
    group = "range edges"
    corners = [(1e-3, 0.15), (1e-3, 0.6), (KAPPA_MAX_FULL, 0.15), (KAPPA_MAX_FULL, -0.6),
               (1.0, -0.6)] + ([(KAPPA_MAX_FULL, 0.6)] if full else [])
    cells = [make_cell(group, f"kappa = {k:g}, sigma = {s:g}", kappa=k, sigma=s)
             for k, s in corners]
    cells += [make_cell(group, f"mu = {sign * MAGNITUDE_MAX:g}", mu=sign * MAGNITUDE_MAX,
                        expect=(outcome,))
              for sign, outcome in ((-1.0, "collapse"), (1.0, "unbounded"))]
    cells.append(make_cell(group, "t_end = 1e6", t_end=1e6))
    cells.append(make_cell(group, "t_end = 1e6, chi = 0, p_ext = -10, kappa = 1000, "
                           "sigma = 0.6", position="inside", t_end=1e6, chi=0.0, load=-10.0,
                           kappa=1e3, sigma=0.6))
    return cells


def wellposed_n(ell: float) -> int:
    """The grid of a well-posed cell: ``max(BASE_N, ceil(CELLS_PER_LENGTH / ell))``."""
    ell = check_real("ell", ell, lower=0.0, lower_open=True, upper=1.0)
    return max(BASE_N, math.ceil(CELLS_PER_LENGTH / ell - 1e-9))


def _wellposed(ells) -> list[MapCell]:
    """The well-posed model (length ``ell``, N ell >= 10) at the base point and at
    the stiff, strongly anisotropic corner where the paper's model folds."""
    group = "well-posed model"
    return [make_cell(group, f"ell = {ell:g}{where}", length=ell, n=wellposed_n(ell),
                      **changes)
            for ell in ells
            for where, changes in (("", {}), (", kappa = 1000, sigma = 0.6",
                                              {"kappa": 1e3, "sigma": 0.6}))]


def _floors(floors, stiff_floors) -> list[MapCell]:
    """Resorption floors from the paper model's ``1e-9`` to a necrotic core that keeps 10 % of
    its volume, at the base point (``floors``) and at the stiff, strongly anisotropic corner
    (``stiff_floors``)."""
    group = "resorption floor"
    cells = [make_cell(group, f"floor = {floor:g}", necrotic_floor=floor) for floor in floors]
    cells += [make_cell(group, f"floor = {floor:g}, kappa = 1000, sigma = 0.6",
                        necrotic_floor=floor, kappa=1e3, sigma=0.6) for floor in stiff_floors]
    return cells


def _grid_and_time(ns, t_ends) -> list[MapCell]:
    cells = [make_cell("grid", f"N = {n}", n=n) for n in ns]
    cells += [make_cell("end time", f"t_end = {t:g}", t_end=t,
                        expect=("undecided",) if t < 5 else None) for t in t_ends]
    return cells


def quick_map() -> list[MapCell]:
    """The default map (about 110 cells, mostly ``N = 25``; N up to 1600)."""
    return (_one_at_a_time(BASE_N, full=False) + _corners(BASE_N) + _load_chi_corners(BASE_N)
            + _stiff_anisotropic(BASE_N) + _tension_edge()
            + _grid_and_time((8, 50, 100), (1.0, 100.0))
            + _range_edges() + _wellposed((0.4, GROWTH_GRADIENT_WELL_POSED, 0.025))
            + _floors((1e-6, 1e-3, 1e-1), (1e-3, 1e-1))
            + [make_cell("grid", "N = 1600, sigma = 0", n=1600, sigma=0.0)])


def full_map() -> list[MapCell]:
    """The quick map, denser one-at-a-time variations, the corners at ``N = 100`` and
    ``N = 400``, the well-posed model down to ``ell = 0.005`` (``N = 2000``) (long)."""
    cells = (_one_at_a_time(BASE_N, full=True) + _corners(BASE_N) + _load_chi_corners(BASE_N)
             + _stiff_anisotropic(BASE_N) + _tension_edge(full=True)
             + _grid_and_time((8, 16, 50, 100, 200, 400), (1.0, 100.0))
             + _range_edges(full=True)
             + _wellposed((0.4, 0.2, GROWTH_GRADIENT_WELL_POSED, 0.05, 0.025, 0.0125, 0.00625,
                           0.005))
             + _floors((1e-6, 1e-4, 1e-3, 1e-2, 1e-1), (1e-6, 1e-4, 1e-3, 1e-2, 1e-1))
             + [make_cell("grid", "N = 1600, sigma = 0", n=1600, sigma=0.0),
                make_cell("grid", "N = 1600, well-posed ell = 0.1", n=1600,
                          length=GROWTH_GRADIENT_WELL_POSED)])
    cells += _one_at_a_time(100, full=False) + _corners(100) + _stiff_anisotropic(100)
    cells += _one_at_a_time(400, full=False) + _corners(400)
    return cells
