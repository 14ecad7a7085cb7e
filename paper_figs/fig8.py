"""Fig. 8: transient dynamics and the necrotic core (``fig:necrotic-core``).

Caption parameters, both panels: ``p_ext = 0``, ``kappa = 1``, ``chi = 10``; **A**
``mu* = 4.5``, ``sigma* = 0.49`` (size-control side), **B** ``mu* = 6.5``, ``sigma* = 0.52``
(unbounded growth). The full radial spheroid (:func:`spheroid.solver.simulate`, BDF, time
of the tensor growth law) from the uniform start ``|G| = 1`` (the caption mentions no noise; the
paper's appendix starts from a uniform isotropic field). The *necrotic core* is
``SpheroidRun.necrotic_radius``: the resorbed core with the connected region around it where
``d log|G|/dt < -1e-4`` (the paper: ``d|G|/dt < 0``). 100 points are marked uniformly at random
in the initial ball (``SpheroidRun.material_points(100, seed=0)``); the cross-sections draw them
at ``(r cos phi, r sin phi)`` with their random polar angle ``phi``. Grey paths: every 8th of
them (sorted by initial radius).

Panels:

* **A** ``0 <= t <= 10``: body radius (black), material paths (grey), necrotic radius (dashed),
  necrotic core shaded blue, proliferating shell light red; cross-sections at
  ``t = 0, 0.3, 1.4, 4, 8.5`` (necrotic core blue, proliferating shell light red, marked
  points black), all to the same scale.
* **A, long times** (not in the paper): what follows the caption's window, on several grids:
  the outer initial radius of the resorbed core (the collapse front) and ``V/V0`` up to
  ``t = 1000``.
* **B** the window ``0 <= t <= 0.35``: body radius, material paths, cross-sections at
  ``t = 0, 0.12, 0.24, 0.35``; beside it the whole run (log radius) with the necrotic radius
  that appears after the window.

Grids: draft ``n = 50`` for A and B and ``n = 25, 50`` for the long runs of A; paper ``n = 200``
for A and B and ``n = 25, 50, 100, 200`` for the long runs to ``t = 1000`` (build times in
docs/figures.md).

What matches the caption (A measured at n = 25, 50, 100, 200; the numbers converge):

* A: all material points first move outward; the body radius peaks at ``b = 1.889`` at
  ``t ~ 1.36`` (from 1); then every marked point moves back inward (100 of 100 are below their
  maximum radius at ``t = 8.5``). Relative to the body the points have moved to the centre: the
  mean ``r/b`` of the marked points is 0.594 at ``t = 8.5`` against 0.773 at ``t = 0``.
* A: no necrotic core during the rapid growth, one from ``t = 0.28-0.33`` on (the caption:
  "between t = 0 and t = 0.3 the tumor grows rapidly without a necrotic core"); it spreads
  outward to ``r_n = 1.09`` at ``t = 1``, ``1.49`` at ``t = 2``, ``1.63`` at ``t = 8.5``
  (body ``1.76``): a thin proliferating rim around a shrinking core, as in the caption.
* A: "close to equilibrium around t = 8.5" holds for the bulk: the median ``|d log|G|/dt|`` over
  the living cells is 0.017 there, against 13.5 at ``t = 0``.
* B: in the window the spheroid grows fast (``b`` from 1 to 2.5), has no necrotic core, and every
  marked point moves outward at every step; the paths spread almost isometrically.

What differs, and why:

* A does not come to rest at ``t ~ 8.5``. From ``t ~ 6.5`` the central cells are crushed and
  resorbed one after another (docs/design.md points 5 and 6: a collapse front running outward from
  the singular centre) while the rest of the body keeps shrinking slowly. The front position
  converges with the grid at early and moderate times (initial radius 0.38-0.40 at ``t = 100``
  for n = 25-200; 0.50 at ``t = 200`` for n = 50, 100, 200; 0.66 at ``t = 500`` for n = 100
  and 200, ``V/V0 = 3.77, 3.71``), but where it stops does not: at n = 25 it
  stops at ``R = 0.48`` (size control decided at ``t = 447``, ``V/V0 = 4.60``), at n = 50 at
  ``R = 0.58`` (``t ~ 700``, ``V/V0 = 4.16``); at n = 100 it is at ``R = 0.72``
  (``V/V0 = 3.27``) and at n = 200 at ``R = 0.79`` (``V/V0 = 2.68``) at ``t = 1000``, still
  moving. A quick check at n = 50, ``t_end = 50``, ended ``undecided`` with 14 of 50 cells
  resorbed (``R = 0.28``): the front had not stopped yet. Whether the front runs through the
  whole body or stops in the continuum limit is therefore not settled by these runs; the final
  state of A is grid-dependent and the caption's "eventually all growth stops" is not confirmed.
  The caption's window (to ``t ~ 8.5``) is before the front has gone far (one or two cells,
  ``R = 0.02-0.04``), which is why we draw A on ``0 <= t <= 10`` and show the long times
  beside it.
* Where a coarse run does come to rest (n = 25, 50), the *shrinking* region disappears, as the
  paper's discussion says, but the resorbed core stays: crushed material of initial radius
  0.48-0.58 (11-20 % of the initial volume) at the centre, current radius ~0.05, which
  ``necrotic_radius`` still counts as necrotic. The necrotic core does not vanish as such.
* A: the caption's "white ring" in the snapshots is not reproduced as such; we shade the
  necrotic core blue and the proliferating shell light red in the cross-sections as in the
  ``(t, r)`` panel.
* B has a necrotic core after the window: the central cells start to shrink at
  ``t = 0.59, 0.51, 0.47, 0.44`` for n = 50, 100, 200, 400 (grid-dependent; converging to about
  0.4, hence the window 0.35), and the necrotic radius reaches ~0.48 while the body radius reaches
  ~22 (2 % of it) when the run ends ``unbounded`` (``V > 1e4 V0``, ``t = 1.80``). From
  ``t ~ 1.0`` three of the 100 marked points (the innermost) move inward. The caption's "no
  necrotic core" holds for the window drawn, not for the whole run. (At n = 25 the run is decided
  ``unbounded`` already at ``t = 0.38``, before the core appears, by the certain-growth test.)
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from spheroid.parameters import SpheroidParameters
from spheroid.presets import preset
from spheroid.scenarios import FIG8A, FIG8B
from spheroid.solver import simulate

from . import QUALITY_PRESETS
from ._common import check_quality, new_figure, save

__all__ = ["CHI", "KAPPA", "LOAD", "MU_A", "MU_B", "SIGMA_A", "SIGMA_B", "WINDOW_A", "WINDOW_B",
           "Fig8Case", "Fig8Data", "FrontStudy", "compute", "parameters", "plot"]

#: the caption's parameters (:data:`spheroid.scenarios.FIG8A`, :data:`spheroid.scenarios.FIG8B`)
CHI, KAPPA, LOAD = FIG8A.params.chi, FIG8A.params.kappa, FIG8A.params.load
MU_A, SIGMA_A = FIG8A.params.mu, FIG8A.params.sigma
MU_B, SIGMA_B = FIG8B.params.mu, FIG8B.params.sigma
G0 = 1.0
#: time windows drawn (A: the caption's transient to t ~ 8.5; B: before the necrotic core)
WINDOW_A = FIG8A.t_end
WINDOW_B = 0.35
SNAPSHOTS_A = (0.0, 0.3, 1.4, 4.0, 8.5)
SNAPSHOTS_B = (0.0, 0.12, 0.24, 0.35)
MARKED = 100
MARK_SEED = 0
PATH_EVERY = 8  # grey paths: every 8th marked point (sorted by initial radius)
T_END_B = FIG8B.t_end  # B runs on after the window until its outcome is decided (unbounded)
T_LONG = 1000.0  # horizon of the long runs of A
NECROTIC_TOL = 1e-4
#: grid of the A and B runs; grids of the long A runs
_N = {quality: preset(name).n for quality, name in QUALITY_PRESETS.items()}
_LONG = {"draft": ((25, T_LONG), (50, T_LONG)),
         "paper": ((25, T_LONG), (50, T_LONG), (100, T_LONG), (200, T_LONG))}
_LONG_SAMPLES = {"draft": 600, "paper": 1500}

NECROTIC_COLOR = "#9fb8e0"
PROLIFERATING_COLOR = "#f4c2c2"


def parameters(panel: str) -> SpheroidParameters:
    """The caption's parameters of panel ``"A"`` or ``"B"``."""
    return {"A": FIG8A, "B": FIG8B}[panel].params


