"""What a :class:`spheroid.results.run.SpheroidRun` is shown as beyond its summary: the figure of
:meth:`~spheroid.results.run.SpheroidRun.plot`, the dataset of
:meth:`~spheroid.results.run.SpheroidRun.to_xarray` and the paths of
:meth:`~spheroid.results.run.SpheroidRun.material_points` (their documentation is there). Apart from
:mod:`spheroid.results.run`, so that a run that only reports its summary (``sizecontrol simulate``)
does not compile this code.
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from ..model.discretization import LOG3
from .provenance import model_label, provenance

__all__ = ["material_paths", "to_xarray", "plot", "snapshot_indices"]


def material_paths(run, count: int, seed: int):
    """``(R, t, r, polar)`` of :class:`spheroid.results.run.MaterialPoints` for ``run``."""
    rng = np.random.default_rng(seed)
    R = np.sort(np.cbrt(rng.random(count)))
    polar = rng.uniform(0.0, 2.0 * np.pi, count)
    nodes = run.grid.nodes
    k = np.clip(np.searchsorted(nodes, R, side="right") - 1, 0, run.n - 1)
    frac = (R**3 - nodes[k] ** 3) / (nodes[k + 1] ** 3 - nodes[k] ** 3)
    radii = np.empty((len(run.t), count))
    for i in range(len(run.t)):
        rho = run.z[i, 1::2]
        q = run.z[i, 0::2]
        log_g = run.y[i, : run.n] + 2 * run.y[i, run.n:]
        log_v = q + log_g + np.log(run.grid.volumes)
        rho_in = np.concatenate(([-np.inf], rho[:-1]))
        with np.errstate(divide="ignore"):
            inside = LOG3 + log_v[k] + np.log(frac)
        radii[i] = np.exp(np.logaddexp(3 * rho_in[k], inside) / 3.0)
    return R, run.t.copy(), radii, polar


def to_xarray(run):
    """:meth:`spheroid.results.run.SpheroidRun.to_xarray` of ``run``."""
    try:
        import xarray as xr
    except ImportError:
        raise ImportError("SpheroidRun.to_xarray needs xarray: pip install "
                          "'sizecontrol[xarray]'") from None
    n = run.n
    disc = run.model
    profiles = [run._profiles(disc, y, z) for y, z in zip(run.y, run.z)]

    def over(attribute):
        return np.array([getattr(p, attribute) for p in profiles],
                        dtype=float).reshape(len(profiles), n)

    data = {"log_gamma_r": (("t", "cell"), run.y[:, :n],
                            {"long_name": "log of the radial growth gamma_R", "units": "1"}),
            "log_gamma_theta": (("t", "cell"), run.y[:, n:],
                                {"long_name": "log of the hoop growth gamma_theta",
                                 "units": "1"})}
    for name, (long_name, units) in run.FIELDS.items():
        data[name] = (("t", "cell"), over(name), {"long_name": long_name, "units": units})
    data["volume_ratio"] = ("t", np.asarray(run.volume_ratio, dtype=float),
                            {"long_name": "current volume over initial volume",
                             "units": "1"})
    data["radius"] = ("t", np.array([p.radius for p in profiles], dtype=float),
                      {"long_name": "current edge radius", "units": "initial radius"})
    coords = {"t": ("t", np.asarray(run.t, dtype=float),
                    {"long_name": "time", "units": "time of the growth law"}),
              "cell": ("cell", np.arange(n), {"long_name": "cell index from the centre"}),
              "R": ("cell", run.grid.centroids.copy(),
                    {"long_name": "initial radius of the cell centroid",
                     "units": "initial radius"})}
    attrs = {**{f"param_{k}": v for k, v in asdict(run.params).items()},
             "n": n, "method": run.method, "rtol": run.rtol, "atol": run.atol,
             "outcome": run.outcome, "status": int(run.status),
             "status_name": run.status.name, "message": run.reason,
             "t_final": run.t_final, "volume0": run.volume0,
             "title": "growing spheroid with an energetic cost of growth "
                      "(non-dimensional: shear modulus 1)"}
    origin = provenance(run.params)
    attrs["sizecontrol_version"] = origin["version"]
    attrs["model"] = origin["model"]
    attrs = {k: (int(v) if isinstance(v, bool) else v) for k, v in attrs.items()
             if v is not None}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def plot(run, axes=None, snapshots: int = 5):
    """:meth:`spheroid.results.run.SpheroidRun.plot` of ``run``; returns the array of Axes."""
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 2, figsize=(9, 6.5), constrained_layout=True)
    axes = np.asarray(axes).ravel()
    axes[0].plot(run.t, run.volume_ratio, "k-")
    axes[0].set_xlabel(r"$\hat t$")
    axes[0].set_ylabel(r"$V/V_0$")
    # resorbed cells (crushed remnants) are not drawn
    picks = snapshot_indices(run.t, snapshots)
    colors = plt.cm.viridis(np.linspace(0, 1, len(picks)))
    for color, i in zip(colors, picks):
        p = run.profiles(i)
        keep = p.living
        label = f"t = {run.t[i]:.3g}"
        axes[0].plot([run.t[i]], [run.volume_ratio[i]], "o", color=color, ms=4)
        axes[1].plot(p.r[keep], p.det_g[keep], "-", color=color, label=label)
        axes[1].plot(p.r[keep], p.det_a[keep], "--", color=color)
        axes[2].plot(p.r[keep], p.t_r[keep], "-", color=color, label=label)
        axes[2].plot(p.r[keep], p.t_theta[keep], "--", color=color)
    axes[1].set_xlabel(r"$\hat r$")
    axes[1].set_ylabel(r"$|\mathbb{G}|$ (solid), $|\mathbb{A}|$ (dashed)")
    axes[1].legend(fontsize=7, loc="best", title="snapshots (dots in the volume panel)",
                   title_fontsize=7)
    axes[2].set_xlabel(r"$\hat r$")
    axes[2].set_ylabel(r"$\hat T_R$ (solid), $\hat T_\theta$ (dashed)")
    unloaded = run.unloaded()
    keep = unloaded.living
    axes[3].plot(unloaded.r[keep], unloaded.t_r[keep], "k-", label=r"$\hat T_R$")
    axes[3].plot(unloaded.r[keep], unloaded.t_theta[keep], "k--", label=r"$\hat T_\theta$")
    axes[3].axhline(0.0, color="0.6", lw=0.6)
    axes[3].set_xlabel(r"$\hat r$")
    axes[3].set_ylabel("residual stress (unloaded)")
    axes[3].legend(fontsize=7)
    p = run.params
    axes[0].figure.suptitle(rf"$\hat\mu^*={p.mu:g}$, $\hat\chi={p.chi:g}$, "
                            rf"$\hat\sigma^*={p.sigma:g}$, $\hat\kappa={p.kappa:g}$, "
                            rf"$\hat p_{{ext}}={p.load:g}$; {model_label(p)}, N = {run.n}: "
                            f"{run.outcome}", fontsize=9)
    return axes


#: the first snapshot after the start, as a share of the run's duration (log spacing)
FIRST_SNAPSHOT = 1e-3


def snapshot_indices(t, count: int) -> np.ndarray:
    """Indices of about ``count`` recorded times ``t``: the first, then times spaced
    logarithmically from :data:`FIRST_SNAPSHOT` of the duration (or the first step, if later)
    to the last. A growing spheroid changes fast in its transient and slowly near its final
    state, so these fall where the state changes; equal times would all miss the transient.
    Increasing, no repeats."""
    t = np.asarray(t, dtype=float)
    if len(t) <= count:
        return np.arange(len(t))
    span = t[-1] - t[0]
    if not span > 0:
        return np.array([0, len(t) - 1])
    first = max(t[1] - t[0], FIRST_SNAPSHOT * span)
    wanted = t[0] + np.geomspace(first, span, count - 1)
    picks = np.clip(np.searchsorted(t, wanted), 0, len(t) - 1)
    return np.unique(np.concatenate(([0], picks, [len(t) - 1])))
