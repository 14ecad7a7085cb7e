"""Fig. 6: the qualitatively realistic scenario of spheroid growth (``fig:realistic-scenario``).

Caption parameters: ``kappa = 1``, ``chi = 6.5``, ``mu* = 2``, ``sigma* = 0.15``, ``p_ext = -1``
(compression); the full radial spheroid (:func:`spheroid.solver.simulate`, BDF, time of the
tensor growth law) from a noisy initial growth field: ``|G| = 1`` plus smooth seeded noise of
amplitude ``NOISE = 0.05`` in ``log gamma_R`` and ``log gamma_theta`` (``SEED = 1``;
:func:`spheroid.initial.initial_growth`, the same continuous field on every grid). The run goes on
until the steady test (``max |d log gamma/dt| < 1e-6`` in every living cell) decides size control.

* **A** ``V/V0`` against time, with the snapshot times of B and C marked.
* **B** ``|G|`` (solid) and ``|A|`` (dashed) against the current radius at snapshot times (colour:
  time; the final, steady state thick and rose).
* **C** ``T_R`` (solid) and ``T_theta`` (dashed) at the same times.
* **D** the residual stress: the final growth field re-equilibrated with ``p_ext = 0``
  (``SpheroidRun.unloaded``).

Grid: ``n = 50`` cells (draft) or ``n = 200`` (paper); build times are in docs/figures.md.

What matches the caption (measured at n = 25, 50, 100, 200):

* Size control: ``V/V0`` rises to a maximum of about 2.00 at ``t ~ 1.2`` and settles at
  ``V/V0 = 1.9578`` (1.95778-1.95790 over n = 25-200); within 1e-3 of it from ``t ~ 8``.
* The initial ``|G|`` and ``|A|`` profiles are noisy, the final ones smooth (the noise dies out:
  the final state is that of a uniform start to 1e-4, ``tests/test_spheroid_outcomes.py``).
* The loaded final stresses are compressive everywhere; the loaded edge hoop stress is
  ``-0.6456`` (all grids to 3e-4).
* After unloading, the hoop stress is tensile at the periphery (edge ``+0.2979``, all grids
  to 2e-4) and compressive at the centre; it changes sign once, near ``r ~ 0.7`` of the
  unloaded radius ``~ 1.2``. The unloaded radial stress is compressive throughout (negative in
  every living cell, zero at the free edge).

What the caption does not say (docs/design.md, point 5): for ``sigma* != 0`` a steady state needs
``|A| (T_theta - T_R) = 3 sigma*/2``, so ``T_R`` diverges logarithmically at the centre and the
innermost cells are crushed and resorbed (``|G| -> 0`` from ``t ~ 7``). The run therefore ends
with a *resorbed core* of a few cells at the centre inside a living body: ``resorbed_cells`` =
1, 2, 4, 10 at n = 25, 50, 100, 200, i.e. ``resorbed_core_radius`` (initial radius) = 0.04 at
n = 25-100, 0.05 at 200 and 0.0675 at 400 (docs/numerics.md): it depends
on the grid, while the far field (volume, edge stresses, profiles away from the centre)
converges. The centre values (innermost
living cell) do not converge either: the unloaded centre hoop stress is -3.8, -4.8, -5.9, -6.4 at
n = 25, 50, 100, 200; only its sign is reported as a result. Resorbed cells (``~living``) carry
the crushed remnant of their material and are not drawn.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spheroid.parameters import SpheroidParameters
from spheroid.presets import preset
from spheroid.scenarios import FIG6
from spheroid.solver import simulate

from . import QUALITY_PRESETS
from ._common import check_quality, new_figure, save

__all__ = ["CHI", "KAPPA", "LOAD", "MU", "NOISE", "SEED", "SIGMA", "Fig6Data", "compute",
           "parameters", "plot"]

#: the caption's parameters (:data:`spheroid.scenarios.FIG6`)
MU, CHI, SIGMA, KAPPA, LOAD = (FIG6.params.mu, FIG6.params.chi, FIG6.params.sigma,
                               FIG6.params.kappa, FIG6.params.load)
NOISE = 0.05
SEED = 1
T_END = 1000.0  # an upper bound: the run stops when the steady test decides size control
#: requested snapshot times of B and C (the final state is added); the nearest recorded state is
#: drawn
SNAPSHOT_TIMES = (0.0, 0.05, 0.15, 0.4, 1.0, 3.0, 10.0)
T_SHOW = 12.0  # time axis of A (the run goes on, with relative volume changes below 1e-3)
FINAL_COLOR = "#d9467a"  # rose: the final (equilibrium) state, as in the caption
_N = {quality: preset(name).n for quality, name in QUALITY_PRESETS.items()}


def parameters() -> SpheroidParameters:
    """The caption's parameters."""
    return FIG6.params