@dataclass(frozen=True, eq=False)
class Fig8Case:
    """One panel: a run, restricted to its window ``t <= window`` unless said otherwise.

    Attributes
    ----------
    mu, sigma, n, window : parameters, grid, drawn window.
    outcome, reason, t_final, seconds : of the whole run (which may go on after the window).
    t : (m,) recorded times in the window; ``radius``, ``necrotic`` (m,) body and necrotic radius.
    marked_R, marked_polar : (p,) initial radius and polar angle of the marked points;
        ``marked_r`` (m, p) their current radius.
    path_index : indices of the marked points drawn as grey paths.
    snap_t : (k,) snapshot times (nearest recorded); ``snap_index`` their record indices.
    necrotic_max, necrotic_onset : largest necrotic radius and first time with one (NaN: none)
        in the window.
    inward_fraction : fraction of marked points below their maximum radius at the window's end.
    outward_fraction : fraction of marked points whose radius never decreases in the window.
    radius_max, t_radius_max : peak body radius and its time.
    full_t, full_radius, full_necrotic : (M,) the whole run, window and after.
    after_onset : first time after the window with a necrotic core (NaN: none).
    after_inward_count, after_inward_time : marked points that move inward at some step of the
        whole run, and the first such time (NaN: none).
    """

    mu: float
    sigma: float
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
    after_inward_count: int
    after_inward_time: float


