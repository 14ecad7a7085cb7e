"""The physical parameters of the spheroid: :class:`SpheroidParameters`, validated at
construction (non-dimensional, shear modulus 1; docs/design.md, "The model").

Its defaults are the paper's realistic scenario (Fig. 6, :data:`spheroid.model.scenarios.FIG6`). The
deviatoric homeostatic stress comes in two models (:data:`ANISOTROPY_MODELS`): the paper's
uniform ``sigma*`` (``eq:deviatoric-hydrostatic-splot``) and one that vanishes smoothly at the
centre over a length ``ell`` of the current configuration (:mod:`spheroid.model.discretization`,
"Anisotropy in the current configuration").
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from symbolic.errors import KAPPA_MAX_FULL, MAGNITUDE_MAX, ParameterError, short_repr

from .fields import parameter, validate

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

    mu: float = parameter(2.0, "hydrostatic homeostatic stress (chemical potential) mu*",
                          lower=-MAGNITUDE_MAX, upper=MAGNITUDE_MAX)
    chi: float = parameter(6.5, "growth penalty chi", lower=0.0, upper=MAGNITUDE_MAX)
    sigma: float = parameter(0.15, "deviatoric homeostatic stress sigma* (> 0 favours radial "
                             "growth)", lower=-MAGNITUDE_MAX, upper=MAGNITUDE_MAX)
    kappa: float = parameter(1.0, "bulk over shear modulus", lower=0.0, upper=KAPPA_MAX_FULL)
    load: float = parameter(-1.0, "external pressure p_ext (T_R = p_ext at the edge; < 0 "
                            "compresses)", lower=-MAGNITUDE_MAX, upper=MAGNITUDE_MAX)
    core_radius: float = parameter(0.0, "regularisation: sigma* switched off inside this "
                                   "initial radius (0: the paper's model)", lower=0.0, upper=1.0)
    necrotic_floor: float = parameter(1e-9, "resorption floor |G|_min: necrotic tissue keeps "
                                      "this share of its volume", lower=0.0, lower_open=True,
                                      upper=0.5)
    anisotropy: str = parameter("paper", "sigma* uniform (paper) or vanishing at the centre "
                                "over ell in the current configuration (current)",
                                choices=ANISOTROPY_MODELS)
    ell: float | None = parameter(None, "length of anisotropy='current' (current radius; "
                                  f"default {ELL_DEFAULT:g}); not used by the paper's model",
                                  lower=0.0, lower_open=True, upper=MAGNITUDE_MAX)
    growth_gradient: float = parameter(0.0, "the well-posed model: gradient regularisation "
                                       "of the growth law over this length (initial radius "
                                       "units; 0: the paper's model)", lower=0.0, upper=1.0,
                                       unit="initial radius")

    def __post_init__(self):
        validate(self)  # the ranges of the fields' metadata (symbolic.errors.VALID_RANGES)
        if self.anisotropy == "paper":
            if self.ell is not None:
                raise ParameterError("`ell` is the length of anisotropy='current'; the paper's "
                                     f"model has none (got ell={short_repr(self.ell)})")
        elif self.ell is None:
            object.__setattr__(self, "ell", ELL_DEFAULT)

    def model_variants(self) -> dict:
        """The model fields (:data:`MODEL_FIELDS`) in which this model differs from the
        paper's, in that order (``{}`` for the paper's model): the provenance that every output
        of a run carries (:mod:`spheroid.results.provenance`)."""
        paper = {f.name: f.default for f in fields(self)}
        return {name: getattr(self, name) for name in MODEL_FIELDS
                if getattr(self, name) != paper[name]}

    def well_posed(self, length: float | None = None) -> "SpheroidParameters":
        """The same point in the well-posed model: the gradient regularisation of the growth
        law over ``length`` (default :data:`GROWTH_GRADIENT_WELL_POSED`)."""
        return replace(self, growth_gradient=GROWTH_GRADIENT_WELL_POSED if length is None
                       else length)

    @property
    def is_well_posed(self) -> bool:
        """True for the well-posed model (a gradient regularisation of the growth law)."""
        return self.growth_gradient > 0.0


#: the fields that choose a model next to the paper's (:meth:`SpheroidParameters.model_variants`);
#: their defaults are the paper's model
MODEL_FIELDS = ("growth_gradient", "necrotic_floor", "core_radius", "anisotropy", "ell")
