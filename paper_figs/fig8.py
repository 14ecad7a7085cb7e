"""Fig. 8: transient dynamics and the necrotic core (``fig:necrotic-core``).

Caption parameters, both panels: ``p_ext = 0``, ``kappa = 1``, ``chi = 10``; **A**
``mu* = 4.5``, ``sigma* = 0.49`` (size-control side), **B** ``mu* = 6.5``, ``sigma* = 0.52``
(unbounded growth). The full radial spheroid (:func:`spheroid.solver.simulate`, BDF, time
of the tensor growth law) from the uniform start ``|G| = 1``. The *necrotic core* is
``SpheroidRun.necrotic_radius``: the resorbed core with the connected region around it where
``d log|G|/dt < -1e-4`` (the paper: ``d|G|/dt < 0``). 100 points are marked uniformly at random
in the initial ball (``SpheroidRun.material_points(100, seed=0)``).

Drawn: **the well-posed model** (``ell_g =`` :data:`GROWTH_GRADIENT`) on the fine grid of
:data:`WELL_POSED_N` (purple), every panel stating its largest difference to the coarse grid
(:class:`WindowDifference`), and **the paper's model** (singular centre) thinly at
:data:`PAPER_MODEL_N` cells. **A** ``0 <= t <= 10``: body radius, material paths, necrotic
radius and cross-sections, and beside it the long times up to ``t = 1000`` (not in the paper);
**B** the window ``0 <= t <= 0.35`` and the whole run until ``V > 1e4 V0`` (:data:`OUTCOME_B`).

The panels in detail, why the well-posed model, what matches the caption and where the models
differ: docs/figures.md, Fig. 8 (the numbers and the commands that re-run them: docs/numerics.md,
"Figs. 6, 8 and Table 1 on two grids").
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from spheroid.integrate.outcome import OutcomeOptions
from spheroid.model.parameters import GROWTH_GRADIENT_WELL_POSED, SpheroidParameters
from spheroid.model.scenarios import FIG8A, FIG8B
from spheroid.solver import simulate

from ._common import (
    PAPER_MODEL_COLOR,
    PAPER_MODEL_N,
    WELL_POSED_COLOR,
    WELL_POSED_GRIDS,
    check_quality,
    model_text,
    new_figure,
    save,
)

__all__ = ["CHI", "GROWTH_GRADIENT", "KAPPA", "LOAD", "MU_A", "MU_B", "PAPER_MODEL_N", "SIGMA_A",
           "SIGMA_B", "WELL_POSED_N", "WINDOW_A", "WINDOW_B", "Fig8Case", "Fig8Data",
           "FrontStudy", "WindowDifference", "compute", "parameters", "plot"]

#: the caption's parameters (:data:`spheroid.model.scenarios.FIG8A`, :data:`spheroid.model.scenarios.FIG8B`)
CHI, KAPPA, LOAD = FIG8A.params.chi, FIG8A.params.kappa, FIG8A.params.load
MU_A, SIGMA_A = FIG8A.params.mu, FIG8A.params.sigma
MU_B, SIGMA_B = FIG8B.params.mu, FIG8B.params.sigma
G0 = 1.0
#: time windows drawn (A: the caption's transient to t ~ 8.5; B: before the paper's model's
#: necrotic core)
WINDOW_A = FIG8A.t_end
WINDOW_B = 0.35
SNAPSHOTS_A = (0.0, 0.3, 1.4, 4.0, 8.5)
SNAPSHOTS_B = (0.0, 0.12, 0.24, 0.35)
#: stored times of a window (the runs store exactly these times, ``t_eval``, so that two grids
#: are compared at the same times; each stored time costs an elastic solve): this many uniform
#: steps over the first 5 % of the window, where the body grows fastest, and as many over the rest
SAMPLES_PER_WINDOW = 100
MARKED = 100
MARK_SEED = 0
PATH_EVERY = 8  # grey paths: every 8th marked point (sorted by initial radius)
T_END_B = FIG8B.t_end  # B runs on after the window until its outcome is decided (unbounded)
#: B's outcome test without the certain-growth test (``|G|`` stays far below this before the
#: volume cap), so that every run goes past the window to ``V > 1e4 V0``: the well-posed model's
#: certain-growth test fires at ``t ~ 0.3``, inside the window
OUTCOME_B = OutcomeOptions(certain_growth_size=1e8)
T_LONG = 1000.0  # horizon of the long runs of A
NECROTIC_TOL = 1e-4
#: the well-posed model's gradient length (:data:`spheroid.model.parameters.GROWTH_GRADIENT_WELL_POSED`)
GROWTH_GRADIENT = GROWTH_GRADIENT_WELL_POSED
#: the well-posed model's two grids at each quality (:data:`paper_figs._common.WELL_POSED_GRIDS`);
#: A and B are drawn from the fine one, the long runs of A on both
WELL_POSED_N = WELL_POSED_GRIDS
#: grids of the paper's model's long runs of A (thin lines: where its front stops moves with N)
_LONG = {"draft": (25, 50), "paper": (25, 50, 100, 200)}
_LONG_SAMPLES = {"draft": 600, "paper": 1500}

NECROTIC_COLOR = "#9fb8e0"
PROLIFERATING_COLOR = "#f4c2c2"


def parameters(panel: str, well_posed: bool = False) -> SpheroidParameters:
    """The caption's parameters of panel ``"A"`` or ``"B"``, in the paper's model or the
    well-posed one (gradient length :data:`GROWTH_GRADIENT`)."""
    params = {"A": FIG8A, "B": FIG8B}[panel].params
    return params.well_posed(GROWTH_GRADIENT) if well_posed else params


@dataclass(frozen=True, eq=False)
class Fig8Case:
    """One panel: a run, restricted to its window ``t <= window`` unless said otherwise.

    Attributes
    ----------
    params, n, window : the model and point (:class:`SpheroidParameters`), grid, drawn window.
    outcome, reason, t_final, seconds : of the whole run (which may go on after the window).
    t : (m,) stored times of the window; ``radius``, ``necrotic`` (m,) body and necrotic radius.
    marked_R, marked_polar : (p,) initial radius and polar angle of the marked points;
        ``marked_r`` (m, p) their current radius.
    path_index : indices of the marked points drawn as grey paths.
    snap_t : (k,) snapshot times; ``snap_index`` their record indices.
    necrotic_max, necrotic_onset : largest necrotic radius and first stored time with one (NaN:
        none) in the window.
    inward_fraction : fraction of marked points below their maximum radius at the window's end.
    outward_fraction : fraction of marked points whose radius never decreases in the window.
    radius_max, t_radius_max : peak body radius and its time.
    full_t, full_radius, full_necrotic : (M,) the whole run, window and after.
    after_onset : first time after the window with a necrotic core (NaN: none).
    necrotic_end : last time of the whole run with a necrotic core (NaN: none).
    after_inward_count, after_inward_time : marked points that move inward at some step of the
        whole run, and the first such time (NaN: none).
    """

    params: SpheroidParameters
    n: int
    window: float
    outcome: str
    reason: str
    t_final: float
    seconds: float
    t: np.ndarray
    radius: np.ndarray
    necrotic: np.ndarray
    marked_R: np.ndarray
    marked_polar: np.ndarray
    marked_r: np.ndarray
    path_index: np.ndarray
    snap_t: np.ndarray
    snap_index: np.ndarray
    necrotic_max: float
    necrotic_onset: float
    inward_fraction: float
    outward_fraction: float
    radius_max: float
    t_radius_max: float
    full_t: np.ndarray
    full_radius: np.ndarray
    full_necrotic: np.ndarray
    after_onset: float
    necrotic_end: float
    after_inward_count: int
    after_inward_time: float


@dataclass(frozen=True, eq=False)
class WindowDifference:
    """The largest differences between the well-posed model's two grids in a window (the same
    stored times on both).

    Attributes
    ----------
    n : (2,) the coarse and the fine grid.
    radius, necrotic : body and necrotic radius over the window.
    marked : current radius of the marked points (the same initial points) over the window.
    where_necrotic : time of the largest necrotic-radius difference.
    necrotic_onset : of the onset times (to the spacing of the stored times,
        :data:`SAMPLES_PER_WINDOW`; 0 when neither grid has a necrotic core).
    """

    n: np.ndarray
    radius: float
    necrotic: float
    where_necrotic: float
    marked: float
    necrotic_onset: float


@dataclass(frozen=True, eq=False)
class FrontStudy:
    """Long runs of panel A of one model on several grids, resampled on a common time grid.

    Attributes
    ----------
    params : the model and point (:class:`SpheroidParameters`).
    n : (g,) grids; ``t_final`` (g,) where each run ended; ``outcome`` (g,) its outcome;
        ``seconds`` (g,) wall times.
    t : (s,) common times in ``[0, T_LONG]``.
    front : (g, s) outer initial radius of the resorbed core (the collapse front); after the end
        of a run decided ``size_control`` its last value (steady), after an undecided end NaN.
    volume : (g, s) ``V/V0`` (same convention).
    front_final, volume_final : (g,) at each run's end.
    necrotic_end : (g,) last recorded time with a necrotic core (the resorbed core counts as
        necrotic: a run that keeps one has ``t_final``; NaN: never one).
    """

    params: SpheroidParameters
    n: np.ndarray
    t_final: np.ndarray
    outcome: np.ndarray
    seconds: np.ndarray
    t: np.ndarray
    front: np.ndarray
    volume: np.ndarray
    front_final: np.ndarray
    volume_final: np.ndarray
    necrotic_end: np.ndarray


@dataclass(frozen=True, eq=False)
class Fig8Data:
    """Data of Fig. 8: panels A and B of the well-posed model (fine grid) with their grid
    differences, the paper's model's A and B for comparison, and the long-time study of A in
    both models."""

    chi: float
    kappa: float
    load: float
    a: Fig8Case
    b: Fig8Case
    a_difference: WindowDifference
    b_difference: WindowDifference
    a_paper: Fig8Case
    b_paper: Fig8Case
    long: FrontStudy
    long_wellposed: FrontStudy


def _first(t: np.ndarray, mask: np.ndarray) -> float:
    k = np.flatnonzero(mask)
    return float(t[k[0]]) if k.size else float("nan")


def _window_times(window: float, snapshots) -> np.ndarray:
    early = 0.05 * window
    return np.union1d(np.union1d(np.linspace(0.0, early, SAMPLES_PER_WINDOW + 1),
                                 np.linspace(early, window, SAMPLES_PER_WINDOW + 1)), snapshots)


def _case(panel: str, well_posed: bool, n: int, window: float, t_end: float, snapshots,
          outcome: OutcomeOptions | None = None) -> Fig8Case:
    """Panel ``panel`` of one model on ``n`` cells: the window stored at fixed times, and (when
    ``t_end > window``) the whole run."""
    params = parameters(panel, well_posed)
    times = _window_times(window, snapshots)
    run = simulate(params, n=n, t_end=window, g0=G0, t_eval=times, outcome=outcome,
                   progress=sys.stderr.isatty())
    if len(run.t) < len(times):
        raise RuntimeError(f"Fig. 8{panel} ({model_text(params)}, n = {n}) "
                           f"ended {run.outcome} at t = {run.t_final:g}, inside the window "
                           f"t <= {window:g}: {run.reason}")
    whole = run if t_end <= window else simulate(params, n=n, t_end=t_end, g0=G0,
                                                 max_records=20000, outcome=outcome,
                                                 progress=sys.stderr.isatty())
    t = run.t
    necrotic = run.necrotic_radius(NECROTIC_TOL)
    radius = np.exp(run.z[:, -1])  # outer node radius r_N
    marks = run.material_points(MARKED, seed=MARK_SEED)
    r = marks.r
    full_t = whole.t
    full_nec = necrotic if whole is run else whole.necrotic_radius(NECROTIC_TOL)
    all_r = r if whole is run else whole.material_points(MARKED, seed=MARK_SEED).r
    all_steps = np.diff(all_r, axis=0)
    moves_in = np.any(all_steps < 0, axis=0)
    first_in = [float(full_t[1:][all_steps[:, q] < 0][0]) for q in np.flatnonzero(moves_in)]
    snap_index = np.array([int(np.flatnonzero(t == s)[0]) for s in snapshots])
    after = full_t > window
    imax = int(np.argmax(radius))
    on = np.flatnonzero(full_nec > 0)
    return Fig8Case(
        params=params, n=n, window=float(window), outcome=whole.outcome, reason=whole.reason,
        t_final=whole.t_final,
        seconds=float(run.stats.seconds + (0.0 if whole is run else whole.stats.seconds)),
        t=t, radius=radius, necrotic=necrotic, marked_R=marks.R, marked_polar=marks.polar,
        marked_r=r, path_index=np.arange(PATH_EVERY // 2, MARKED, PATH_EVERY),
        snap_t=t[snap_index], snap_index=snap_index,
        necrotic_max=float(necrotic.max()), necrotic_onset=_first(t, necrotic > 0),
        inward_fraction=float(np.mean(r[-1] < r.max(axis=0) * (1 - 1e-9))),
        outward_fraction=float(np.mean(np.all(np.diff(r, axis=0) >= 0, axis=0))),
        radius_max=float(radius[imax]), t_radius_max=float(t[imax]),
        full_t=full_t, full_radius=np.exp(whole.z[:, -1]), full_necrotic=full_nec,
        after_onset=_first(full_t[after], full_nec[after] > 0),
        necrotic_end=float(full_t[on[-1]]) if on.size else float("nan"),
        after_inward_count=int(moves_in.sum()),
        after_inward_time=min(first_in) if first_in else float("nan"))


def window_difference(coarse: Fig8Case, fine: Fig8Case) -> WindowDifference:
    """The :class:`WindowDifference` of one panel on two grids."""
    if not np.array_equal(coarse.t, fine.t):
        raise ValueError("the two runs must store the same times")
    onsets = (coarse.necrotic_onset, fine.necrotic_onset)
    if all(np.isnan(onsets)):
        onset = 0.0
    else:
        onset = abs(onsets[1] - onsets[0])  # NaN when only one grid has a core: not converged
    necrotic = np.abs(fine.necrotic - coarse.necrotic)
    return WindowDifference(
        n=np.array([coarse.n, fine.n]),
        radius=float(np.max(np.abs(fine.radius - coarse.radius))),
        necrotic=float(necrotic.max()), where_necrotic=float(fine.t[int(np.argmax(necrotic))]),
        marked=float(np.max(np.abs(fine.marked_r - coarse.marked_r))),
        necrotic_onset=float(onset))


def _front_study(well_posed: bool, grids, samples: int) -> FrontStudy:
    t_common = np.linspace(0.0, T_LONG, samples)
    rows = []
    for n in grids:
        run = simulate(parameters("A", well_posed), n=n, t_end=T_LONG, g0=G0,
                       max_records=20000, progress=sys.stderr.isatty())
        front = run.resorbed_core_radii()
        k = np.clip(np.searchsorted(run.t, t_common, side="right") - 1, 0, len(run.t) - 1)
        front_c, volume_c = front[k], run.volume_ratio[k]
        if run.outcome != "size_control":  # nothing is known after an undecided end
            front_c = np.where(t_common <= run.t_final, front_c, np.nan)
            volume_c = np.where(t_common <= run.t_final, volume_c, np.nan)
        necrotic = np.flatnonzero(run.necrotic_radius(NECROTIC_TOL) > 0)
        rows.append((n, run.t_final, run.outcome, run.stats.seconds, front_c, volume_c,
                     front[-1], run.volume_ratio[-1],
                     run.t[necrotic[-1]] if necrotic.size else np.nan))
    cols = list(zip(*rows))
    return FrontStudy(params=parameters("A", well_posed), n=np.array(cols[0]),
                      t_final=np.array(cols[1], dtype=float), outcome=np.array(cols[2]),
                      seconds=np.array(cols[3], dtype=float), t=t_common,
                      front=np.array(cols[4]), volume=np.array(cols[5]),
                      front_final=np.array(cols[6], dtype=float),
                      volume_final=np.array(cols[7], dtype=float),
                      necrotic_end=np.array(cols[8], dtype=float))


def compute(quality: str = "draft") -> Fig8Data:
    """Panels A (to ``WINDOW_A``) and B (run to ``V > 1e4 V0``, drawn to ``WINDOW_B``) of the
    well-posed model on two grids and of the paper's model on one, and the long runs of A."""
    quality = check_quality(quality)
    grids = WELL_POSED_N[quality]
    a_runs = [_case("A", True, n, WINDOW_A, WINDOW_A, SNAPSHOTS_A) for n in grids]
    b_runs = [_case("B", True, n, WINDOW_B, T_END_B, SNAPSHOTS_B, OUTCOME_B)
              for n in grids]
    return Fig8Data(
        CHI, KAPPA, LOAD, a=a_runs[1], b=b_runs[1],
        a_difference=window_difference(*a_runs), b_difference=window_difference(*b_runs),
        a_paper=_case("A", False, PAPER_MODEL_N, WINDOW_A, WINDOW_A, SNAPSHOTS_A),
        b_paper=_case("B", False, PAPER_MODEL_N, WINDOW_B, T_END_B, SNAPSHOTS_B, OUTCOME_B),
        long=_front_study(False, _LONG[quality], _LONG_SAMPLES[quality]),
        long_wellposed=_front_study(True, grids, _LONG_SAMPLES[quality]))