@dataclass(frozen=True, eq=False)
class FrontStudy:
    """Long runs of panel A on several grids, resampled on a common time grid.

    Attributes
    ----------
    n : (g,) grids; ``t_final`` (g,) where each run ended; ``outcome`` (g,) its outcome;
        ``seconds`` (g,) wall times.
    t : (s,) common times in ``[0, T_LONG]``.
    front : (g, s) outer initial radius of the resorbed core (the collapse front); after the end
        of a run decided ``size_control`` its last value (steady), after an undecided end NaN.
    volume : (g, s) ``V/V0`` (same convention).
    front_final, volume_final : (g,) at each run's end.
    """

    n: np.ndarray
    t_final: np.ndarray
    outcome: np.ndarray
    seconds: np.ndarray
    t: np.ndarray
    front: np.ndarray
    volume: np.ndarray
    front_final: np.ndarray
    volume_final: np.ndarray


@dataclass(frozen=True, eq=False)
class Fig8Data:
    """Data of Fig. 8: panels A and B and the long-time study of A."""

    chi: float
    kappa: float
    load: float
    a: Fig8Case
    b: Fig8Case
    long: FrontStudy


def _first(t: np.ndarray, mask: np.ndarray) -> float:
    k = np.flatnonzero(mask)
    return float(t[k[0]]) if k.size else float("nan")


