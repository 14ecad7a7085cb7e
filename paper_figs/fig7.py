"""Fig. 7: how the anisotropy of the homeostatic stress moves the phase boundaries
(``fig:effect-of-sigma``).

Caption parameters: ``kappa = 1``, ``p_ext = -1``; (A) ``sigma* = 0``, the analytic "V" of the
homogeneous sphere (:mod:`analysis.reduced.regions`); (B) ``sigma* = 0.15``; (C) ``sigma* = -0.4``, with
the ``sigma* = 0`` lines dashed; black dots at ``mu* = 2, chi = 6.5``; insets: the residual stress
(the growth fields at the dot re-equilibrated with ``p_ext = 0``), drawn as small panels below B
and C.

(B) and (C) draw two models: the paper's model, boundaries by bisection on the long-time outcome
(:mod:`analysis.phase.boundary`) at one grid, its collapse and survival lines labelled
"grid-dependent"; and, bold purple, the well-posed model (gradient length ``ell_g =``
:data:`GROWTH_GRADIENT`) on two grids resolving ``ell_g``
(:data:`spheroid.results.grid_dependence.RESOLVED_CELLS`), with, in the paper build, the
family :data:`ELL_FAMILY` and its law (:mod:`symbolic.ell_law` in (B), ``A + C ell`` in (C)).

What each line and region is, the grids, tolerances and ``chi`` lists of the draft and paper
builds, and every choice where the caption is silent: docs/figures.md, "Fig. 7: what is drawn,
and the choices (`paper_figs/fig7.py`)"; the measured differences: docs/figures.md, "Fig. 7B/C:
which model each line uses".
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from analysis.phase.boundary import BoundaryProblem, find_boundary
from analysis.phase.sweep import boundary_sweep
from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import REGIME_COLORS, regions
from analysis.runtime.cache import ResultCache
from analysis.runtime.parallel import process_pool
from spheroid.results.grid_dependence import line_grid_dependence
from spheroid.model.parameters import GROWTH_GRADIENT_WELL_POSED, SpheroidParameters
from spheroid.integrate.options import RunOptions
from spheroid.integrate.presets import preset
from spheroid.model.scenarios import FIG6, FIG7_MARK, FIG7_SIGMAS
from spheroid.solver import simulate
from symbolic.errors import check_int

from ._common import WELL_POSED_COLOR, WELL_POSED_GRIDS, check_quality, new_figure, save

__all__ = ["SIGMAS", "MARK", "SETTINGS", "GROWTH_GRADIENT", "ELL_FAMILY", "EllFamily",
           "WellPosedLines", "SigmaPanel",
           "Fig7Data", "compute", "plot"]

SIGMAS = FIG7_SIGMAS
#: the black dot of the caption: (mu*, chi)
MARK = FIG7_MARK
KAPPA, LOAD = FIG6.params.kappa, FIG6.params.load
#: shorter gradient lengths whose collapse lines are drawn thin in (B) and (C) of the paper build,
#: with the ell-law
ELL_FAMILY = (0.05, 0.025)
#: the sweeps: the paper quality bisects on the grid and bracket width of the ``default`` preset
#: (an ``accurate`` sweep at N = 200 would take hours); the draft is a coarser sketch than any
#: preset (N = 16, four chi, bracket 0.05)
SETTINGS = {
    "draft": {"n": 16, "chi": (0.0, 2.0, 6.5, 10.0), "tol": 0.05, "jobs": 2, "inset_n": 25,
              "wellposed_n": WELL_POSED_GRIDS["draft"], "wellposed_chi": (2.0, 10.0),
              "wellposed_tol": 1e-2},
    "paper": {"n": preset("default").n,
              "chi": (0.0, 0.5) + tuple(float(c) for c in range(1, 11)),
              "tol": preset("default").boundary_tol, "jobs": 2, "inset_n": 100,
              "wellposed_n": WELL_POSED_GRIDS["paper"],
              "wellposed_chi": (0.5,) + tuple(float(c) for c in range(1, 11)),
              "wellposed_tol": 1e-4, "ell_family": ELL_FAMILY,
              "fold_chi": tuple(0.5 + 0.25 * k for k in range(39))},
}
#: gradient length ``ell_g`` of the well-posed growth law drawn in bold in (B) and (C)
#: (:meth:`~spheroid.model.parameters.SpheroidParameters.well_posed`)
GROWTH_GRADIENT = GROWTH_GRADIENT_WELL_POSED


def _point(chi: float, sigma: float) -> SpheroidParameters:
    """The paper model's point of a panel at ``chi`` (``mu*`` is the one varied)."""
    return SpheroidParameters(chi=chi, sigma=sigma, kappa=KAPPA, load=LOAD)