# ----------------------------------------------------------------------------- drawing
def _radius_panel(ax, case: Fig8Case, paper: Fig8Case, *, shade_necrotic: bool) -> None:
    t = case.t
    if shade_necrotic:
        ax.fill_between(t, 0.0, case.necrotic, color=NECROTIC_COLOR, lw=0,
                        label=r"necrotic core, $d|\mathbb{G}|/d\hat t<0$")
    ax.fill_between(t, case.necrotic, case.radius, color=PROLIFERATING_COLOR, lw=0,
                    label=r"proliferating, $d|\mathbb{G}|/d\hat t>0$")
    for q in case.path_index:
        ax.plot(t, case.marked_r[:, q], color="0.45", lw=0.8)
    ax.plot([], [], color="0.45", lw=0.8, label="material points")
    ax.plot(t, case.radius, color=WELL_POSED_COLOR, lw=2.2, label=r"spheroid radius $\hat b$")
    ax.plot(t, case.necrotic, color=WELL_POSED_COLOR, lw=1.4, ls="--", label="necrotic radius")
    ax.plot(paper.t, paper.radius, color=PAPER_MODEL_COLOR, lw=0.8,
            label=f"paper's model, N = {paper.n}: $\\hat b$ (thin)")
    if np.any(paper.necrotic > 0):
        ax.plot(paper.t, paper.necrotic, color=PAPER_MODEL_COLOR, lw=0.8, ls="--",
                label="paper's model: necrotic radius")
    for ts in case.snap_t:
        ax.axvline(ts, color="0.3", lw=0.5, ls=":")
    ax.set_xlim(0.0, case.window)
    ax.set_ylim(0.0, 1.08 * float(max(case.radius.max(), paper.radius.max())))
    ax.set_xlabel(r"$\hat t$ (time of the tensor growth law)")
    ax.set_ylabel(r"current radius $\hat r$")


