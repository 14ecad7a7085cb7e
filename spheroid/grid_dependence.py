"""Which quantities of a run are known not to converge as the grid is refined.

For ``sigma* != 0`` the paper's model has a singular centre (``symbolic/centre.py``: near a
steady centre ``J ~ r^(3 sigma*)`` and the radial stress diverges like ``-r^(-3 sigma*)``), and a
resorbed core's long-time extent depends on ``N`` without limit (docs/numerics.md, "The centre"
and "A well-posed anisotropy"). A number that a user may quote must be grid-converged or say
that it is not; :func:`grid_dependence` is that statement for one run, by the measured rules
below (each one backed by a table of docs/numerics.md, re-runnable with
``sizecontrol convergence``):

* ``sigma* = 0``: nothing (uniform growth is an exact discrete equilibrium; the far field and
  the centre converge at second order).
* ``sigma* != 0``, paper anisotropy without ``core_radius``: the centre stresses (radial stress
  of the innermost living cell, unloaded hoop stress at the centre) follow the singularity and
  grow with ``N``.
* ``sigma* != 0`` and a resorbed region at the end of a long-time run (an outcome was decided):
  ``V/V0`` and every measure of the resorbed region, and the centre stresses (the innermost living
  cell sits at the grid's front). At a finite horizon (``undecided`` at ``t_end``, or
  ``simulate(observe_at=T)``) the whole-cell measures are quantised to the cell width, and
  ``V/V0`` and the interpolated front of :meth:`spheroid.result.SpheroidRun.horizon` converge in
  some cases and not in others (sigma* = -0.4, chi = 4, T = 200: front order 2.6, V/V0 order 1.2;
  sigma* = 0.15, chi = 6.5, T = 50: neither): they are flagged with that reason.
* A complete collapse is a converged statement; an unbounded run reports only the centre flags.

What converges in every case measured: the edge hoop stress (second order), the unloaded edge
hoop stress, the largest radius of the necrotic core (differences 3.3e-4, 8.2e-5, 1.4e-5 at
N = 25 ... 200, Fig. 6). The rules are conservative statements of measurements, not proofs: a
run can be checked directly with ``sizecontrol convergence`` at its parameters.
"""

from __future__ import annotations

__all__ = ["grid_dependence"]

_CENTRE = ("the centre is singular for sigma* != 0 (stress ~ -r^(-3 sigma*), symbolic/centre.py):"
           " the value is the innermost living cell's and grows with N")
_LONG_TIME_CORE = ("the long-time extent of a resorbed region depends on N without limit "
                   "(docs/numerics.md); quote the state at a fixed time instead")
_FINITE_HORIZON_CORE = ("at a fixed time the whole-cell measures are quantised to the cell width, "
                        "and V/V0 and the interpolated front converge in some cases only "
                        "(docs/numerics.md, Finite horizon); check with "
                        "`sizecontrol convergence --observe-at T`")

_RESORBED = ("resorbed_core_radius", "resorbed_fraction")


def grid_dependence(params, *, outcome: str, resorbed_cells: int) -> dict[str, str]:
    """The quantities of a run's final state that are not grid-converged, with the reason.

    Parameters
    ----------
    params : the run's :class:`spheroid.parameters.SpheroidParameters`.
    outcome : the run's outcome (``"undecided"`` at ``t_end`` is a finite-horizon state).
    resorbed_cells : number of resorbed cells in the final state.

    Returns
    -------
    dict mapping the keys of :meth:`spheroid.result.SpheroidRun.as_dict` (``"unloaded"`` centre
    stress as ``"unloaded.hoop_stress_centre"``) to the reason; empty if every reported number is
    known to converge.
    """
    flags: dict[str, str] = {}
    if params.sigma == 0.0 or outcome == "collapse":  # a complete collapse leaves no quantity
        return flags
    singular_centre = params.anisotropy == "paper" and params.core_radius == 0.0
    if singular_centre or resorbed_cells > 0:
        flags["radial_stress_centre"] = _CENTRE
        flags["unloaded.hoop_stress_centre"] = _CENTRE
    if resorbed_cells > 0 and outcome != "unbounded":
        core = _FINITE_HORIZON_CORE if outcome == "undecided" else _LONG_TIME_CORE
        for name in ("volume_ratio",) + _RESORBED:  # V/V0 contains the resorbed region's volume
            flags[name] = core
    return flags