@dataclass(frozen=True, eq=False)
class WellPosedLines:
    """Collapse and unbounded lines of the well-posed model of gradient length ``length`` on two
    grids: rows of ``mu_collapse`` and ``mu_unbounded`` are ``n[0]`` and ``n[1]``."""

    length: float
    n: tuple[int, int]
    tol: float
    chi: np.ndarray
    mu_collapse: np.ndarray  # shape (2, len(chi))
    mu_unbounded: np.ndarray
    converged: np.ndarray  # both sides converged on both grids at this chi
    #: side -> why the line on the coarser grid is not grid-converged (None for both sides:
    #: ``ell_g`` resolved), from :func:`spheroid.results.grid_dependence.line_grid_dependence`
    grid_dependent: dict
    #: the collapse line as a continuous curve on the finer grid (paper build): the witnessed
    #: fold followed in chi (:func:`analysis.phase.fold_curve.fold_curve`); None in the draft
    fold_chi: np.ndarray | None = None
    fold_mu: np.ndarray | None = None

    def difference(self, side: str) -> float:
        """Largest ``|mu(n[1]) - mu(n[0])|`` of a side over the converged rows."""
        values = {"collapse": self.mu_collapse, "unbounded": self.mu_unbounded}[side]
        ok = self.converged
        return float(np.max(np.abs(values[1, ok] - values[0, ok]))) if ok.any() else 0.0


@dataclass(frozen=True, eq=False)
class EllFamily:
    """The well-posed collapse line at shorter lengths (:data:`ELL_FAMILY`), by fold
    continuation with a witness run: ``mu_collapse[i, k]`` at ``ells[i]``, ``chi[k]`` (NaN where
    the fold was not confirmed), on ``n[i]`` cells; ``law[i, k]`` the ell-law's prediction there
    (NaN where it has none): for ``sigma* > 0`` from the bold line's fold state at ``chi[k]``
    (:class:`symbolic.ell_law.CentreLaw`), for ``sigma* < 0`` the line ``A + C ell`` through
    the bold line and the first length, so only the shorter lengths are predicted."""

    ells: tuple
    n: tuple
    chi: np.ndarray
    mu_collapse: np.ndarray
    law: np.ndarray


def _law_from_bold_line(sigma: float, lines: WellPosedLines, chi: float, ells) -> np.ndarray:
    """The ell-law at ``ells`` through the bold line's fold at ``chi``: its centre ``J_c`` from
    one run one bracket width above the line on the finer grid."""
    from analysis.studies.ell_law import centre_state
    from symbolic.ell_law import CentreLaw

    k = int(np.flatnonzero(lines.chi == chi)[0])
    if not lines.converged[k]:
        return np.full(len(ells), np.nan)
    mu = float(lines.mu_collapse[1, k]) + lines.tol
    state = centre_state(replace(_point(chi, sigma), mu=mu).well_posed(lines.length),
                         lines.n[1])
    if state["J"] is None:
        return np.full(len(ells), np.nan)
    law = CentreLaw(sigma).constants_from([(lines.length, mu, state["J"])])
    return np.array([law(ell) for ell in ells])


def _with_fold_line(sigma: float, lines: WellPosedLines, settings: dict) -> WellPosedLines:
    """``lines`` with the collapse line as the witnessed fold followed over
    ``settings["fold_chi"]`` on the finer grid (unchanged without that setting); only points
    whose witness collapses completely are kept."""
    from analysis.phase.fold_curve import fold_curve

    values = settings.get("fold_chi")
    if not values:
        return lines
    problem = BoundaryProblem(_point(float(values[0]), sigma).well_posed(lines.length),
                              RunOptions(n=lines.n[1]))
    rows = [r for r in fold_curve(problem, "chi", list(values)).to_records()
            if r["status"] == "fold_collapse"]
    return replace(lines, fold_chi=np.array([r["value"] for r in rows]),
                   fold_mu=np.array([r["mu_collapse"] for r in rows]))


