"""Accuracy against cost of the spheroid solver: grid size, tolerance and integrator.

Every *setting* (grid cells ``N``, integrator, tolerance) is run on one of the workloads of
:data:`analysis.studies.WORKLOADS` (Fig. 6, with or without a regularised centre, a bisection, a
continuation), and its wall time, peak memory, right-hand-side evaluations and errors against a
reference are measured; the Pareto front of time against error says which settings are worth
using, and the presets are read off it. ``sizecontrol tradeoff`` runs it; docs/tradeoff.md holds
the results and describes the workloads, the grids and how each thing is measured.

The package, in the order the data flows (docs/tradeoff.md, "The code"): :mod:`~.grid` (the
settings and :data:`GRIDS`), :mod:`~.measure` (one setting in this process), :mod:`~.driver` (a
grid in worker processes under time limits, with skips and a checkpoint), :mod:`~.numerics`
(Richardson extrapolation, Pareto front), :mod:`~.evaluate` (references, errors, fronts,
presets), :mod:`~.records` (the typed results and their JSON form) and :mod:`~.report` (Markdown
tables and the plot).

Examples
--------
>>> from analysis.studies import tradeoff
>>> payload = tradeoff.tradeoff("quick", jobs=2)                    # doctest: +SKIP
>>> text = tradeoff.to_markdown(payload)                            # doctest: +SKIP
>>> again = tradeoff.Payload.from_dict(payload.to_dict())           # doctest: +SKIP
"""

from .. import WORKLOADS
from .driver import from_rows, run_settings, tradeoff
from .evaluate import PRESET_FRONTS, PRESET_TARGETS, Assessment, analyse, presets
from .grid import GRIDS, QUANTITIES, REFERENCE_METHOD, Quantity, Setting, settings_of
from .measure import measure
from .numerics import Extrapolation, pareto_front, richardson
from .records import (
    ErrorParts,
    FrontPoint,
    Measurement,
    Payload,
    PresetChoice,
    PresetPick,
    Reference,
)
from .report import plot, to_markdown

__all__ = ["GRIDS", "PRESET_FRONTS", "PRESET_TARGETS", "QUANTITIES", "REFERENCE_METHOD",
           "WORKLOADS", "Assessment", "ErrorParts", "Extrapolation", "FrontPoint",
           "Measurement", "Payload", "PresetChoice", "PresetPick", "Quantity", "Reference",
           "Setting", "analyse", "from_rows", "measure", "pareto_front", "plot", "presets",
           "richardson", "run_settings", "settings_of", "to_markdown", "tradeoff"]
