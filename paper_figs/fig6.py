"""Fig. 6: the qualitatively realistic scenario of spheroid growth (``fig:realistic-scenario``).

Caption parameters: ``kappa = 1``, ``chi = 6.5``, ``mu* = 2``, ``sigma* = 0.15``, ``p_ext = -1``
(compression); the full radial spheroid (:func:`spheroid.solver.simulate`, BDF, time of the
tensor growth law) from a noisy initial growth field: ``|G| = 1`` plus smooth seeded noise of
amplitude ``NOISE = 0.05`` in ``log gamma_R`` and ``log gamma_theta`` (``SEED = 1``;
:func:`spheroid.model.initial.initial_growth`, the same continuous field on every grid). Each run goes
on until the steady test (``max |d log gamma/dt| < 1e-6`` in every living cell) decides size
control.

Drawn: **the well-posed model** (:meth:`SpheroidParameters.well_posed`, ``ell_g =``
:data:`GROWTH_GRADIENT`) in colour on the fine grid of :data:`WELL_POSED_N`, every panel stating
its largest difference to the coarse grid (:class:`GridDifference`), and **the paper's model**
(``ell_g = 0``, singular centre: ``symbolic/centre.py``) thinly at :data:`PAPER_MODEL_N` cells.
**A** ``V/V0`` against time; **B** ``|G|`` and ``|A|`` against the current radius at snapshot
times; **C** ``T_R`` and ``T_theta`` at the same times; **D** the residual stress after
unloading to ``p_ext = 0`` (``SpheroidRun.unloaded``).

Why the well-posed model, what matches the caption in both models, and the numbers:
docs/figures.md, Fig. 6 (the commands: docs/numerics.md, "Figs. 6, 8 and Table 1 on two grids").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spheroid.model.parameters import GROWTH_GRADIENT_WELL_POSED, SpheroidParameters
from spheroid.model.scenarios import FIG6
from spheroid.solver import simulate

from ._common import (
    PAPER_MODEL_COLOR,
    PAPER_MODEL_N,
    WELL_POSED_GRIDS,
    check_quality,
    model_text,
    new_figure,
    save,
)

__all__ = ["CHI", "GROWTH_GRADIENT", "KAPPA", "LOAD", "MU", "NOISE", "PAPER_MODEL_N", "SEED",
           "SIGMA", "Fig6Data", "Fig6Run", "GridDifference", "compute", "parameters", "plot",
           "run_case"]

#: the caption's parameters (:data:`spheroid.model.scenarios.FIG6`)
MU, CHI, SIGMA, KAPPA, LOAD = (FIG6.params.mu, FIG6.params.chi, FIG6.params.sigma,
                               FIG6.params.kappa, FIG6.params.load)
NOISE = 0.05
SEED = 1
T_END = 1000.0  # an upper bound: the run stops when the steady test decides size control
#: requested snapshot times of B and C (the final state is added); stored exactly (``t_eval``)
SNAPSHOT_TIMES = (0.0, 0.05, 0.15, 0.4, 1.0, 3.0, 10.0)
T_SHOW = 12.0  # time axis of A (the run goes on, with relative volume changes below 1e-3)
#: times at which A compares the volumes of the two grids
VOLUME_TIMES = np.linspace(0.0, T_SHOW, 121)
FINAL_COLOR = "#d9467a"  # rose: the final (equilibrium) state, as in the caption
#: the well-posed model's gradient length (:data:`spheroid.model.parameters.GROWTH_GRADIENT_WELL_POSED`)
GROWTH_GRADIENT = GROWTH_GRADIENT_WELL_POSED
#: the well-posed model's two grids at each quality (:data:`paper_figs._common.WELL_POSED_GRIDS`)
WELL_POSED_N = WELL_POSED_GRIDS


def parameters(well_posed: bool = False) -> SpheroidParameters:
    """The caption's parameters, in the paper's model or the well-posed one (gradient length
    :data:`GROWTH_GRADIENT`)."""
    return FIG6.params.well_posed(GROWTH_GRADIENT) if well_posed else FIG6.params


@dataclass(frozen=True, eq=False)
class Fig6Run:
    """One model on one grid: the run of the caption to its steady state (plain arrays; ``k``
    snapshots of ``n`` cells).

    Attributes
    ----------
    params : the model and point of the run (:class:`SpheroidParameters`).
    n : grid cells; ``outcome``, ``reason``, ``t_final`` of the run; ``seconds`` its wall time.
    t, volume_ratio : (m,) recorded times and ``V/V0`` (accepted steps).
    volume_at : (len(VOLUME_TIMES),) ``V/V0`` at :data:`VOLUME_TIMES` (stored exactly).
    snap_t : (k,) snapshot times (:data:`SNAPSHOT_TIMES` before ``t_final``, then ``t_final``).
    snap_R, snap_r, snap_det_g, snap_det_a, snap_t_r, snap_t_theta : (k, n) cell profiles
        (initial and current radius of the cell centroids, ``|G|``, ``|A|``, ``T_R``,
        ``T_theta``).
    snap_living : (k, n) cells that carry material (resorbed cells are not drawn).
    unloaded_r, unloaded_t_r, unloaded_t_theta, unloaded_living : (n,) the final growth field
        re-equilibrated at ``p_ext = 0``.
    loaded_hoop_edge : ``T_theta`` at the edge of the final loaded state.
    unloaded_hoop_edge, unloaded_hoop_centre : ``T_theta`` of the unloaded state at the edge and
        in the innermost living cell.
    unloaded_radial_max : the largest ``T_R`` over the living cells of the unloaded state.
    unloaded_hoop_zero : current radius where the unloaded ``T_theta`` changes sign (NaN if
        it does not).
    unloaded_radius : outer radius of the unloaded body.
    resorbed_cells, resorbed_core_radius : the resorbed core at the end (initial radius).
    volume_final : ``V/V0`` at the end.
    state_per_cell : ODE unknowns per cell (2: ``log gamma_R``, ``log gamma_theta``; no other
        field, such as a nutrient concentration, is evolved).
    """

    params: SpheroidParameters
    n: int
    outcome: str
    reason: str
    t_final: float
    seconds: float
    t: np.ndarray
    volume_ratio: np.ndarray
    volume_at: np.ndarray
    snap_t: np.ndarray
    snap_R: np.ndarray
    snap_r: np.ndarray
    snap_det_g: np.ndarray
    snap_det_a: np.ndarray
    snap_t_r: np.ndarray
    snap_t_theta: np.ndarray
    snap_living: np.ndarray
    unloaded_r: np.ndarray
    unloaded_t_r: np.ndarray
    unloaded_t_theta: np.ndarray
    unloaded_living: np.ndarray
    loaded_hoop_edge: float
    unloaded_hoop_edge: float
    unloaded_hoop_centre: float
    unloaded_radial_max: float
    unloaded_hoop_zero: float
    unloaded_radius: float
    resorbed_cells: int
    resorbed_core_radius: float
    volume_final: float
    state_per_cell: int


@dataclass(frozen=True, eq=False)
class GridDifference:
    """The largest difference between the well-posed model's two grids, per drawn quantity.

    Profiles are compared at the coarse grid's cell centroids (initial radius; the fine grid's
    values interpolated linearly there), over every snapshot and every cell living on both
    grids; volumes at :data:`VOLUME_TIMES`.

    Attributes
    ----------
    n : (2,) the coarse and the fine grid.
    volume, volume_final : ``V/V0`` over A's times and at the end.
    det_g, det_a, t_r, t_theta : the profiles of B and C.
    unloaded_t_r, unloaded_t_theta : the residual stresses of D.
    loaded_hoop_edge, unloaded_hoop_edge, unloaded_hoop_centre : the stresses quoted.
    where_t_r : initial radius of the largest ``T_R`` difference (the centre, where the
        innermost cell's stress converges slowly, docs/numerics.md).
    """

    n: np.ndarray
    volume: float
    volume_final: float
    det_g: float
    det_a: float
    t_r: float
    t_theta: float
    unloaded_t_r: float
    unloaded_t_theta: float
    loaded_hoop_edge: float
    unloaded_hoop_edge: float
    unloaded_hoop_centre: float
    where_t_r: float


@dataclass(frozen=True, eq=False)
class Fig6Data:
    """Data of Fig. 6: the well-posed model on two grids, drawn from the fine one, and the
    paper's model on one grid for comparison.

    Attributes
    ----------
    mu, chi, sigma, kappa, load : caption parameters; ``noise``, ``seed`` the initial noise.
    wellposed, wellposed_coarse : :class:`Fig6Run` of the well-posed model on the fine and the
        coarse grid; ``difference`` their :class:`GridDifference`.
    paper : :class:`Fig6Run` of the paper's model at :data:`PAPER_MODEL_N`.
    """

    mu: float
    chi: float
    sigma: float
    kappa: float
    load: float
    noise: float
    seed: int
    wellposed: Fig6Run
    wellposed_coarse: Fig6Run
    difference: GridDifference
    paper: Fig6Run


def _sign_change(r: np.ndarray, f: np.ndarray) -> float:
    """The radius of the first sign change of ``f`` (linear interpolation); NaN if none."""
    k = np.flatnonzero(np.signbit(f[:-1]) != np.signbit(f[1:]))
    if k.size == 0:
        return float("nan")
    i = int(k[0])
    return float(r[i] - f[i] * (r[i + 1] - r[i]) / (f[i + 1] - f[i]))


def run_case(params: SpheroidParameters, n: int) -> Fig6Run:
    """The caption's run on ``n`` cells: to its steady state (the final state and ``V/V0``),
    and once more to the last snapshot and volume time, storing exactly those times (a run's
    accepted steps differ between grids; the stored times must not)."""
    run = simulate(params, n=n, t_end=T_END, noise=NOISE, seed=SEED)
    times = np.union1d(SNAPSHOT_TIMES, VOLUME_TIMES)
    stored = simulate(params, n=n, t_end=float(times[-1]), noise=NOISE, seed=SEED, t_eval=times)
    if stored.t_final < T_SHOW:
        raise RuntimeError(f"Fig. 6 ({model_text(params)}, n = {n}) ended "
                           f"{stored.outcome} at t = {stored.t_final:g}, before t = "
                           f"{T_SHOW:g}: {stored.reason}")
    picks = [int(np.flatnonzero(stored.t == s)[0]) for s in SNAPSHOT_TIMES]
    snaps = [stored.profiles(i) for i in picks] + [run.profiles()]
    volume_at = stored.volume_ratio[np.searchsorted(stored.t, VOLUME_TIMES)]
    final = snaps[-1]
    unloaded = run.unloaded()
    living_u = unloaded.living
    return Fig6Run(
        params=params, n=n, outcome=run.outcome, reason=run.reason,
        t_final=run.t_final, seconds=float(run.stats.seconds + stored.stats.seconds),
        t=run.t.copy(), volume_ratio=run.volume_ratio, volume_at=volume_at,
        snap_t=np.array([*stored.t[picks], run.t_final]),
        snap_R=np.array([p.R for p in snaps]), snap_r=np.array([p.r for p in snaps]),
        snap_det_g=np.array([p.det_g for p in snaps]),
        snap_det_a=np.array([p.det_a for p in snaps]), snap_t_r=np.array([p.t_r for p in snaps]),
        snap_t_theta=np.array([p.t_theta for p in snaps]),
        snap_living=np.array([p.living for p in snaps]),
        unloaded_r=unloaded.r, unloaded_t_r=unloaded.t_r, unloaded_t_theta=unloaded.t_theta,
        unloaded_living=living_u,
        loaded_hoop_edge=final.hoop_stress_edge,
        unloaded_hoop_edge=unloaded.hoop_stress_edge,
        unloaded_hoop_centre=unloaded.hoop_stress_centre,
        unloaded_radial_max=float(np.max(unloaded.t_r[living_u])),
        unloaded_hoop_zero=_sign_change(unloaded.r[living_u], unloaded.t_theta[living_u]),
        unloaded_radius=unloaded.radius,
        resorbed_cells=final.resorbed_cells, resorbed_core_radius=final.resorbed_core_radius,
        volume_final=float(run.volume_ratio[-1]), state_per_cell=int(run.y.shape[1] // n))


def _profile_difference(coarse: Fig6Run, fine: Fig6Run, field: str) -> tuple[float, float]:
    """Largest ``|fine - coarse|`` of a ``snap_*`` field at the coarse centroids, over the
    snapshots and the cells living on both grids, and the initial radius where it is."""
    worst, where = 0.0, float("nan")
    for k in range(len(coarse.snap_t)):
        at = coarse.snap_R[k]
        fine_values = np.interp(at, fine.snap_R[k], getattr(fine, field)[k])
        both = _living_on_both(at, coarse.snap_living[k], fine.snap_R[k], fine.snap_living[k])
        gap = np.abs(fine_values - getattr(coarse, field)[k])[both]
        if gap.size and gap.max() > worst:
            worst, where = float(gap.max()), float(at[both][int(np.argmax(gap))])
    return worst, where


def _unloaded_difference(coarse: Fig6Run, fine: Fig6Run, field: str) -> float:
    """Largest ``|fine - coarse|`` of an ``unloaded_*`` stress at the coarse centroids."""
    at = coarse.snap_R[-1]
    both = _living_on_both(at, coarse.unloaded_living, fine.snap_R[-1], fine.unloaded_living)
    fine_values = np.interp(at, fine.snap_R[-1], getattr(fine, field))
    return float(np.max(np.abs(fine_values - getattr(coarse, field))[both]))


def _living_on_both(at, coarse_living, fine_R, fine_living) -> np.ndarray:
    """Coarse cells (centroids ``at``) that live, between fine cells that both live."""
    return coarse_living & (np.interp(at, fine_R, fine_living.astype(float)) == 1.0)


def grid_difference(coarse: Fig6Run, fine: Fig6Run) -> GridDifference:
    """The :class:`GridDifference` of two runs of one model (``fine.n == 2 coarse.n``)."""
    if fine.n != 2 * coarse.n:
        raise ValueError(f"the fine grid must double the coarse one, got n = {coarse.n}, "
                         f"{fine.n}")
    t_r, where = _profile_difference(coarse, fine, "snap_t_r")
    return GridDifference(
        n=np.array([coarse.n, fine.n]),
        volume=float(np.max(np.abs(fine.volume_at - coarse.volume_at))),
        volume_final=abs(fine.volume_final - coarse.volume_final),
        det_g=_profile_difference(coarse, fine, "snap_det_g")[0],
        det_a=_profile_difference(coarse, fine, "snap_det_a")[0],
        t_r=t_r, t_theta=_profile_difference(coarse, fine, "snap_t_theta")[0],
        unloaded_t_r=_unloaded_difference(coarse, fine, "unloaded_t_r"),
        unloaded_t_theta=_unloaded_difference(coarse, fine, "unloaded_t_theta"),
        loaded_hoop_edge=abs(fine.loaded_hoop_edge - coarse.loaded_hoop_edge),
        unloaded_hoop_edge=abs(fine.unloaded_hoop_edge - coarse.unloaded_hoop_edge),
        unloaded_hoop_centre=abs(fine.unloaded_hoop_centre - coarse.unloaded_hoop_centre),
        where_t_r=where)


def compute(quality: str = "draft") -> Fig6Data:
    """Run the caption's spheroid to its steady state: the well-posed model on two grids, the
    paper's model on one."""
    coarse_n, fine_n = WELL_POSED_N[check_quality(quality)]
    coarse = run_case(parameters(well_posed=True), coarse_n)
    fine = run_case(parameters(well_posed=True), fine_n)
    return Fig6Data(mu=MU, chi=CHI, sigma=SIGMA, kappa=KAPPA, load=LOAD, noise=NOISE, seed=SEED,
                    wellposed=fine, wellposed_coarse=coarse,
                    difference=grid_difference(coarse, fine),
                    paper=run_case(parameters(), PAPER_MODEL_N))


# ----------------------------------------------------------------------------- drawing
def _colors(k: int):
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.85, k - 1)] + [FINAL_COLOR]