def _surface_law(lines: WellPosedLines, ells, values: np.ndarray) -> np.ndarray:
    """``sigma* < 0``: ``A + C ell`` through the bold line (at ``lines.length``) and the first
    length of the family, at every length (the first row is the fit itself: NaN)."""
    bold = np.where(lines.converged, lines.mu_collapse[1], np.nan)
    slope = (values[0] - bold) / (ells[0] - lines.length)
    law = np.array([bold + slope * (ell - lines.length) for ell in ells])
    law[0] = np.nan
    return law


def _family(sigma: float, lines: WellPosedLines, settings: dict,
            cache: ResultCache) -> EllFamily | None:
    """:class:`EllFamily` of a numeric panel (None without :data:`ELL_FAMILY` in
    ``settings``)."""
    from analysis.phase.continuation import continuation_rows
    from analysis.studies.ell_law import grid_for

    ells = tuple(settings.get("ell_family", ()))
    if sigma == 0 or not ells:
        return None
    chi = np.array(settings["wellposed_chi"], float)
    values = np.full((len(ells), len(chi)), np.nan)
    for i, ell in enumerate(ells):
        problem = BoundaryProblem(_point(float(chi[0]), sigma).well_posed(ell),
                                  RunOptions(n=grid_for(ell)))
        for k, row in enumerate(continuation_rows(problem, chi, cache=cache)):
            if row["status"] in ("fold", "fold_collapse"):
                values[i, k] = row["mu_collapse"]
    if sigma > 0:
        law = np.column_stack([_law_from_bold_line(sigma, lines, float(c), ells)
                               for c in chi])
    else:  # the bold line is on the same chi (``wellposed_chi``)
        law = _surface_law(lines, ells, values)
    return EllFamily(ells, tuple(grid_for(e) for e in ells), chi, values, law)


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
    wellposed: WellPosedLines
    #: side -> why the paper model's line at ``n`` is not grid-converged (None: it converges),
    #: from :func:`spheroid.results.grid_dependence.line_grid_dependence`
    grid_dependent: dict
    #: the well-posed collapse line at shorter lengths (None for ``sigma* <= 0``)
    family: EllFamily | None = None


@dataclass(frozen=True, eq=False)
class Fig7Data:
    analytic_chi: np.ndarray
    analytic_collapse: np.ndarray
    analytic_unbounded: np.ndarray
    panels: tuple[SigmaPanel, ...]
    seconds: float


def _wellposed_task(args) -> tuple[dict, dict]:
    """Module-level worker: one side of the well-posed model at one ``chi`` on both grids, as
    plain data. The finer grid starts from the coarser grid's point (its line moves by less
    than the tolerance), with a first step of twice the tolerance; both are cached as the
    sweeps' points are (:func:`analysis.phase.sweep.boundary_sweep`)."""
    problem, fine_n, side, tol, cache_root, use_cache = args
    cache = ResultCache(cache_root, enabled=use_cache)

    def point(here, start, step):
        key = {"problem": here.key(), "side": side, "tol": tol, "strategy": "secant",
               "start": start, "start_step": step}
        return cache.get_or_compute(
            "boundary", key, lambda: find_boundary(here, side, tol=tol, cache=cache,
                                                   start=start, start_step=step).as_dict())

    coarse = point(problem, None, None)
    start = coarse["mu"] if coarse["status"] == "converged" else None
    fine = point(problem.varied(n=fine_n), start, None if start is None else 2.0 * tol)
    return coarse, fine


def _wellposed_tasks(sigma: float, settings: dict, cache: ResultCache) -> list[tuple]:
    coarse_n, fine_n = settings["wellposed_n"]
    return [(BoundaryProblem(_point(chi, sigma).well_posed(GROWTH_GRADIENT),
                             RunOptions(n=coarse_n)), fine_n, side,
             float(settings["wellposed_tol"]), str(cache.root), cache.enabled)
            for chi in settings["wellposed_chi"] for side in ("collapse", "unbounded")]