def _difference_note(diff: WindowDifference) -> str:
    note = (f"N = {diff.n[0]} vs {diff.n[1]}: largest difference of $\\hat b$ {diff.radius:.1e}, "
            f"of the material points {diff.marked:.1e}")
    if diff.necrotic > 0:
        note += (f",\nof the necrotic radius {diff.necrotic:.1e} (at $\\hat t$ = "
                 f"{diff.where_necrotic:.3g}), of its onset {diff.necrotic_onset:.2g}")
    return note


def _snapshots(fig, spec, case: Fig8Case, letter: str) -> None:
    from matplotlib.patches import Circle

    k = len(case.snap_index)
    sub = spec.subgridspec(1, k, wspace=0.05)
    lim = 1.05 * float(case.radius[case.snap_index].max())
    for j, i in enumerate(case.snap_index):
        ax = fig.add_subplot(sub[0, j])
        ax.add_patch(Circle((0, 0), case.radius[i], color=PROLIFERATING_COLOR, lw=0))
        if case.necrotic[i] > 0:
            ax.add_patch(Circle((0, 0), case.necrotic[i], color=NECROTIC_COLOR, lw=0))
        ax.add_patch(Circle((0, 0), case.radius[i], fill=False, color="k", lw=1.0))
        r = case.marked_r[i]
        ax.plot(r * np.cos(case.marked_polar), r * np.sin(case.marked_polar), "o", color="k",
                ms=1.8)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        for side in ax.spines.values():
            side.set_visible(False)
        ax.set_title(rf"{letter}: $\hat t={case.t[i]:.3g}$", fontsize=8, pad=2)