@dataclass(frozen=True, eq=False)
class Fig6Data:
    """Data of Fig. 6 (plain arrays; ``k`` snapshots of ``n`` cells).

    Attributes
    ----------
    mu, chi, sigma, kappa, load : caption parameters; ``noise``, ``seed`` the initial noise.
    n : grid cells; ``outcome``, ``reason``, ``t_final`` of the run; ``seconds`` its wall time.
    t, volume_ratio : (m,) recorded times and ``V/V0``.
    snap_t : (k,) snapshot times (the last is ``t_final``).
    snap_r, snap_det_g, snap_det_a, snap_t_r, snap_t_theta : (k, n) cell profiles (current
        radius of the cell centroids, ``|G|``, ``|A|``, ``T_R``, ``T_theta``).
    snap_living : (k, n) cells that carry material (resorbed cells are not drawn).
    unloaded_r, unloaded_t_r, unloaded_t_theta, unloaded_living : (n,) the final growth field
        re-equilibrated at ``p_ext = 0``.
    loaded_hoop_edge : ``T_theta`` at the edge of the final loaded state.
    unloaded_hoop_edge, unloaded_hoop_centre : ``T_theta`` of the unloaded state at the edge and
        in the innermost living cell (the centre value depends on the grid; its sign does not).
    unloaded_radial_max : the largest ``T_R`` over the living cells of the unloaded state.
    unloaded_hoop_zero : current radius where the unloaded ``T_theta`` changes sign (NaN if
        it does not).
    unloaded_radius : outer radius of the unloaded body.
    resorbed_cells, resorbed_core_radius : the resorbed core at the end (initial radius).
    volume_final : ``V/V0`` at the end.
    state_per_cell : ODE unknowns per cell (2: ``log gamma_R``, ``log gamma_theta``; no other
        field, such as a nutrient concentration, is evolved).
    """

    mu: float
    chi: float
    sigma: float
    kappa: float
    load: float
    noise: float
    seed: int
    n: int
    outcome: str
    reason: str
    t_final: float
    seconds: float
    t: np.ndarray
    volume_ratio: np.ndarray
    snap_t: np.ndarray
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


def _sign_change(r: np.ndarray, f: np.ndarray) -> float:
    """The radius of the first sign change of ``f`` (linear interpolation); NaN if none."""
    k = np.flatnonzero(np.signbit(f[:-1]) != np.signbit(f[1:]))
    if k.size == 0:
        return float("nan")
    i = int(k[0])
    return float(r[i] - f[i] * (r[i + 1] - r[i]) / (f[i + 1] - f[i]))


def compute(quality: str = "draft") -> Fig6Data:
    """Run the spheroid of the caption to its steady state and collect the profiles."""
    n = _N[check_quality(quality)]
    run = simulate(parameters(), n=n, t_end=T_END, noise=NOISE, seed=SEED)
    t = run.t
    picks = [int(np.argmin(np.abs(t - s))) for s in SNAPSHOT_TIMES if s < run.t_final]
    picks = sorted(set(picks) | {len(t) - 1})
    snaps = [run.profiles(i) for i in picks]
    final = snaps[-1]
    unloaded = run.unloaded()
    living_u = unloaded.living
    return Fig6Data(
        mu=MU, chi=CHI, sigma=SIGMA, kappa=KAPPA, load=LOAD, noise=NOISE, seed=SEED, n=n,
        outcome=run.outcome, reason=run.reason, t_final=run.t_final,
        seconds=float(run.stats.seconds), t=t.copy(), volume_ratio=run.volume_ratio,
        snap_t=t[picks].copy(),
        snap_r=np.array([p.r for p in snaps]), snap_det_g=np.array([p.det_g for p in snaps]),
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


# ----------------------------------------------------------------------------- drawing
def _colors(k: int):
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(x) for x in np.linspace(0.0, 0.85, k - 1)] + [FINAL_COLOR]


