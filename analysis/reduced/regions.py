"""Analytic phase diagram of a reduced model in the ``(mu*, chi)`` plane.

The boundaries are the two lines derived in :func:`symbolic.phase.boundaries`:

.. math:: \\mu^*_{collapse} = -\\tfrac{5}{54}\\chi - \\hat c, \\qquad
          \\mu^*_{unbounded} = \\tfrac12 \\chi - \\hat c,

which meet at ``chi = 0`` (the classical theory, no size control) and open a "V" as ``chi`` grows
(paper, Figs. 2, 4A, 7A). The coefficients are ``-h(1/2)`` and ``-h(0)``, taken from the
generated module, not typed in. Regimes: collapse for ``mu < mu_collapse``; size control for
``mu_collapse <= mu < mu_unbounded``; unbounded growth for ``mu >= mu_unbounded``
(see :mod:`symbolic.phase` for why the boundaries belong where they do).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from analysis.reduced.model import ReducedModel
from symbolic import _generated as gen
from symbolic.errors import MAGNITUDE_MAX, ParameterError, check_instance, short_repr

__all__ = ["REGIMES", "REGIME_COLORS", "RegionDiagram", "regions", "classify", "as_chi_array"]

#: regime names, in the order of increasing mu*
REGIMES = ("collapse", "size_control", "unbounded")
#: colours of the paper's figures: red collapse, blue size control, yellow unbounded growth
REGIME_COLORS = {"collapse": "#e8a0a0", "size_control": "#9ec5e8", "unbounded": "#f3e29a"}


def as_chi_array(chi, name: str = "chi", *, max_ndim: int | None = None) -> np.ndarray:
    """``chi`` as a float array, checked finite, in ``[0, 1e6]`` and with at most ``max_ndim``
    dimensions (error names ``name``)."""
    if chi is None or isinstance(chi, (str, bytes)):
        raise ParameterError(f"`{name}` must be real numbers, got {short_repr(chi)}")
    try:
        values = np.asarray(chi, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"`{name}` must be real numbers, got {short_repr(chi)}") from None
    if max_ndim is not None and values.ndim > max_ndim:
        raise ParameterError(f"`{name}` must be a number or a 1-D sequence, got shape "
                             f"{values.shape}")
    if values.size == 0:
        raise ParameterError(f"`{name}` must not be empty")
    if not np.all(np.isfinite(values)):
        raise ParameterError(f"`{name}` must be finite, got {float(values[~np.isfinite(values)][0])!r}")
    if np.any(values < 0):
        raise ParameterError(f"`{name}` must be >= 0, got {float(values[values < 0][0]):g}")
    if np.any(values > MAGNITUDE_MAX):
        raise ParameterError(f"`{name}` must be <= {MAGNITUDE_MAX:g}, got "
                             f"{float(values[values > MAGNITUDE_MAX][0]):g}")
    return values


def _boundaries(model: ReducedModel, chi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    # written as 0 - ... so that chi = 0, c_hat = 0 gives +0.0, not -0.0
    return 0.0 - gen.H_MAX * chi - model.c_hat, 0.0 - gen.H_AT_ZERO * chi - model.c_hat


def classify(model: ReducedModel, chi, mu) -> np.ndarray:
    """Regime index (0 collapse, 1 size control, 2 unbounded) for every ``(chi, mu)`` pair."""
    chi = as_chi_array(chi)
    mu = np.asarray(mu, dtype=float)
    if not np.all(np.isfinite(mu)):
        raise ParameterError("`mu` must be finite")
    mu_collapse, mu_unbounded = _boundaries(model, chi)
    return np.where(mu < mu_collapse, 0, np.where(mu < mu_unbounded, 1, 2))


@dataclass(frozen=True)
class RegionDiagram:
    """Boundaries of the three regimes for an array of ``chi``.

    Attributes
    ----------
    model : the reduced model.
    chi, mu_collapse, mu_unbounded : arrays of equal shape.
    """

    model: ReducedModel
    chi: np.ndarray
    mu_collapse: np.ndarray
    mu_unbounded: np.ndarray

    @property
    def c_hat(self) -> float:
        return self.model.c_hat

    def rows(self) -> list[dict]:
        """One ``{"chi", "mu_collapse", "mu_unbounded"}`` dict per value of ``chi``."""
        return [
            {"chi": float(c), "mu_collapse": float(lo), "mu_unbounded": float(hi)}
            for c, lo, hi in zip(self.chi.ravel(), self.mu_collapse.ravel(),
                                 self.mu_unbounded.ravel())
        ]

    def to_records(self) -> list[dict]:
        """:meth:`rows` with the model (``model``, ``kappa``, ``load``, ``c_hat``) and the
        package version (:func:`spheroid.results.provenance.provenance`) in every row: flat, ready for
        ``pandas.DataFrame(records)`` or a CSV writer."""
        from spheroid.results.provenance import provenance

        fixed = {"model": self.model.model, "kappa": self.model.kappa, "load": self.model.load,
                 "c_hat": self.c_hat, **provenance()}
        return [{**row, **fixed} for row in self.rows()]

    def _title(self) -> str:
        return f"RegionDiagram({self.model.describe()}, c_hat = {self.c_hat:.6g})"

    def __repr__(self) -> str:
        """The model and the first rows of :meth:`rows` (a few lines, not the arrays)."""
        from spheroid.results.display import records_text

        return records_text(self._title(), self.rows(), ("chi", "mu_collapse", "mu_unbounded"))

    def _repr_html_(self) -> str:
        from spheroid.results.display import records_html

        return records_html(self._title(), self.rows(), ("chi", "mu_collapse", "mu_unbounded"))

    def plot(self, ax=None, *, mu_range=None, chi_max=None, points=(), legend=True,
             label=None, color=None, fill=None):
        """Draw the V-shaped diagram, ``mu*`` horizontal and ``chi`` vertical, regions coloured.

        Parameters
        ----------
        ax : matplotlib Axes or None (a new figure).
        mu_range : ``(mu_min, mu_max)``; default frames the V with a margin.
        chi_max : top of the vertical axis; default ``max(chi)``.
        points : ``(mu, chi)`` pairs to mark with black dots.
        legend : draw the Axes' legend (one entry per label, whatever was drawn before).
        label : legend entry of the boundary lines (default: the model, ``describe()``).
        color : colour of the lines (default: black, or the next overlay colour over another
            diagram; :func:`analysis.reduced.overlay.default_color`).
        fill : ``"regions"`` (the three regimes in the paper's colours), ``"band"`` (the
            size-control band only, hatched and translucent) or False; default ``"regions"``
            on an empty Axes and ``"band"`` over another diagram.

        Returns
        -------
        matplotlib.axes.Axes
        """
        import matplotlib.pyplot as plt  # plotting is optional: import on demand

        from .overlay import default_color, draw_diagram, has_diagram, one_legend

        if ax is None:
            _, ax = plt.subplots(figsize=(4.5, 3.5))
        first = not has_diagram(ax)
        top = float(np.max(self.chi)) if chi_max is None else float(chi_max)
        chi_line = np.linspace(0.0, top, 200)
        mu_c, mu_u = _boundaries(self.model, chi_line)
        if mu_range is None:
            width = max(float(mu_u[-1] - mu_c[-1]), 1.0)
            mu_range = (float(mu_c[-1]) - 0.4 * width, float(mu_u[-1]) + 0.4 * width)
        lo, hi = mu_range
        color = default_color(ax) if color is None else color
        draw_diagram(ax, chi_line, mu_c, mu_u, mu_range, fill=fill, color=color,
                     label=self.model.describe() if label is None else label,
                     regime_colors=REGIME_COLORS)
        for mu, chi in points:
            ax.plot([mu], [chi], "ko", ms=5)
        if first:
            ax.set_xlim(lo, hi)
            ax.set_ylim(0.0, top)
            ax.set_xlabel(r"$\hat\mu^*$")
            ax.set_ylabel(r"$\hat\chi$")
            ax.set_title(self.model.describe(), fontsize=9)
        else:
            ax.set_title("reduced models: see the legend", fontsize=9)
        if legend and first:
            one_legend(ax, loc="upper left")
        elif legend:  # overlays: beside the diagrams, not on them
            one_legend(ax, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
        return ax


def regions(model: ReducedModel, chi) -> RegionDiagram:
    """The analytic region boundaries of ``model`` for every value of ``chi``.

    Vectorised: 10^6 values take a few milliseconds.

    Examples
    --------
    >>> d = regions(ReducedModel("none"), [1.0])
    >>> float(round(d.mu_collapse[0], 12)), float(d.mu_unbounded[0])
    (-0.092592592593, 0.5)
    """
    check_instance("model", model, ReducedModel)
    chi = as_chi_array(chi, max_ndim=1)
    mu_collapse, mu_unbounded = _boundaries(model, chi)
    return RegionDiagram(model, chi, mu_collapse, mu_unbounded)