def _label(t: float, final: bool) -> str:
    return rf"$\hat t={t:.3g}$ (steady)" if final else rf"$\hat t={t:.3g}$"


def _profiles(ax, run: Fig6Run, solid: str, dashed: str, colors) -> None:
    k = len(run.snap_t)
    for i in range(k):
        keep = run.snap_living[i]
        final = i == k - 1
        lw = 2.2 if final else 1.1
        for field, style in ((solid, "-"), (dashed, "--")):
            ax.plot(run.snap_r[i, keep], getattr(run, field)[i, keep], style, color=colors[i],
                    lw=lw, zorder=3 if final else 2)
    ax.set_xlabel(r"current radius $\hat r$")
    ax.set_xlim(0.0, None)


def _paper_final(ax, paper: Fig6Run, solid: str, dashed: str) -> None:
    """The paper's model's final state, thin, for comparison."""
    keep = paper.snap_living[-1]
    for field, style in ((solid, "-"), (dashed, "--")):
        ax.plot(paper.snap_r[-1, keep], getattr(paper, field)[-1, keep], style,
                color=PAPER_MODEL_COLOR, lw=0.7, zorder=4)


def _paper_label(paper: Fig6Run) -> str:
    return (f"paper's model ($\\ell_g=0$), N = {paper.n}:\nsteady state (thin; "
            f"{paper.resorbed_cells} resorbed\ncells at the centre, grid-dependent)")