def _wellposed(tasks: list[tuple], results: list[tuple[dict, dict]],
               settings: dict) -> WellPosedLines:
    """The collapse and unbounded lines of the regularised growth law on the two grids of
    ``settings`` from the results of :func:`_wellposed_task` (collapse = survival there away
    from ``chi = 0``, module docstring)."""
    chi = np.array(settings["wellposed_chi"], float)
    values = {side: np.zeros((2, len(chi))) for side in ("collapse", "unbounded")}
    ok = np.ones(len(chi), bool)
    for (problem, _, side, *_), pair in zip(tasks, results):
        k = int(np.flatnonzero(chi == problem.chi)[0])
        for g, point in enumerate(pair):
            if point["status"] == "converged":
                values[side][g, k] = point["mu"]
            else:
                ok[k] = False
    flags = {side: line_grid_dependence(tasks[0][0].params_at(0.0), side, n=tasks[0][0].n)
             for side in ("collapse", "unbounded")}
    return WellPosedLines(GROWTH_GRADIENT, tuple(settings["wellposed_n"]),
                          settings["wellposed_tol"], chi, values["collapse"],
                          values["unbounded"], ok, flags)


def _panel(sigma: float, settings: dict, cache: ResultCache, workers: dict,
           wellposed: WellPosedLines | None) -> SigmaPanel:
    problem = BoundaryProblem.of(chi=settings["chi"][0], sigma=sigma, kappa=KAPPA, load=LOAD,
                              n=settings["n"])
    sweep = boundary_sweep(problem, settings["chi"], tol=settings["tol"], cache=cache,
                           survival=True, progress=True, **workers)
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
                      unloaded.hoop_stress_centre, run.outcome,
                      wellposed,
                      {side: line_grid_dependence(problem.params_at(0.0), side, n=settings["n"])
                       for side in ("collapse", "survival", "unbounded")})


def compute(quality: str = "draft", *, cache: ResultCache | None = None,
            jobs: int | None = None) -> Fig7Data:
    """Analytic diagram and, for each ``sigma*`` of the caption, the numeric boundaries.

    Parameters
    ----------
    cache : where the boundary runs are kept (default: the default :class:`ResultCache`).
    jobs : worker processes of the boundary searches, one pool shared by the paper model's
        sweeps and the well-posed model's points (default: the ``jobs`` of :data:`SETTINGS`).
    """
    import time

    settings = SETTINGS[check_quality(quality)]
    cache = ResultCache() if cache is None else cache
    jobs = settings["jobs"] if jobs is None else check_int("jobs", jobs, lower=1)
    start = time.perf_counter()
    model = ReducedModel("sphere", kappa=KAPPA, load=LOAD)
    analytic = regions(model, np.linspace(0.0, 10.0, 101))
    tasks = {sigma: _wellposed_tasks(sigma, settings, cache) for sigma in SIGMAS}
    if jobs == 1:
        panels = tuple(_panel(sigma, settings, cache, {"jobs": 1},
                              _wellposed(tasks[sigma], [_wellposed_task(t) for t in tasks[sigma]],
                                         settings))
                       for sigma in SIGMAS)
    else:  # one pool for every sweep (starting a pool costs about a second); the well-posed
        # points are queued first and fill the pool while the paper model's sweeps finish
        with process_pool(jobs) as pool:
            futures = {sigma: [pool.submit(_wellposed_task, t) for t in tasks[sigma]]
                       for sigma in SIGMAS}
            try:
                partial = [_panel(sigma, settings, cache, {"executor": pool}, None)
                           for sigma in SIGMAS]
                panels = tuple(
                    replace(panel, wellposed=_wellposed(
                        tasks[panel.sigma], [f.result() for f in futures[panel.sigma]],
                        settings))
                    for panel in partial)
            except BaseException:
                for f in (f for group in futures.values() for f in group):
                    f.cancel()
                raise
    panels = tuple(replace(panel, wellposed=_with_fold_line(panel.sigma, panel.wellposed,
                                                            settings))
                   for panel in panels)
    panels = tuple(replace(panel, family=_family(panel.sigma, panel.wellposed, settings, cache))
                   for panel in panels)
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