def _outcome_label(study: FrontStudy, j: int) -> str:
    outcome = str(study.outcome[j])
    what = ("size control" if outcome == "size_control"
            else f"{outcome} (end time)" if outcome == "undecided" else outcome)
    return f"{what} at t = {study.t_final[j]:.4g}"


def _long_panel(ax_front, ax_volume, paper: FrontStudy, wellposed: FrontStudy,
                case_a: Fig8Case) -> None:
    from matplotlib import colormaps

    cmap = colormaps["Greys"]
    shades = [cmap(x) for x in np.linspace(0.45, 0.95, len(paper.n))]
    for j, n in enumerate(paper.n):
        live = paper.t <= paper.t_final[j]
        label = (f"paper's model, N = {n}: {_outcome_label(paper, j)}, "
                 f"front {paper.front_final[j]:.3g}")
        ax_front.plot(paper.t[live], paper.front[j, live], color=shades[j], lw=0.9,
                      drawstyle="steps-post", label=label)
        ax_front.plot(paper.t[~live], paper.front[j, ~live], color=shades[j], lw=0.7, ls=":")
        ax_volume.plot(paper.t[live], paper.volume[j, live], color=shades[j], lw=0.9)
        ax_volume.plot(paper.t[~live], paper.volume[j, ~live], color=shades[j], lw=0.7, ls=":")
    coarse, fine = wellposed.n
    gap = abs(wellposed.volume_final[1] - wellposed.volume_final[0])
    ax_front.plot(wellposed.t, wellposed.front[-1], color=WELL_POSED_COLOR, lw=2.4,
                  label=(f"well-posed, N = {fine}: {_outcome_label(wellposed, 1)}, "
                         f"nothing resorbed,\nnecrotic core gone from t = "
                         f"{wellposed.necrotic_end[1]:.3g} (N = {coarse}: "
                         f"{wellposed.necrotic_end[0]:.3g})"))
    ax_volume.plot(wellposed.t, wellposed.volume[-1], color=WELL_POSED_COLOR, lw=2.4)
    ax_volume.text(0.98, 0.95, f"well-posed: $V/V_0$ = {wellposed.volume_final[1]:.5f} "
                   f"(N = {coarse} vs {fine}: {gap:.1e})", transform=ax_volume.transAxes,
                   ha="right", va="top", fontsize=7, color=WELL_POSED_COLOR)
    for ax in (ax_front, ax_volume):
        ax.axvspan(0.0, case_a.window, color="0.85", lw=0)
        ax.set_xlim(0.0, float(paper.t[-1]))
        ax.tick_params(labelsize=8)
    ax_front.set_ylim(-0.03, 1.9)  # room above the fronts for the legend
    ax_front.set_yticks([0.0, 0.25, 0.5, 0.75, 1.0])
    ax_front.set_ylabel("resorbed core:\nouter initial radius $\\hat R$", fontsize=8)
    ax_front.legend(fontsize=6.5, loc="upper right", framealpha=0.9)
    ax_front.text(0.99, 0.05, f"grey band: window of A (t <= {case_a.window:g}); "
                  "dotted: steady after the run's end\n"
                  "paper's model: where the front stops depends on the grid",
                  transform=ax_front.transAxes, fontsize=7, va="bottom", ha="right")
    ax_volume.set_ylabel(r"$V/V_0$", fontsize=8)
    ax_volume.set_xlabel(r"$\hat t$", fontsize=8)