def _difference_note(n, what: str) -> str:
    return f"N = {n[0]} vs {n[1]}: largest difference {what}"


def plot(data: Fig6Data, path):
    """Draw Fig. 6 to ``<path>.png`` and ``<path>.pdf``; return both paths."""
    run, paper, diff = data.wellposed, data.paper, data.difference
    fig = new_figure((11.0, 8.8))
    grid = fig.add_gridspec(2, 2, left=0.07, right=0.985, bottom=0.1, top=0.87, wspace=0.22,
                            hspace=0.32)
    ax_a, ax_b = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    ax_c, ax_d = fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    colors = _colors(len(run.snap_t))

    # A: volume
    show = run.t <= T_SHOW
    ax_a.plot(run.t[show], run.volume_ratio[show], color="k", lw=1.6)
    shown = paper.t <= T_SHOW
    ax_a.plot(paper.t[shown], paper.volume_ratio[shown], color=PAPER_MODEL_COLOR, lw=0.7,
              ls="--")
    for i, ts in enumerate(run.snap_t[:-1]):
        j = int(np.argmin(np.abs(run.t - ts)))
        ax_a.plot([ts], [run.volume_ratio[j]], "o", color=colors[i], ms=5, zorder=4)
    ax_a.axhline(run.volume_final, color=FINAL_COLOR, lw=1.0, ls=":")
    ax_a.set_xlim(0.0, T_SHOW)
    ax_a.set_xlabel(r"$\hat t$ (time of the tensor growth law)")
    ax_a.set_ylabel(r"$V/V_0$")
    ax_a.text(0.97, 0.64,
              f"size control: steady at $\\hat t={run.t_final:.3g}$, "
              f"$V/V_0={run.volume_final:.4f}$ (dotted)\n"
              + _difference_note(diff.n, f"{diff.volume:.1e}") + "\n"
              f"paper's model, N = {paper.n} (thin dashed): $V/V_0={paper.volume_final:.4f}$",
              transform=ax_a.transAxes, ha="right", va="top", fontsize=7.5)
    handles = [ax_a.plot([], [], "-", color=c, lw=2.2 if i == len(colors) - 1 else 1.1)[0]
               for i, c in enumerate(colors)]
    labels = [_label(ts, i == len(colors) - 1) for i, ts in enumerate(run.snap_t)]
    ax_a.legend(handles, labels, fontsize=7, ncol=2, loc="lower right",
                title="snapshots of B, C (dots)", title_fontsize=7, framealpha=0.9)
    ax_a.set_title("A   volume", loc="left", fontsize=10, fontweight="bold")

    # B: |G| and |A|
    _profiles(ax_b, run, "snap_det_g", "snap_det_a", colors)
    _paper_final(ax_b, paper, "snap_det_g", "snap_det_a")
    ax_b.plot([], [], "-", color=PAPER_MODEL_COLOR, lw=0.7, label=_paper_label(paper))
    ax_b.legend(fontsize=6.5, loc="lower right", framealpha=0.9)
    ax_b.set_ylabel(r"$|\mathbb{G}|$ (solid),  $|\mathbb{A}|$ (dashed)")
    ax_b.set_ylim(0.0, None)
    ax_b.text(0.97, 0.97, _difference_note(diff.n, f"$|\\mathbb{{G}}|$ {diff.det_g:.1e}, "
                                                 f"$|\\mathbb{{A}}|$ {diff.det_a:.1e}"),
              transform=ax_b.transAxes, ha="right", va="top", fontsize=7.5)
    ax_b.set_title(r"B   $|\mathbb{G}|$ and $|\mathbb{A}|$: noisy start, smooth steady state",
                   loc="left", fontsize=10, fontweight="bold")

    # C: stresses
    _profiles(ax_c, run, "snap_t_r", "snap_t_theta", colors)
    _paper_final(ax_c, paper, "snap_t_r", "snap_t_theta")
    ax_c.axhline(0.0, color="0.6", lw=0.6)
    ax_c.set_ylabel(r"$\hat T_R$ (solid),  $\hat T_\theta$ (dashed)")
    ax_c.text(0.97, 0.06, f"loaded edge hoop stress {run.loaded_hoop_edge:.3f} < 0:\n"
              r"all stresses compressive ($\hat p_{ext}=-1$)" + "\n"
              + _difference_note(diff.n, f"{max(diff.t_r, diff.t_theta):.1e}\n"
                                 f"(innermost cell; edge hoop stress {diff.loaded_hoop_edge:.1e})"),
              transform=ax_c.transAxes, ha="right", va="bottom", fontsize=7.5)
    ax_c.set_title("C   Cauchy stress under the load", loc="left", fontsize=10,
                   fontweight="bold")

    # D: residual stress
    keep = run.unloaded_living
    r, t_r, t_th = run.unloaded_r[keep], run.unloaded_t_r[keep], run.unloaded_t_theta[keep]
    ax_d.axhline(0.0, color="0.6", lw=0.6)
    _shade_hoop(ax_d, r, t_th, alpha=0.5)
    ax_d.plot(r, t_r, "-", color=FINAL_COLOR, lw=2.0, label=r"$\hat T_R$")
    ax_d.plot(r, t_th, "--", color=FINAL_COLOR, lw=2.0, label=r"$\hat T_\theta$")
    pk = paper.unloaded_living
    ax_d.plot(paper.unloaded_r[pk], paper.unloaded_t_r[pk], "-", color=PAPER_MODEL_COLOR,
              lw=0.7)
    ax_d.plot(paper.unloaded_r[pk], paper.unloaded_t_theta[pk], "--", color=PAPER_MODEL_COLOR,
              lw=0.7, label=f"paper's model, N = {paper.n}")
    if np.isfinite(run.unloaded_hoop_zero):
        ax_d.axvline(run.unloaded_hoop_zero, color="0.4", lw=0.6, ls=":")
    ax_d.set_xlim(0.0, run.unloaded_radius * 1.02)
    low = float(min(t_r.min(), t_th.min()))
    ax_d.set_ylim(low * 1.05, 0.75 * abs(low))  # room above for the notes
    ax_d.set_xlabel(r"current radius $\hat r$ (unloaded)")
    ax_d.set_ylabel(r"residual stress at $\hat p_{ext}=0$")
    # the legend below the axes, not on the curves (the hoop stress is shaded by its sign)
    ax_d.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3,
                frameon=False)
    ax_d.text(0.97, 0.97,
              f"hoop stress tensile at the periphery (edge {run.unloaded_hoop_edge:+.4f}),\n"
              f"compressive at the centre (innermost cell {run.unloaded_hoop_centre:+.3f});\n"
              f"radial stress compressive throughout (max {run.unloaded_radial_max:.2g})\n"
              + _difference_note(diff.n, f"{max(diff.unloaded_t_r, diff.unloaded_t_theta):.1e}"
                                 f" (edge hoop {diff.unloaded_hoop_edge:.1e})") + "\n"
              f"paper's model: edge {paper.unloaded_hoop_edge:+.4f}, innermost living cell "
              f"{paper.unloaded_hoop_centre:+.2f} (off scale, grows with N)",
              transform=ax_d.transAxes, ha="right", va="top", fontsize=7)
    ax_d.set_title("D   residual stress after unloading", loc="left", fontsize=10,
                   fontweight="bold")

    fig.suptitle(rf"Fig. 6  realistic scenario: $\hat\kappa={data.kappa:g}$, "
                 rf"$\hat\chi={data.chi:g}$, $\hat\mu^*={data.mu:g}$, "
                 rf"$\hat\sigma^*={data.sigma:g}$, $\hat p_{{ext}}={data.load:g}$", fontsize=11,
                 y=0.985)
    fig.text(0.5, 0.93,
             f"colours: the well-posed model ({model_text(run.params)}, "
             f"docs/numerics.md), N = {run.n}, grid-converged: each panel states its largest "
             f"difference to N = {data.wellposed_coarse.n};\n"
             f"thin black: the paper's model ($\\ell_g=0$) at N = {paper.n}, whose centre is "
             f"singular (resorbed core of {paper.resorbed_cells} cells, not drawn, and centre "
             f"stresses that grow with N). Noisy start: amplitude {data.noise:g}, seed "
             f"{data.seed}", ha="center", va="center", fontsize=7.5, color="0.25")
    return save(fig, path)


def _shade_hoop(ax, r, t_theta, *, alpha: float) -> None:
    """Shade the hoop stress: tensile red, compressive blue."""
    ax.fill_between(r, 0.0, t_theta, where=t_theta >= 0, color="#e8a0a0", alpha=alpha, lw=0,
                    interpolate=True)
    ax.fill_between(r, 0.0, t_theta, where=t_theta < 0, color="#9fb8e0", alpha=alpha, lw=0,
                    interpolate=True)
