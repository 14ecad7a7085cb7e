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
  ``V/V0`` and the interpolated front of :meth:`spheroid.results.run.SpheroidRun.horizon` converge in
  some cases and not in others (sigma* = -0.4, chi = 4, T = 200: the front settles to 2.4e-5 at
  N = 800, V/V0 at order 1.2; sigma* = 0.15, chi = 6.5, T = 50 and T = 200: neither, the
  T = 200 values moving back at N = 800): they are flagged with that reason.
* A complete collapse is a converged statement; an unbounded run reports only the centre flags.
* The growth law with a gradient regularisation (``growth_gradient = ell_g > 0``,
  docs/wellposed_study.md) has a regular centre and converges at second order where it was
  measured (ell_g = 0.1 and 0.05, N = 50 ... 400, i.e. ``N ell_g >= 2.5``) except the centre
  stress of the innermost cell (observed order 1.1 to 1.4): only that is flagged once
  ``N ell_g >= RESOLVED_CELLS``; below that the gradient length is not resolved and every
  value is flagged as such.

:func:`line_grid_dependence` does the same for a phase line of
:func:`analysis.phase.boundary.find_boundary` (docs/numerics.md, "Phase boundaries with
sigma* != 0", and docs/wellposed_study.md):

* ``unbounded``: converged in every model measured (to 4 digits).
* ``collapse`` and ``survival`` for ``sigma* != 0`` without a resolved gradient
  regularisation: they follow a resorption front, which the grid places (for the paper's model
  at sigma* = 0.15 the survival line drifts by +0.11 per doubling of N and the collapse line
  converges at first order to about the bracket width; at sigma* = -0.4 the collapse line jumps
  with N; with the current-configuration ramp the collapse line's differences grow).
* The finite-horizon line (resorbed share at ``T``) for ``sigma* != 0``: converged at
  sigma* = -0.4, chi = 4 (T = 200, order ~2), not at sigma* = 0.15, chi = 6.5.

What converges in every case measured: the edge hoop stress (second order), the unloaded edge
hoop stress, the largest radius of the necrotic core (differences 3.3e-4, 8.2e-5, 1.4e-5 at
N = 25 ... 200, Fig. 6). The rules are conservative statements of measurements, not proofs: a
run can be checked directly with ``sizecontrol convergence`` at its parameters.
"""

from __future__ import annotations

__all__ = ["RESOLVED_CELLS", "grid_dependence", "line_grid_dependence"]

#: cells per gradient length ``growth_gradient`` from which the regularised model counts as
#: resolved (the study measured second order from ``N ell_g = 2.5``; 5 leaves a margin)
RESOLVED_CELLS = 5.0

_CENTRE = ("the centre is singular for sigma* != 0 (stress ~ -r^(-3 sigma*), symbolic/centre.py):"
           " the value is the innermost living cell's and grows with N")
_LONG_TIME_CORE = ("the long-time extent of a resorbed region depends on N without limit "
                   "(docs/numerics.md); quote the state at a fixed time instead")
_FINITE_HORIZON_CORE = ("at a fixed time the whole-cell measures are quantised to the cell width, "
                        "and V/V0 and the interpolated front converge in some cases only "
                        "(docs/numerics.md, Finite horizon); check with "
                        "`sizecontrol convergence --observe-at T`")

_RESORBED = ("resorbed_core_radius", "resorbed_fraction")


_UNRESOLVED = ("the gradient length growth_gradient is resolved by fewer than "
               f"{RESOLVED_CELLS:g} cells (N growth_gradient < {RESOLVED_CELLS:g}); refine N")
_REGULAR_CENTRE = ("the centre is regular with growth_gradient > 0, but this is the innermost "
                   "cell's value, not the centre's: it converges more slowly than second order "
                   "(docs/numerics.md); check with `sizecontrol convergence` at this point")
_FRONT_LINE = ("for sigma* != 0 this line follows a resorption front that the grid places "
               "(docs/numerics.md, Phase boundaries with sigma* != 0); use growth_gradient > 0 "
               "for a grid-converged line")
_HORIZON_LINE = ("for sigma* != 0 the finite-horizon line converges in some cases only "
                 "(docs/numerics.md, Finite horizon); check with `sizecontrol convergence "
                 "--observe-at T --boundary`")


def _regularised(params, n: int | None) -> bool | None:
    """True for a resolved gradient regularisation, None for an unresolved one, False without."""
    if params.growth_gradient <= 0.0:
        return False
    if n is not None and n * params.growth_gradient < RESOLVED_CELLS:
        return None
    return True


def line_grid_dependence(params, side: str, *, n: int | None = None) -> str | None:
    """Why a phase line of ``params`` (all but ``mu*``) on ``n`` cells is not grid-converged,
    or None if it is known to converge (module docstring).

    ``side`` is ``"collapse"``, ``"survival"``, ``"unbounded"`` or ``"horizon"`` (the
    finite-horizon line of :mod:`analysis.phase.horizon`).
    """
    regularised = _regularised(params, n)
    if regularised is None:
        return _UNRESOLVED
    if params.sigma == 0.0 or regularised or side == "unbounded":
        return None
    return _HORIZON_LINE if side == "horizon" else _FRONT_LINE


def grid_dependence(params, *, outcome: str, resorbed_cells: int,
                    n: int | None = None) -> dict[str, str]:
    """The quantities of a run's final state that are not grid-converged, with the reason.

    Parameters
    ----------
    params : the run's :class:`spheroid.model.parameters.SpheroidParameters`.
    n : the run's number of cells (None: the resolution of ``growth_gradient`` is not judged).
    outcome : the run's outcome (``"undecided"`` at ``t_end`` is a finite-horizon state).
    resorbed_cells : number of resorbed cells in the final state.

    Returns
    -------
    dict mapping the keys of :meth:`spheroid.results.run.SpheroidRun.as_dict` (``"unloaded"`` centre
    stress as ``"unloaded.hoop_stress_centre"``) to the reason; empty if every reported number is
    known to converge.
    """
    flags: dict[str, str] = {}
    if params.sigma == 0.0 or outcome == "collapse":  # a complete collapse leaves no quantity
        return flags
    regularised = _regularised(params, n)
    if regularised is None:
        return {name: _UNRESOLVED for name in ("volume_ratio", "hoop_stress_edge",
                                               "radial_stress_centre", "resorbed_fraction")}
    if regularised and resorbed_cells == 0:
        flags["radial_stress_centre"] = _REGULAR_CENTRE
        flags["unloaded.hoop_stress_centre"] = _REGULAR_CENTRE
        return flags
    singular_centre = (params.anisotropy == "paper" and params.core_radius == 0.0
                       and not regularised)
    if singular_centre or resorbed_cells > 0:
        flags["radial_stress_centre"] = _CENTRE
        flags["unloaded.hoop_stress_centre"] = _CENTRE
    if resorbed_cells > 0 and outcome != "unbounded":
        core = _FINITE_HORIZON_CORE if outcome == "undecided" else _LONG_TIME_CORE
        for name in ("volume_ratio",) + _RESORBED:  # V/V0 contains the resorbed region's volume
            flags[name] = core
    return flags
