"""Where an output came from: the package version and the model, in one dict.

Every output of the toolkit (command-line headers and JSON, tables and records of sweeps, the
attributes of an xarray export, saved runs, figure metadata and titles) says which model made it
through :func:`provenance`: the package version and every *model field*
(:data:`MODEL_FIELDS`: the choices next to the paper's model) with its value, and a short
:func:`model_label` that names the fields that differ from the paper's model (``"paper model"``
when none does). A table of two models concatenated (``pandas.concat``) therefore keeps them
apart, and two plots of two models carry two titles.
"""

from __future__ import annotations

from dataclasses import fields

from symbolic.version import __version__

from ..model.parameters import MODEL_FIELDS, SpheroidParameters

__all__ = ["MODEL_FIELDS", "PAPER_MODEL", "PROVENANCE_COLUMNS",
           "package_version", "model_differences", "model_label", "provenance", "figure_metadata"]

#: the paper model's value of each model field: its default
PAPER_MODEL = {f.name: f.default for f in fields(SpheroidParameters) if f.name in MODEL_FIELDS}
PAPER_MODEL = {name: PAPER_MODEL[name] for name in MODEL_FIELDS}
#: the keys of :func:`provenance` of a parameters object, in order: columns of every table
PROVENANCE_COLUMNS = ("version", "model") + MODEL_FIELDS


def package_version() -> str:
    """The version of ``sizecontrol`` (:data:`symbolic.version.__version__`, which the build
    reads too: the same in a source tree and in an installed copy)."""
    return __version__


def model_differences(params) -> dict:
    """The model fields of ``params`` whose value is not the paper model's, in the order of
    :data:`MODEL_FIELDS` (``{}`` for the paper's model).

    ``params`` is a :class:`~spheroid.model.parameters.SpheroidParameters` or an object that
    holds one as ``.params`` (a boundary problem, a map cell, a run).
    """
    if not isinstance(params, SpheroidParameters):
        params = params.params
    return params.model_variants()


def model_label(params) -> str:
    """``"paper model"``, or the differing model fields as ``name=value`` joined by ``", "``
    (``"growth_gradient=0.1"``): the text of headers and plot titles."""
    differences = model_differences(params)
    if not differences:
        return "paper model"
    return ", ".join(f"{name}={value:g}" if isinstance(value, float) else f"{name}={value}"
                     for name, value in differences.items())


def provenance(params=None) -> dict:
    """The provenance of an output made with ``params``: ``version`` (the package's),
    ``model`` (:func:`model_label`) and every model field with its value
    (:data:`MODEL_FIELDS`, the paper model's values included, so that records of several
    models have the same columns). Plain JSON data; ``params=None`` (an output of the reduced
    models, which have no model fields) gives the version only.
    """
    out = {"version": package_version()}
    if params is None:
        return out
    out["model"] = model_label(params)
    for name, paper in PAPER_MODEL.items():
        out[name] = getattr(params, name)
    return out


def figure_metadata(title: str, params=None, fmt: str = "png") -> dict | None:
    """The ``metadata`` of :meth:`matplotlib.figure.Figure.savefig` in the format ``fmt``
    (a file extension without the dot): the title, the package and its version, and, with
    ``params``, the model and its fields (:func:`provenance`), under the keys the format has
    (PNG: ``Title``, ``Software``, ``Description``; PDF: ``Title``, ``Creator``, ``Subject``;
    SVG: ``Title``, ``Creator``, ``Description``; PS and EPS: ``Creator``); None for the
    formats without metadata (JPEG, TIFF)."""
    info = provenance(params)
    software = f"sizecontrol {info['version']}"
    about = None
    if params is not None:
        fields = ", ".join(f"{k}={v}" for k, v in info.items() if k not in ("version", "model"))
        about = f"{info['model']} ({fields})"
    fmt = fmt.lower().lstrip(".")
    if fmt == "png":
        data = {"Title": title, "Software": software, "Description": about}
    elif fmt == "pdf":
        data = {"Title": title, "Creator": software, "Subject": about}
    elif fmt == "svg":
        data = {"Title": title, "Creator": software, "Description": about}
    elif fmt in ("ps", "eps"):
        data = {"Creator": f"{software}: {title}" + (f"; {about}" if about else "")}
    else:
        return None
    return {k: v for k, v in data.items() if v is not None}
