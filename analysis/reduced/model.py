"""The reduced scalar models: no mechanics, the loaded bar, the loaded homogeneous sphere.

Each is exact for its geometry (the paper's sections 3.1, 4.1 and appendix B) and reduces the
tensor growth law to

.. math:: \\frac{d \\log g}{dt} = n \\, f(g), \\qquad f(g) = \\mu^* + \\chi h(g) + \\hat c,

with ``g = |G|``, ``h`` of ``eq:h-definition`` and ``c_hat`` of ``eq:c-bar-definition`` /
``eq:c-definition``. ``n`` is the number of growing directions (3 for isotropic growth, 1 for the
bar): this package keeps the time of the tensor law, whereas the paper's printed scalar equations
drop the factor 3 (docs/design.md, point 3; :mod:`symbolic.reductions`).

``f`` is evaluated through the logistic variables ``s = g/(1+g)``, ``sc = 1/(1+g)`` from
``u = log g``, in which ``h = -1/2 + 4 s sc^2`` has neither overflow nor cancellation for any
``g`` in ``[0, inf]``.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from analysis.reduced.equilibria import BarState, SphereState, bar_equilibrium, sphere_equilibrium
from spheroid.model.parameters import SpheroidParameters
from symbolic import _generated as gen
from symbolic.errors import (
    KAPPA_MAX_REDUCED,
    MAGNITUDE_MAX,
    ParameterError,
    check_choice,
    check_real,
)

__all__ = ["MODELS", "ReducedModel", "logistic", "h", "rate", "log_slope"]

#: the reduced models, by their command-line names
MODELS = ("none", "bar", "sphere")
_DIRECTIONS = {"none": 3, "bar": 1, "sphere": 3}
_LOAD_NAMES = {"bar": "F_ext", "sphere": "p_ext"}
#: the defaults of the mechanical parameters, those of the full model
_DEFAULTS = SpheroidParameters()


def logistic(u):
    """``(s, sc) = (g/(1+g), 1/(1+g))`` from ``u = log g``, stable for every ``u`` incl. +-inf."""
    u = np.asarray(u, dtype=float)
    return np.exp(-np.logaddexp(0.0, -u)), np.exp(-np.logaddexp(0.0, u))


def h(g):
    """``h(g) = -4/(g+1)^3 + 4/(g+1)^2 - 1/2`` (``eq:h-definition``), for ``g`` in ``[0, inf]``."""
    with np.errstate(divide="ignore"):
        s, sc = logistic(np.log(np.asarray(g, dtype=float)))
    return gen.h_logistic(s, sc)


def rate(u, chi, shifted_mu):
    """Per-direction growth rate ``f = mu + c_hat + chi h(e^u)``; ``shifted_mu = mu + c_hat``."""
    s, sc = logistic(u)
    return shifted_mu + chi * gen.h_logistic(s, sc)


def log_slope(u, chi):
    """``d f / d log g = chi g h'(g)`` at ``g = e^u``."""
    s, sc = logistic(u)
    return chi * gen.log_slope_logistic(s, sc)


@dataclass(frozen=True)
class ReducedModel:
    """One of the three reduced models with its mechanical parameters, validated.

    Parameters
    ----------
    model : ``"none"``, ``"bar"`` or ``"sphere"``.
    kappa : bulk over shear modulus, ``0 <= kappa <= 1e6``
        (:data:`symbolic.errors.KAPPA_MAX_REDUCED`); not allowed for ``"none"``. Default: that
        of :class:`~spheroid.model.parameters.SpheroidParameters` (1).
    load : ``F_ext`` for the bar, ``p_ext`` for the sphere (negative compresses),
        ``|load| <= 1e6``; not allowed for ``"none"``. Default: that of
        :class:`~spheroid.model.parameters.SpheroidParameters` (-1, the paper's Fig. 6), so
        that a point gives the same answer in the reduced and the full model.

    Attributes
    ----------
    c_hat : the constant of the reduced rate (0 without mechanics).
    state : the homogeneous elastic equilibrium (:class:`BarState`, :class:`SphereState`) or None.
    directions : number of growing directions ``n`` in ``d log g/dt = n f(g)``.

    Raises
    ------
    ParameterError
        for an unknown model, a negative or non-finite ``kappa``, a non-finite load, or a
        ``kappa``/``load`` given to ``"none"``.
    NoEquilibriumError
        when the load has no equilibrium on the physical branch.
    """

    model: str = "sphere"
    kappa: float | None = None
    load: float | None = None
    c_hat: float = field(init=False, repr=False)
    state: BarState | SphereState | None = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        check_choice("model", self.model, MODELS)
        if self.model == "none":
            for name in ("kappa", "load"):
                if getattr(self, name) is not None:
                    raise ParameterError(f"`{name}` has no meaning for model 'none' (no mechanics)")
            object.__setattr__(self, "c_hat", 0.0)
            object.__setattr__(self, "state", None)
            return
        # valid ranges (symbolic.errors.VALID_RANGES): c_hat is a difference of terms of size
        # kappa that cancel to O(load); beyond KAPPA_MAX_REDUCED it keeps fewer than 11 digits
        kappa = check_real("kappa", _DEFAULTS.kappa if self.kappa is None else self.kappa,
                           lower=0.0, upper=KAPPA_MAX_REDUCED)
        load = check_real("load", _DEFAULTS.load if self.load is None else self.load,
                          lower=-MAGNITUDE_MAX, upper=MAGNITUDE_MAX)
        if 0.0 < kappa < sys.float_info.min:  # a subnormal overflows the equilibrium's
            kappa = 0.0  # polynomial; c_hat is continuous at 0 (equal to 1e-300's, measured)
        object.__setattr__(self, "kappa", kappa)
        object.__setattr__(self, "load", load)
        if self.model == "bar":
            state = bar_equilibrium(kappa, load)
            c_hat = gen.bar_c_hat(state.alpha, state.alpha_z, kappa, load)
        else:
            state = sphere_equilibrium(kappa, load)
            c_hat = gen.sphere_c_hat(state.a, kappa, load)
        object.__setattr__(self, "state", state)
        object.__setattr__(self, "c_hat", float(c_hat))

    @property
    def directions(self) -> int:
        return _DIRECTIONS[self.model]

    def describe(self) -> str:
        """A short human-readable description, e.g. ``bar (kappa=1, F_ext=-1)``."""
        if self.model == "none":
            return "no mechanics"
        return f"{self.model} (kappa={self.kappa:g}, {_LOAD_NAMES[self.model]}={self.load:g})"
