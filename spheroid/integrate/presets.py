"""Accuracy presets: named settings of grid, tolerances and bisection tolerance.

``fast`` for a quick look at the shape of a result, ``default`` for everyday work, ``accurate``
for a publication. Each preset's measured error and time on the Fig. 6 workload are in the README
(``sizecontrol tradeoff`` reproduces them). Explicit arguments always override a preset.
"""

from __future__ import annotations

from dataclasses import dataclass

from symbolic.errors import check_choice

__all__ = ["Accuracy", "PRESETS", "preset"]


@dataclass(frozen=True)
class Accuracy:
    """One preset: grid cells ``n``, integrator tolerances, the steady-state threshold of the
    outcome test (a looser integrator leaves a higher noise floor in the rates near a steady
    state, so the threshold follows ``rtol``), and the bisection tolerance of phase boundaries
    ``boundary_tol`` (in ``mu*``)."""

    name: str
    n: int
    rtol: float
    atol: float
    steady_rate: float
    boundary_tol: float


PRESETS = {
    "fast": Accuracy("fast", n=25, rtol=1e-4, atol=1e-7, steady_rate=1e-5, boundary_tol=1e-2),
    "default": Accuracy("default", n=50, rtol=1e-6, atol=1e-9, steady_rate=1e-6,
                        boundary_tol=1e-3),
    "accurate": Accuracy("accurate", n=200, rtol=1e-8, atol=1e-11, steady_rate=1e-8,
                         boundary_tol=1e-4),
}


def preset(name: str | None) -> Accuracy:
    """The preset called ``name`` (``None``: ``"default"``)."""
    if name is None:
        return PRESETS["default"]
    return PRESETS[check_choice("accuracy", name, tuple(PRESETS))]