def _draw_paper_lines(ax, panel: SigmaPanel, chi, lower, middle, upper) -> None:
    """The paper model's lines, thin: solid where grid-converged, dash-dotted (collapse) or
    dotted (survival) where :func:`spheroid.results.grid_dependence.line_grid_dependence` flags them."""
    styles = {"collapse": "-.", "survival": ":", "unbounded": "-"}
    for side, values in (("collapse", lower), ("survival", middle), ("unbounded", upper)):
        dependent = panel.grid_dependent[side] is not None
        style = styles[side] if dependent else "-"
        label = (f"paper model, N = {panel.n}: {side}"
                 + (", grid-dependent" if dependent else ", grid-converged"))
        ax.plot(values, chi, style, color="k", lw=0.8, marker=".", ms=3.5, label=label)


def _draw_wellposed(ax, lines: WellPosedLines, note_ax) -> None:
    """The well-posed model's lines in bold (the finer grid), with the band between the two
    grids' values; a ``chi`` where a point stayed undecided on either grid is left out (none in
    the draft or the paper build, docs/figures.md)."""
    ok = lines.converged
    c = lines.chi[ok]
    coarse, fine = lines.n
    for k, (side, values) in enumerate((("collapse", lines.mu_collapse),
                                        ("unbounded", lines.mu_unbounded))):
        a, b = values[0, ok], values[1, ok]
        ax.fill_betweenx(c, np.minimum(a, b), np.maximum(a, b), color=WELL_POSED_COLOR,
                         alpha=0.5, lw=1.2, edgecolor=WELL_POSED_COLOR,
                         label=None if k else f"well-posed: band N = {coarse} vs {fine}")
        if side == "collapse" and lines.fold_chi is not None:
            ax.plot(lines.fold_mu, lines.fold_chi, "-", color=WELL_POSED_COLOR, lw=2.4,
                    solid_capstyle="round")
            ax.plot(b, c, "o", color=WELL_POSED_COLOR, ms=3.5, label=(
                rf"well-posed, N = {fine}: collapse by secant (dots), continued fold (line)"))
            continue
        folded = lines.fold_chi is not None
        labelled = k == 1 if folded else k == 0
        sides = "unbounded" if folded else "collapse, unbounded"
        ax.plot(b, c, "-", color=WELL_POSED_COLOR, lw=2.4, solid_capstyle="round",
                label=(rf"well-posed model ($\ell_g$ = {lines.length:g}), N = {fine}: "
                       f"{sides}") if labelled else None)
    text = (rf"well-posed, N = {coarse} vs {fine}:" "\n"
            rf"collapse $|\Delta\hat\mu^*| \leq$ {lines.difference('collapse'):.1e}" "\n"
            rf"unbounded $|\Delta\hat\mu^*| \leq$ {lines.difference('unbounded'):.1e}" "\n"
            rf"(bisection brackets $\leq$ {lines.tol:g})")
    note_ax.text(0.0, 0.0, text, transform=note_ax.transAxes, ha="left", va="bottom",
                 fontsize=7, color="#3b1a56")


def _draw_family(ax, panel: SigmaPanel) -> None:
    """The family of shorter lengths (thin dashed) and the ell-law through the bold line's
    folds (dotted)."""
    family = panel.family
    if family is None:
        return
    dashes = ((0, (6, 2)), (0, (2, 1.5)))
    for i, ell in enumerate(family.ells):
        have = np.isfinite(family.mu_collapse[i])
        ax.plot(family.mu_collapse[i, have], family.chi[have], linestyle=dashes[i % 2],
                color=WELL_POSED_COLOR, lw=1.3,
                label=rf"well-posed collapse, $\ell_g$ = {ell:g} (N = {family.n[i]})")
        # the law only where it leaves a band below the bold unbounded line (the unbounded
        # line hardly moves with ell: docs/numerics.md)
        unbounded = np.interp(family.chi, panel.wellposed.chi, panel.wellposed.mu_unbounded[1])
        predicted = np.isfinite(family.law[i]) & (family.law[i] < unbounded)
        ax.plot(family.law[i, predicted], family.chi[predicted], ":", color="0.25", lw=1.0,
                label=(rf"ell-law from the fold at $\ell_g$ = {panel.wellposed.length:g}"
                       if panel.sigma > 0 else
                       rf"$A + C\ell_g$ through $\ell_g$ = {panel.wellposed.length:g}, "
                       f"{family.ells[0]:g}") if i == int(panel.sigma < 0) else None)


