"""Fig. 7: how the anisotropy of the homeostatic stress moves the phase boundaries
(``fig:effect-of-sigma``).

Caption parameters: ``kappa = 1``, ``p_ext = -1``; (A) ``sigma* = 0``, the analytic "V" of the
homogeneous sphere (:mod:`analysis.reduced.regions`); (B) ``sigma* = 0.15``; (C) ``sigma* = -0.4``, with
the ``sigma* = 0`` lines dashed; black dots at ``mu* = 2, chi = 6.5``; insets: the residual stress
(the growth fields at the dot re-equilibrated with ``p_ext = 0``).

What is drawn in (B) and (C): the boundaries found by bisection on the long-time outcome of the
full spheroid (:mod:`analysis.phase.boundary`):

* red, left of the solid line: complete collapse (every cell resorbed);
* hatched, between the solid line and the dotted line: partial collapse, a body of which more
  than half (by initial volume) is resorbed; a living shell around a dead core (``sigma* > 0``) or a
  living core inside a dead shell (``sigma* < 0``);
* blue: size control with at least half of the body alive;
* yellow, right of the solid line: unbounded growth.

Choices, where the caption is silent or where the paper's model forces one:

* The paper does not say how its numerical regions were classified. With ``sigma* != 0`` collapse
  fronts run from the centre or from the edge and can stop; this package reports both the
  complete-collapse line and the "half survives" line. Which one is the paper's boundary is a
  definition, and which one converges with the grid depends on the sign of ``sigma*``
  (``docs/numerics.md``): for ``sigma* = 0.15`` the complete-collapse and unbounded lines converge
  and the survival line drifts with the grid-dependent resorbed core (+0.1 per doubling of N at
  ``chi = 6.5``); for ``sigma* = -0.4`` the survival line is robust and the complete-collapse line
  jumps (it tracks the survival of the last central cell).
* draft: ``N = 16``, ``chi`` in ``{0, 2, 6.5, 10}``, bisection tolerance 0.05, two worker
  processes; paper: ``N = 50``, ``chi`` in ``{0, 0.5, 1, 2, ..., 10}``, tolerance ``1e-3``. Both
  use the result cache (``SIZECONTROL_CACHE`` or ``~/.cache/sizecontrol``), so a repeated build
  is instant.
* Unbounded growth lies above the survival line whatever was resorbed; where no bounded state
  keeps half of the body (small ``chi``, for ``sigma* = -0.4`` at ``chi <= 1``: below the
  unbounded line all cells but the central one are resorbed) the survival line *is* the
  unbounded line (:mod:`analysis.phase.boundary`, "Survival and unbounded growth"), there is no
  surviving size control and the blue band is empty there.
* The insets use ``N = 25`` (draft) / ``N = 100`` (paper) runs from a uniform start and show the
  living cells only (resorbed cells are crushed remnants). They sit in the empty top of the
  size-control region, clear of the boundaries.
* Undecided boundary points are drawn as their bracket so far (open circles joined by a bar), and
  regions are filled only between rows whose three lines all converged. The draft and the paper
  build have none (docs/figures.md): the points at ``chi <= 1`` and ``chi = 9, 10`` of the
  ``sigma* = -0.4`` panel that were undecided had three causes, a crushed shell counted as living
  around a growing core, the survival search going on among unbounded runs, and a damping of
  dead cells that switched with the sign of their volumetric rate (docs/numerics.md, "Why the
  survival rows stayed undecided").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.phase.boundary import BoundaryProblem
from analysis.phase.sweep import boundary_sweep
from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import REGIME_COLORS, regions
from analysis.runtime.cache import ResultCache
from spheroid.parameters import SpheroidParameters
from spheroid.presets import preset
from spheroid.scenarios import FIG6, FIG7_MARK, FIG7_SIGMAS
from spheroid.solver import simulate
from symbolic.errors import check_int

from ._common import check_quality, new_figure, save

__all__ = ["SIGMAS", "MARK", "SETTINGS", "SigmaPanel", "Fig7Data", "compute", "plot"]

SIGMAS = FIG7_SIGMAS
#: the black dot of the caption: (mu*, chi)
MARK = FIG7_MARK
KAPPA, LOAD = FIG6.params.kappa, FIG6.params.load
#: the sweeps: the paper quality bisects on the grid and bracket width of the ``default`` preset
#: (an ``accurate`` sweep at N = 200 would take hours); the draft is a coarser sketch than any
#: preset (N = 16, four chi, bracket 0.05)
SETTINGS = {
    "draft": {"n": 16, "chi": (0.0, 2.0, 6.5, 10.0), "tol": 0.05, "jobs": 2, "inset_n": 25},
    "paper": {"n": preset("default").n,
              "chi": (0.0, 0.5) + tuple(float(c) for c in range(1, 11)),
              "tol": preset("default").boundary_tol, "jobs": 2, "inset_n": 100},
}


@dataclass(frozen=True, eq=False)
class SigmaPanel:
    """Numeric boundaries for one ``sigma*`` and the residual stress at the marked point."""

    sigma: float
    n: int
    chi: np.ndarray
    mu_collapse: np.ndarray
    mu_survival: np.ndarray
    mu_unbounded: np.ndarray
    converged: np.ndarray  # all three boundaries converged at this chi
    undecided: tuple  # (chi, side, lo, hi, reason) of every boundary point left undecided
    inset_r: np.ndarray
    inset_t_r: np.ndarray
    inset_t_theta: np.ndarray
    hoop_edge: float
    hoop_centre: float
    inset_outcome: str


@dataclass(frozen=True, eq=False)
class Fig7Data:
    analytic_chi: np.ndarray
    analytic_collapse: np.ndarray
    analytic_unbounded: np.ndarray
    panels: tuple[SigmaPanel, ...]
    seconds: float


def _panel(sigma: float, settings: dict, cache: ResultCache, jobs: int) -> SigmaPanel:
    problem = BoundaryProblem(chi=settings["chi"][0], sigma=sigma, kappa=KAPPA, load=LOAD,
                              n=settings["n"])
    sweep = boundary_sweep(problem, settings["chi"], tol=settings["tol"], cache=cache,
                           jobs=jobs, survival=True, progress=True)
    rows = sweep.rows()
    ok = np.array([all(s == "converged" for s in r["status"]) for r in rows])
    values = lambda key: np.array([r[key] if r[key] is not None else 0.0  # noqa: E731
                                   for r in rows], float)
    undecided = tuple((float(c), side, p.bracket[0], p.bracket[1], p.reason)
                      for (c, side), p in sorted(sweep.points.items())
                      if p.status != "converged")
    run = simulate(SpheroidParameters(mu=MARK[0], chi=MARK[1], sigma=sigma, kappa=KAPPA,
                                      load=LOAD), n=settings["inset_n"], t_end=5000)
    unloaded = run.unloaded()
    keep = unloaded.living
    return SigmaPanel(sigma, settings["n"], np.array(sweep.chi), values("mu_collapse"),
                      values("mu_survival"), values("mu_unbounded"), ok, undecided,
                      unloaded.r[keep],
                      unloaded.t_r[keep], unloaded.t_theta[keep], unloaded.hoop_stress_edge,
                      unloaded.hoop_stress_centre, run.outcome)


def compute(quality: str = "draft", *, cache: ResultCache | None = None,
            jobs: int | None = None) -> Fig7Data:
    """Analytic diagram and, for each ``sigma*`` of the caption, the numeric boundaries.

    Parameters
    ----------
    cache : where the boundary runs are kept (default: the default :class:`ResultCache`).
    jobs : worker processes of the boundary sweeps (default: the ``jobs`` of
        :data:`SETTINGS`).
    """
    import time

    settings = SETTINGS[check_quality(quality)]
    cache = ResultCache() if cache is None else cache
    jobs = settings["jobs"] if jobs is None else check_int("jobs", jobs, lower=1)
    start = time.perf_counter()
    model = ReducedModel("sphere", kappa=KAPPA, load=LOAD)
    analytic = regions(model, np.linspace(0.0, 10.0, 101))
    panels = tuple(_panel(sigma, settings, cache, jobs) for sigma in SIGMAS)
    return Fig7Data(analytic.chi, analytic.mu_collapse, analytic.mu_unbounded, panels,
                    time.perf_counter() - start)


def _draw_regions(ax, chi, lower, middle, upper, mu_range):
    lo, hi = mu_range
    ax.fill_betweenx(chi, lo, lower, color=REGIME_COLORS["collapse"], lw=0, label="collapse")
    ax.fill_betweenx(chi, lower, middle, facecolor=REGIME_COLORS["collapse"], alpha=0.45,
                     hatch="///", edgecolor="0.5", lw=0, label="partial collapse")
    ax.fill_betweenx(chi, middle, upper, color=REGIME_COLORS["size_control"], lw=0,
                     label="size control")
    ax.fill_betweenx(chi, upper, hi, color=REGIME_COLORS["unbounded"], lw=0,
                     label="unbounded growth")


def _draw_undecided(ax, panel: SigmaPanel) -> None:
    """The points of a row that is not complete: converged ones as dots, undecided ones as their
    bracket so far (open circles joined by a bar), so that a gap in the regions is explained."""
    if not panel.undecided:
        return
    sides = {"collapse": panel.mu_collapse, "survival": panel.mu_survival,
             "unbounded": panel.mu_unbounded}
    open_rows = {c for c, *_ in panel.undecided}
    for k, c in enumerate(panel.chi):
        if c not in open_rows:
            continue
        missing = {side for cc, side, *_ in panel.undecided if cc == c}
        for side, values in sides.items():
            if side not in missing:
                ax.plot([values[k]], [c], "k.", ms=4)
    label = "undecided (bracket so far)"
    for c, side, lo, hi, _ in panel.undecided:
        if lo is None or hi is None:
            continue
        ax.plot([lo, hi], [c, c], "-", color="0.15", lw=1.6, marker="o", mfc="white", ms=4,
                label=label)
        label = None


def plot(data: Fig7Data, path):
    """Three region diagrams with residual-stress insets; writes PNG and PDF."""
    fig = new_figure((13.5, 4.6))
    axes = fig.subplots(1, 3)
    mu_range = (-1.5, 6.0)
    chi = data.analytic_chi
    ax = axes[0]
    collapse, unbounded = data.analytic_collapse, data.analytic_unbounded
    _draw_regions(ax, chi, collapse, collapse, unbounded, mu_range)
    ax.plot(collapse, chi, "k-", lw=0.8)
    ax.plot(unbounded, chi, "k-", lw=0.8)
    ax.set_title(r"A   $\hat\sigma^*=0$ (analytic, homogeneous sphere)", fontsize=10, loc="left")
    for ax, panel, letter in zip(axes[1:], data.panels, "BC"):
        c = panel.chi[panel.converged]
        lower, upper = panel.mu_collapse[panel.converged], panel.mu_unbounded[panel.converged]
        # no surviving size control where the survival line passes the unbounded line
        middle = np.minimum(panel.mu_survival[panel.converged], upper)
        _draw_regions(ax, c, lower, middle, upper, mu_range)
        ax.plot(lower, c, "k.-", lw=0.9, ms=4)
        ax.plot(middle, c, "k.:", lw=0.9, ms=4)
        ax.plot(upper, c, "k.-", lw=0.9, ms=4)
        ax.plot(collapse, chi, "--", color="0.3", lw=0.9, label=r"$\hat\sigma^*=0$")
        ax.plot(unbounded, chi, "--", color="0.3", lw=0.9)
        ax.set_title(rf"{letter}   $\hat\sigma^*={panel.sigma:g}$ (numeric, N = {panel.n})",
                     fontsize=10, loc="left")
        _draw_undecided(ax, panel)
        inset = ax.inset_axes([0.36, 0.76, 0.36, 0.2])  # in the empty top of size control
        inset.plot(panel.inset_r, panel.inset_t_theta, "k--", lw=1, label=r"$\hat T_\theta$")
        inset.plot(panel.inset_r, panel.inset_t_r, "k-", lw=1, label=r"$\hat T_R$")
        inset.axhline(0.0, color="0.6", lw=0.6)
        inset.set_title("residual stress at the dot", fontsize=6.5, pad=2)
        inset.tick_params(labelsize=6)
        inset.set_xlabel(r"$\hat r$", fontsize=7, labelpad=1)
        inset.legend(fontsize=6, loc="best", frameon=False)
        inset.set_facecolor("white")
    for ax in axes:
        ax.plot([MARK[0]], [MARK[1]], "ko", ms=5)
        ax.set_xlim(*mu_range)
        ax.set_ylim(0.0, 10.0)
        ax.set_xlabel(r"$\hat\mu^*$")
    axes[0].set_ylabel(r"$\hat\chi$")
    handles, labels = [], []
    for ax in axes[1:]:  # panel C may have the undecided marker that B lacks
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=6, fontsize=8, frameon=False)
    fig.subplots_adjust(left=0.05, right=0.99, top=0.92, bottom=0.2, wspace=0.18)
    return save(fig, path)