def _label(t: float, final: bool) -> str:
    return rf"$\hat t={t:.3g}$ (steady)" if final else rf"$\hat t={t:.3g}$"


def _profiles(ax, data: Fig6Data, solid: np.ndarray, dashed: np.ndarray, colors) -> None:
    k = len(data.snap_t)
    for i in range(k):
        keep = data.snap_living[i]
        final = i == k - 1
        lw = 2.2 if final else 1.1
        ax.plot(data.snap_r[i, keep], solid[i, keep], "-", color=colors[i], lw=lw,
                label=_label(data.snap_t[i], final), zorder=3 if final else 2)
        ax.plot(data.snap_r[i, keep], dashed[i, keep], "--", color=colors[i], lw=lw,
                zorder=3 if final else 2)
    ax.set_xlabel(r"current radius $\hat r$")
    ax.set_xlim(0.0, None)


def plot(data: Fig6Data, path):
    """Draw Fig. 6 to ``<path>.png`` and ``<path>.pdf``; return both paths."""
    fig = new_figure((11.0, 8.4))
    grid = fig.add_gridspec(2, 2, left=0.07, right=0.985, bottom=0.07, top=0.89, wspace=0.22,
                            hspace=0.3)
    ax_a, ax_b = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    ax_c, ax_d = fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    colors = _colors(len(data.snap_t))

    # A: volume
    show = data.t <= T_SHOW
    ax_a.plot(data.t[show], data.volume_ratio[show], color="k", lw=1.6)
    for i, ts in enumerate(data.snap_t[:-1]):
        j = int(np.argmin(np.abs(data.t - ts)))
        ax_a.plot([ts], [data.volume_ratio[j]], "o", color=colors[i], ms=5, zorder=4)
    ax_a.axhline(data.volume_final, color=FINAL_COLOR, lw=1.0, ls=":")
    ax_a.set_xlim(0.0, T_SHOW)
    ax_a.set_xlabel(r"$\hat t$ (time of the tensor growth law)")
    ax_a.set_ylabel(r"$V/V_0$")
    ax_a.text(0.97, 0.62,
              f"size control: steady at $\\hat t={data.t_final:.3g}$\n"
              f"($\\max|d\\log\\gamma/d\\hat t|<10^{{-6}}$), $V/V_0={data.volume_final:.4f}$ "
              f"(dotted)",
              transform=ax_a.transAxes, ha="right", va="top", fontsize=8)
    handles = [ax_a.plot([], [], "-", color=c, lw=2.2 if i == len(colors) - 1 else 1.1)[0]
               for i, c in enumerate(colors)]
    labels = [_label(ts, i == len(colors) - 1) for i, ts in enumerate(data.snap_t)]
    ax_a.legend(handles, labels, fontsize=7, ncol=2, loc="lower right",
                title="snapshots of B, C (dots)", title_fontsize=7, framealpha=0.9)
    ax_a.set_title("A   volume", loc="left", fontsize=10, fontweight="bold")

    # B: |G| and |A|
    _profiles(ax_b, data, data.snap_det_g, data.snap_det_a, colors)
    ax_b.set_ylabel(r"$|\mathbb{G}|$ (solid),  $|\mathbb{A}|$ (dashed)")
    ax_b.set_ylim(0.0, None)
    ax_b.set_title(r"B   $|\mathbb{G}|$ and $|\mathbb{A}|$: noisy start, smooth steady state",
                   loc="left", fontsize=10, fontweight="bold")

    # C: stresses
    _profiles(ax_c, data, data.snap_t_r, data.snap_t_theta, colors)
    ax_c.axhline(0.0, color="0.6", lw=0.6)
    ax_c.set_ylabel(r"$\hat T_R$ (solid),  $\hat T_\theta$ (dashed)")
    ax_c.text(0.97, 0.06, f"loaded edge hoop stress {data.loaded_hoop_edge:.3f} < 0:\n"
              r"all stresses compressive ($\hat p_{ext}=-1$)", transform=ax_c.transAxes,
              ha="right", va="bottom", fontsize=8)
    ax_c.set_title("C   Cauchy stress under the load", loc="left", fontsize=10,
                   fontweight="bold")

    # D: residual stress
    keep = data.unloaded_living
    r, t_r, t_th = data.unloaded_r[keep], data.unloaded_t_r[keep], data.unloaded_t_theta[keep]
    ax_d.axhline(0.0, color="0.6", lw=0.6)
    ax_d.fill_between(r, 0.0, t_th, where=t_th >= 0, color="#e8a0a0", alpha=0.5, lw=0,
                      interpolate=True)
    ax_d.fill_between(r, 0.0, t_th, where=t_th < 0, color="#9fb8e0", alpha=0.5, lw=0,
                      interpolate=True)
    ax_d.plot(r, t_r, "-", color=FINAL_COLOR, lw=2.0, label=r"$\hat T_R$")
    ax_d.plot(r, t_th, "--", color=FINAL_COLOR, lw=2.0, label=r"$\hat T_\theta$")
    if np.isfinite(data.unloaded_hoop_zero):
        ax_d.axvline(data.unloaded_hoop_zero, color="0.4", lw=0.6, ls=":")
    ax_d.set_xlim(0.0, data.unloaded_radius * 1.02)
    low = float(min(t_r.min(), t_th.min()))
    ax_d.set_ylim(low * 1.05, 0.3 * abs(low))
    ax_d.set_xlabel(r"current radius $\hat r$ (unloaded)")
    ax_d.set_ylabel(r"residual stress at $\hat p_{ext}=0$")
    ax_d.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.1, 0.02))
    ax_d.text(0.97, 0.97,
              f"hoop stress tensile at the periphery (edge {data.unloaded_hoop_edge:+.3f}),\n"
              f"compressive at the centre (innermost living cell "
              f"{data.unloaded_hoop_centre:+.2f});\n"
              f"radial stress compressive throughout (max {data.unloaded_radial_max:.2g})",
              transform=ax_d.transAxes, ha="right", va="top", fontsize=8)
    zoom = ax_d.inset_axes([0.5, 0.1, 0.47, 0.42])
    outer = r > 0.45 * data.unloaded_radius
    zoom.axhline(0.0, color="0.6", lw=0.6)
    zoom.fill_between(r[outer], 0.0, t_th[outer], where=t_th[outer] >= 0, color="#e8a0a0",
                      alpha=0.6, lw=0, interpolate=True)
    zoom.fill_between(r[outer], 0.0, t_th[outer], where=t_th[outer] < 0, color="#9fb8e0",
                      alpha=0.6, lw=0, interpolate=True)
    zoom.plot(r[outer], t_r[outer], "-", color=FINAL_COLOR, lw=1.6)
    zoom.plot(r[outer], t_th[outer], "--", color=FINAL_COLOR, lw=1.6)
    span = 1.3 * float(np.max(np.abs(t_th[outer])))
    zoom.set_ylim(-span, span)
    zoom.set_xlim(float(r[outer][0]), data.unloaded_radius * 1.01)
    zoom.tick_params(labelsize=7)
    zoom.set_title("periphery (zoom)", fontsize=7, pad=2)
    ax_d.set_title("D   residual stress after unloading", loc="left", fontsize=10,
                   fontweight="bold")

    fig.suptitle(rf"Fig. 6  realistic scenario: $\hat\kappa={data.kappa:g}$, "
                 rf"$\hat\chi={data.chi:g}$, $\hat\mu^*={data.mu:g}$, "
                 rf"$\hat\sigma^*={data.sigma:g}$, $\hat p_{{ext}}={data.load:g}$", fontsize=11,
                 y=0.985)
    fig.text(0.5, 0.935,
             f"n = {data.n} cells; noisy start (amplitude {data.noise:g}, seed {data.seed}); "
             f"{data.resorbed_cells} resorbed cell(s) at the centre (initial radius "
             f"{data.resorbed_core_radius:.3g}, grid-dependent) are not drawn",
             ha="center", fontsize=8, color="0.3")
    return save(fig, path)