def _after_window(ax, case: Fig8Case, paper: Fig8Case) -> None:
    ax.semilogy(case.full_t, case.full_radius, color=WELL_POSED_COLOR, lw=2.2,
                label=r"$\hat b$")
    ax.semilogy(paper.full_t, paper.full_radius, color=PAPER_MODEL_COLOR, lw=0.8,
                label=f"paper's model, N = {paper.n}: $\\hat b$")
    nec = paper.full_necrotic
    ax.semilogy(paper.full_t[nec > 0], nec[nec > 0], color=PAPER_MODEL_COLOR, lw=0.8, ls="--",
                label="paper's model: necrotic radius")
    if np.any(case.full_necrotic > 0):
        nec = case.full_necrotic
        ax.semilogy(case.full_t[nec > 0], nec[nec > 0], color=WELL_POSED_COLOR, lw=1.4, ls="--",
                    label="necrotic radius")
    ax.axvspan(0.0, case.window, color=PROLIFERATING_COLOR, lw=0, label="window of B")
    ax.set_xlim(0.0, float(max(case.full_t[-1], paper.full_t[-1])))
    ax.set_ylim(bottom=1e-3)  # room for the notes below the necrotic radius
    ax.set_xlabel(r"$\hat t$", fontsize=8)
    ax.set_ylabel(r"radius (log)", fontsize=8)
    ax.tick_params(labelsize=8)
    ax.legend(fontsize=7, loc="upper left")
    note = (f"well-posed: {case.outcome} at t = {case.t_final:.3g}, "
            + ("no necrotic core" if np.isnan(case.after_onset)
               else f"necrotic core from t = {case.after_onset:.3g}")
            + f"\npaper's model: {paper.outcome} at t = {paper.t_final:.3g}, necrotic core "
            f"from t = {paper.after_onset:.3g}\n(grid-dependent; max radius "
            f"{np.max(paper.full_necrotic):.2g} of {paper.full_radius[-1]:.3g})")
    if paper.after_inward_count:
        note += (f"; {paper.after_inward_count} of {MARKED} points move inward "
                 f"from t = {paper.after_inward_time:.3g}")
    ax.text(0.98, 0.04, note, transform=ax.transAxes, fontsize=6.5, ha="right", va="bottom")
    ax.set_title("B after the window (whole run)", fontsize=9)