def plot(data: Fig7Data, path):
    """Three region diagrams; below B and C the residual stress at the dot (the caption's
    insets, drawn beside the diagrams so that nothing covers their lines) and the well-posed
    model's grid differences; the legend below. Writes PNG and PDF."""
    fig = new_figure((13.5, 7.2))
    grid = fig.add_gridspec(2, 3, height_ratios=[3.4, 1.0], left=0.05, right=0.99, top=0.95,
                            bottom=0.19, wspace=0.18, hspace=0.42)
    axes = [fig.add_subplot(grid[0, i]) for i in range(3)]
    mu_range = (-1.5, 6.0)
    chi = data.analytic_chi
    ax = axes[0]
    collapse, unbounded = data.analytic_collapse, data.analytic_unbounded
    _draw_regions(ax, chi, collapse, collapse, unbounded, mu_range)
    ax.plot(collapse, chi, "k-", lw=0.8)
    ax.plot(unbounded, chi, "k-", lw=0.8)
    ax.set_title(r"A   $\hat\sigma^*=0$ (analytic, homogeneous sphere)", fontsize=10, loc="left")
    for column, (ax, panel, letter) in enumerate(zip(axes[1:], data.panels, "BC"), start=1):
        c = panel.chi[panel.converged]
        lower, upper = panel.mu_collapse[panel.converged], panel.mu_unbounded[panel.converged]
        # no surviving size control where the survival line passes the unbounded line
        middle = np.minimum(panel.mu_survival[panel.converged], upper)
        below = grid[1, column].subgridspec(1, 2, width_ratios=[1.25, 1.0], wspace=0.08)
        inset, note = fig.add_subplot(below[0, 0]), fig.add_subplot(below[0, 1])
        note.set_axis_off()
        _draw_regions(ax, c, lower, middle, upper, mu_range)
        _draw_paper_lines(ax, panel, c, lower, middle, upper)
        ax.plot(collapse, chi, "--", color="0.3", lw=0.9, label=r"$\hat\sigma^*=0$ (analytic)")
        ax.plot(unbounded, chi, "--", color="0.3", lw=0.9)
        _draw_wellposed(ax, panel.wellposed, note)
        _draw_family(ax, panel)
        ax.set_title(rf"{letter}   $\hat\sigma^*={panel.sigma:g}$ (regions: paper model, "
                     rf"N = {panel.n})", fontsize=10, loc="left")
        _draw_undecided(ax, panel)
        inset.plot(panel.inset_r, panel.inset_t_theta, "k--", lw=1, label=r"$\hat T_\theta$")
        inset.plot(panel.inset_r, panel.inset_t_r, "k-", lw=1, label=r"$\hat T_R$")
        inset.axhline(0.0, color="0.6", lw=0.6)
        inset.set_title(f"{letter}: residual stress at the dot (paper model)", fontsize=7.5,
                        loc="left", pad=3)
        inset.tick_params(labelsize=7)
        inset.set_xlabel(r"$\hat r$ (unloaded)", fontsize=7.5, labelpad=1)
        inset.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.05), frameon=False,
                     ncol=2)
    for ax in axes:
        ax.plot([MARK[0]], [MARK[1]], "ko", ms=5)
        ax.set_xlim(*mu_range)
        ax.set_ylim(0.0, 10.0)
        ax.set_xlabel(r"$\hat\mu^*$", labelpad=1)
    axes[0].set_ylabel(r"$\hat\chi$")
    handles, labels = [], []
    for ax in axes[1:]:  # panel C may have the undecided marker that B lacks
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=7.5, frameon=False)
    return save(fig, path)