def _case(panel: str, n: int, window: float, t_end: float, snapshots) -> Fig8Case:
    params = parameters(panel)
    run = simulate(params, n=n, t_end=t_end, g0=G0, max_records=20000,
                   progress=sys.stderr.isatty())
    full_t = run.t
    full_nec = run.necrotic_radius(NECROTIC_TOL)
    full_radius = np.exp(run.z[:, -1])  # outer node radius r_N
    marks = run.material_points(MARKED, seed=MARK_SEED)
    inside = full_t <= window * (1 + 1e-12)
    t, r = full_t[inside], marks.r[inside]
    radius, necrotic = full_radius[inside], full_nec[inside]
    snap_index = np.array(sorted({int(np.argmin(np.abs(t - s))) for s in snapshots}))
    steps = np.diff(r, axis=0)
    all_steps = np.diff(marks.r, axis=0)
    moves_in = np.any(all_steps < 0, axis=0)
    first_in = [float(full_t[1:][all_steps[:, q] < 0][0]) for q in np.flatnonzero(moves_in)]
    after = full_t > window
    imax = int(np.argmax(radius))
    return Fig8Case(
        mu=params.mu, sigma=params.sigma, n=n, window=float(window), outcome=run.outcome,
        reason=run.reason, t_final=run.t_final, seconds=float(run.stats.seconds),
        t=t, radius=radius, necrotic=necrotic, marked_R=marks.R, marked_polar=marks.polar,
        marked_r=r, path_index=np.arange(PATH_EVERY // 2, MARKED, PATH_EVERY),
        snap_t=t[snap_index], snap_index=snap_index,
        necrotic_max=float(necrotic.max()), necrotic_onset=_first(t, necrotic > 0),
        inward_fraction=float(np.mean(r[-1] < r.max(axis=0) * (1 - 1e-9))),
        outward_fraction=float(np.mean(np.all(steps >= 0, axis=0))),
        radius_max=float(radius[imax]), t_radius_max=float(t[imax]),
        full_t=full_t, full_radius=full_radius, full_necrotic=full_nec,
        after_onset=_first(full_t[after], full_nec[after] > 0),
        after_inward_count=int(moves_in.sum()),
        after_inward_time=min(first_in) if first_in else float("nan"))


def _front_study(grids, samples: int) -> FrontStudy:
    t_common = np.linspace(0.0, T_LONG, samples)
    rows = []
    for n, t_end in grids:
        run = simulate(parameters("A"), n=n, t_end=t_end, g0=G0, max_records=20000,
                       progress=sys.stderr.isatty())
        front = np.array([run.profiles(i).resorbed_core_radius for i in range(len(run.t))])
        k = np.clip(np.searchsorted(run.t, t_common, side="right") - 1, 0, len(run.t) - 1)
        front_c, volume_c = front[k], run.volume_ratio[k]
        if run.outcome != "size_control":  # nothing is known after an undecided end
            front_c = np.where(t_common <= run.t_final, front_c, np.nan)
            volume_c = np.where(t_common <= run.t_final, volume_c, np.nan)
        rows.append((n, run.t_final, run.outcome, run.stats.seconds, front_c, volume_c,
                     front[-1], run.volume_ratio[-1]))
    cols = list(zip(*rows))
    return FrontStudy(n=np.array(cols[0]), t_final=np.array(cols[1], dtype=float),
                      outcome=np.array(cols[2]), seconds=np.array(cols[3], dtype=float),
                      t=t_common, front=np.array(cols[4]), volume=np.array(cols[5]),
                      front_final=np.array(cols[6], dtype=float),
                      volume_final=np.array(cols[7], dtype=float))


def compute(quality: str = "draft") -> Fig8Data:
    """Panels A (to ``WINDOW_A``) and B (run to its outcome, drawn to ``WINDOW_B``), and the
    long runs of A."""
    quality = check_quality(quality)
    n = _N[quality]
    a = _case("A", n, WINDOW_A, WINDOW_A, SNAPSHOTS_A)
    b = _case("B", n, WINDOW_B, T_END_B, SNAPSHOTS_B)
    return Fig8Data(CHI, KAPPA, LOAD, a, b, _front_study(_LONG[quality], _LONG_SAMPLES[quality]))


# ----------------------------------------------------------------------------- drawing
def _radius_panel(ax, case: Fig8Case, *, shade_necrotic: bool) -> None:
    t = case.t
    if shade_necrotic:
        ax.fill_between(t, 0.0, case.necrotic, color=NECROTIC_COLOR, lw=0,
                        label=r"necrotic core, $d|\mathbb{G}|/d\hat t<0$")
    ax.fill_between(t, case.necrotic, case.radius, color=PROLIFERATING_COLOR, lw=0,
                    label=r"proliferating, $d|\mathbb{G}|/d\hat t>0$")
    for q in case.path_index:
        ax.plot(t, case.marked_r[:, q], color="0.45", lw=0.8)
    ax.plot([], [], color="0.45", lw=0.8, label="material points")
    ax.plot(t, case.radius, color="k", lw=2.0, label=r"spheroid radius $\hat b$")
    ax.plot(t, case.necrotic, color="k", lw=1.2, ls="--", label="necrotic radius")
    for ts in case.snap_t:
        ax.axvline(ts, color="0.3", lw=0.5, ls=":")
    ax.set_xlim(0.0, case.window)
    ax.set_ylim(0.0, 1.08 * float(case.radius.max()))
    ax.set_xlabel(r"$\hat t$ (time of the tensor growth law)")
    ax.set_ylabel(r"current radius $\hat r$")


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


def _long_panel(ax_front, ax_volume, study: FrontStudy, case_a: Fig8Case) -> None:
    from matplotlib import colormaps

    cmap = colormaps["plasma"]
    colors = [cmap(x) for x in np.linspace(0.1, 0.75, len(study.n))]
    for j, n in enumerate(study.n):
        live = study.t <= study.t_final[j]
        what = ("size control" if study.outcome[j] == "size_control"
                else f"{study.outcome[j]} (end time)" if study.outcome[j] == "undecided"
                else str(study.outcome[j]))
        label = (f"n = {n}: {what} at t = {study.t_final[j]:.4g}, "
                 f"front {study.front_final[j]:.3g}")
        ax_front.plot(study.t[live], study.front[j, live], color=colors[j], lw=1.4,
                      drawstyle="steps-post", label=label)
        ax_front.plot(study.t[~live], study.front[j, ~live], color=colors[j], lw=1.0, ls=":")
        ax_volume.plot(study.t[live], study.volume[j, live], color=colors[j], lw=1.4)
        ax_volume.plot(study.t[~live], study.volume[j, ~live], color=colors[j], lw=1.0, ls=":")
    for ax in (ax_front, ax_volume):
        ax.axvspan(0.0, case_a.window, color="0.85", lw=0)
        ax.set_xlim(0.0, float(study.t[-1]))
        ax.tick_params(labelsize=8)
    ax_front.set_ylim(0.0, 1.0)
    ax_front.set_ylabel("resorbed core:\nouter initial radius $\\hat R$", fontsize=8)
    ax_front.legend(fontsize=7, loc="lower right", framealpha=0.9)
    ax_front.text(0.01, 0.97, f"grey band: window of A (t <= {case_a.window:g})\n"
                  "dotted: steady after the run's end\n"
                  "where the front stops depends on the grid", transform=ax_front.transAxes,
                  fontsize=7, va="top")
    ax_volume.set_ylabel(r"$V/V_0$", fontsize=8)
    ax_volume.set_xlabel(r"$\hat t$", fontsize=8)


def _after_window(ax, case: Fig8Case) -> None:
    t = case.full_t
    ax.semilogy(t, case.full_radius, color="k", lw=1.8, label=r"$\hat b$")
    nec = case.full_necrotic
    ax.semilogy(t[nec > 0], nec[nec > 0], color="k", lw=1.2, ls="--", label="necrotic radius")
    ax.axvspan(0.0, case.window, color=PROLIFERATING_COLOR, lw=0, label="window of B")
    ax.set_xlim(0.0, float(t[-1]))
    ax.set_xlabel(r"$\hat t$", fontsize=8)
    ax.set_ylabel(r"radius (log)", fontsize=8)
    ax.tick_params(labelsize=8)
    ax.legend(fontsize=7, loc="upper left")
    note = (f"run ends {case.outcome} at t = {case.t_final:.3g}\n"
            f"necrotic core from t = {case.after_onset:.3g}\n"
            f"(max radius {np.max(nec):.2g} of {case.full_radius[-1]:.3g})")
    if case.after_inward_count:
        note += (f";\n{case.after_inward_count} of {MARKED} points move inward "
                 f"from t = {case.after_inward_time:.3g}")
    ax.text(0.98, 0.04, note, transform=ax.transAxes, fontsize=7, ha="right", va="bottom")
    ax.set_title("B after the window (whole run)", fontsize=9)


def plot(data: Fig8Data, path):
    """Draw Fig. 8 to ``<path>.png`` and ``<path>.pdf``; return both paths."""
    fig = new_figure((13.0, 12.5))
    outer = fig.add_gridspec(4, 1, left=0.06, right=0.985, bottom=0.05, top=0.94,
                             height_ratios=[1.35, 0.62, 1.1, 0.62], hspace=0.32)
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
    _radius_panel(ax_a, a, shade_necrotic=True)
    ax_a.legend(fontsize=7, loc="lower right", framealpha=0.9)
    ax_a.set_title(rf"A   $\hat\mu^*={a.mu:g}$, $\hat\sigma^*={a.sigma:g}$ (n = {a.n}): "
                   f"necrotic core from t = {a.necrotic_onset:.2g}; peak radius "
                   f"{a.radius_max:.3g} at t = {a.t_radius_max:.2g}, then inward flow",
                   loc="left", fontsize=9)
    _long_panel(ax_front, ax_volume, data.long, a)
    ax_front.set_title("A at long times (beyond the caption): a collapse front from the "
                       "centre", fontsize=9)
    _snapshots(fig, outer[1], a, "A")

    _radius_panel(ax_b, b, shade_necrotic=False)
    ax_b.legend(fontsize=7, loc="upper left", framealpha=0.9)
    ax_b.set_title(rf"B   $\hat\mu^*={b.mu:g}$, $\hat\sigma^*={b.sigma:g}$ (n = {b.n}): "
                   f"no necrotic core for t <= {b.window:g}; all points move outward",
                   loc="left", fontsize=9)
    _after_window(ax_b2, b)
    _snapshots(fig, outer[3], b, "B")

    fig.suptitle(rf"Fig. 8  transient dynamics and the necrotic core: "
                 rf"$\hat p_{{ext}}={data.load:g}$, $\hat\kappa={data.kappa:g}$, "
                 rf"$\hat\chi={data.chi:g}$; uniform start $|\mathbb{{G}}|=1$", fontsize=11,
                 y=0.985)
    return save(fig, path)
