"""The physical parameters of the spheroid: :class:`SpheroidParameters`, validated at
construction (non-dimensional, shear modulus 1; docs/design.md, "The model").

Its defaults are the paper's realistic scenario (Fig. 6, :data:`spheroid.model.scenarios.FIG6`). The
deviatoric homeostatic stress comes in two models (:data:`ANISOTROPY_MODELS`): the paper's
uniform ``sigma*`` (``eq:deviatoric-hydrostatic-splot``) and one that vanishes smoothly at the
centre over a length ``ell`` of the current configuration (:mod:`spheroid.model.discretization`,
"Anisotropy in the current configuration").
"""

from __future__ import annotations

from dataclasses import dataclass

from symbolic.errors import (
    KAPPA_MAX_FULL,
    MAGNITUDE_MAX,
    ParameterError,
    check_choice,
    check_real,
    short_repr,
)

__all__ = ["SpheroidParameters", "ANISOTROPY_MODELS", "ELL_DEFAULT", "GROWTH_GRADIENT_WELL_POSED"]

#: the models of the deviatoric homeostatic stress: the paper's (uniform ``sigma``) and the one
#: that vanishes at the centre over ``ell`` in the current configuration (module docstring)
ANISOTROPY_MODELS = ("paper", "current")
#: ``ell`` of ``anisotropy = "current"`` when none is given
ELL_DEFAULT = 0.1
#: the recommended ``growth_gradient`` of the well-posed model (docs/numerics.md, "The well-posed
#: model"): the length measured to give grid-converged states, outcomes and phase lines
GROWTH_GRADIENT_WELL_POSED = 0.1


@dataclass(frozen=True)
class SpheroidParameters:
    """Physical parameters of the spheroid (non-dimensional, shear modulus 1).

    Defaults are the paper's realistic scenario (Fig. 6).

    Parameters
    ----------
    mu : hydrostatic homeostatic stress (chemical potential) ``mu*``.
    chi : growth penalty, ``>= 0``.
    sigma : deviatoric homeostatic stress ``sigma*`` (``> 0`` favours radial growth).
    kappa : bulk over shear modulus, ``> 0``.
    load : external pressure ``p_ext`` (``T_R = p_ext`` at the boundary; negative compresses).
    core_radius : optional regularisation: ``sigma`` is switched off smoothly for initial radius
        ``R < core_radius`` (0, the default, runs the paper's unregularised model).
    necrotic_floor : the resorption floor ``|G|_min`` in ``(0, 0.5]``: a crushed cell stops
        shrinking there and stays as inert necrotic tissue of finite volume (module docstring,
        "Resorbed cells"). The default ``1e-9`` is the paper model's numerical floor (dead
        tissue keeps at most ``1e-9`` of its volume); ``1e-3 ... 1e-1`` model a necrotic core
        that keeps ``0.1 ... 10 %`` of its volume.
    anisotropy : ``"paper"`` (default: ``sigma`` uniform, ``eq:full-sphere-gamma-R``) or
        ``"current"``: ``sigma(r) = sigma (1 - exp(-(r/ell)^2))`` at the current radius ``r``
        (module docstring, "Anisotropy in the current configuration").
    ell : the length of ``anisotropy = "current"`` (current radius, in units of the initial
        radius; default :data:`ELL_DEFAULT`); must be ``None`` for the paper's model.
    growth_gradient : the length ``ell_g >= 0`` of a gradient regularisation of the growth law
        (initial radius): the free energy gains ``(ell_g^2 / 2) |Grad log G|^2`` per initial
        volume, so the growth law ``eq:full-sphere-gamma-R``, ``-Theta`` gains the tensor
        Laplacian ``ell_g^2 Lap(log G)`` (:mod:`spheroid.model.discretization`, "Gradient
        regularisation of the growth law"). ``0`` (the default) is the paper's local law.
        Only the numpy kernels implement it (:func:`spheroid.solver.simulate`).
    """

    mu: float = 2.0
    chi: float = 6.5
    sigma: float = 0.15
    kappa: float = 1.0
    load: float = -1.0
    core_radius: float = 0.0
    necrotic_floor: float = 1e-9
    anisotropy: str = "paper"
    ell: float | None = None
    growth_gradient: float = 0.0

    def __post_init__(self):
        big = MAGNITUDE_MAX  # valid ranges: symbolic.errors.VALID_RANGES
        object.__setattr__(self, "mu", check_real("mu", self.mu, lower=-big, upper=big))
        object.__setattr__(self, "chi", check_real("chi", self.chi, lower=0.0, upper=big))
        object.__setattr__(self, "sigma", check_real("sigma", self.sigma, lower=-big, upper=big))
        object.__setattr__(self, "kappa", check_real("kappa", self.kappa, lower=0.0,
                                                     upper=KAPPA_MAX_FULL))
        object.__setattr__(self, "load", check_real("load", self.load, lower=-big, upper=big))
        object.__setattr__(self, "core_radius",
                           check_real("core_radius", self.core_radius, lower=0.0, upper=1.0))
        object.__setattr__(self, "necrotic_floor",
                           check_real("necrotic_floor", self.necrotic_floor, lower=0.0,
                                      lower_open=True, upper=0.5))
        object.__setattr__(self, "growth_gradient",
                           check_real("growth_gradient", self.growth_gradient, lower=0.0,
                                      upper=1.0))
        check_choice("anisotropy", self.anisotropy, ANISOTROPY_MODELS)
        if self.anisotropy == "paper":
            if self.ell is not None:
                raise ParameterError("`ell` is the length of anisotropy='current'; the paper's "
                                     f"model has none (got ell={short_repr(self.ell)})")
        else:
            ell = ELL_DEFAULT if self.ell is None else self.ell
            object.__setattr__(self, "ell", check_real("ell", ell, lower=0.0, lower_open=True,
                                                       upper=MAGNITUDE_MAX))