def plot(data: Fig8Data, path):
    """Draw Fig. 8 to ``<path>.png`` and ``<path>.pdf``; return both paths."""
    fig = new_figure((13.0, 13.0))
    outer = fig.add_gridspec(4, 1, left=0.06, right=0.985, bottom=0.05, top=0.925,
                             height_ratios=[1.35, 0.62, 1.1, 0.62], hspace=0.34)
    row_a = outer[0].subgridspec(1, 2, width_ratios=[1.45, 1.0], wspace=0.2)
    ax_a = fig.add_subplot(row_a[0, 0])
    right = row_a[0, 1].subgridspec(2, 1, hspace=0.08)
    ax_front = fig.add_subplot(right[0, 0])
    ax_volume = fig.add_subplot(right[1, 0], sharex=ax_front)
    ax_front.tick_params(labelbottom=False)
    row_b = outer[2].subgridspec(1, 2, width_ratios=[1.45, 1.0], wspace=0.2)
    ax_b = fig.add_subplot(row_b[0, 0])
    ax_b2 = fig.add_subplot(row_b[0, 1])

    a, b = data.a, data.b
    _radius_panel(ax_a, a, data.a_paper, shade_necrotic=True)
    ax_a.legend(fontsize=7, loc="lower right", framealpha=0.9)
    ax_a.text(0.01, 0.02, _difference_note(data.a_difference), transform=ax_a.transAxes,
              fontsize=7, va="bottom", bbox=dict(facecolor="white", alpha=0.8, lw=0, pad=2))
    ax_a.set_title(rf"A   $\hat\mu^*={a.params.mu:g}$, $\hat\sigma^*={a.params.sigma:g}$: "
                   f"necrotic core from t = {a.necrotic_onset:.2g}; peak radius "
                   f"{a.radius_max:.4g} at t = {a.t_radius_max:.2g}, then inward flow",
                   loc="left", fontsize=9)
    _long_panel(ax_front, ax_volume, data.long, data.long_wellposed, a)
    ax_front.set_title("A at long times (beyond the caption): the paper's model's collapse "
                       "front", fontsize=9)
    _snapshots(fig, outer[1], a, "A")

    _radius_panel(ax_b, b, data.b_paper, shade_necrotic=False)
    ax_b.legend(fontsize=7, loc="upper left", framealpha=0.9)
    ax_b.text(0.99, 0.02, _difference_note(data.b_difference), transform=ax_b.transAxes,
              fontsize=7, va="bottom", ha="right",
              bbox=dict(facecolor="white", alpha=0.8, lw=0, pad=2))
    ax_b.set_title(rf"B   $\hat\mu^*={b.params.mu:g}$, $\hat\sigma^*={b.params.sigma:g}$: "
                   f"no necrotic core for t <= {b.window:g}; all points move outward",
                   loc="left", fontsize=9)
    _after_window(ax_b2, b, data.b_paper)
    _snapshots(fig, outer[3], b, "B")

    fig.suptitle(rf"Fig. 8  transient dynamics and the necrotic core: "
                 rf"$\hat p_{{ext}}={data.load:g}$, $\hat\kappa={data.kappa:g}$, "
                 rf"$\hat\chi={data.chi:g}$; uniform start $|\mathbb{{G}}|=1$", fontsize=11,
                 y=0.99)
    fig.text(0.5, 0.955,
             f"purple, shading, points: the well-posed model ({model_text(a.params)}, "
             f"docs/numerics.md), N = {a.n}, grid-converged "
             f"(each panel states its largest difference to N = {data.a_difference.n[0]});\n"
             f"black thin: the paper's model ($\\ell_g=0$) at N = {data.a_paper.n}; right of "
             f"A, greys: its long runs on {len(data.long.n)} grids, whose resorbed core depends "
             "on the grid", ha="center", va="center", fontsize=8, color="0.25")
    return save(fig, path)
