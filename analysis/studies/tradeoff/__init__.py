"""Accuracy against cost of the spheroid solver: grid size, tolerance and integrator.

Every *setting* (grid cells ``N``, integrator, tolerance) is run on one of the workloads of
:data:`analysis.studies.WORKLOADS` (the Fig. 6 trajectory, the same with a regularised centre, a
boundary point by bisection, the collapse fold by continuation), and its wall time, peak
memory, right-hand-side evaluations and errors against a reference are measured; the Pareto
front of time against error says which settings are worth using, and the presets are read off
it. ``sizecontrol tradeoff`` runs it; ``docs/tradeoff.md`` holds the measured results.

The package, in the order the data flows:

* :mod:`~analysis.studies.tradeoff.grid` -- :class:`Setting`, :class:`Quantity`, the grids
  :data:`GRIDS` and :func:`settings_of`;
* :mod:`~analysis.studies.tradeoff.measure` -- the workloads and :func:`measure` (timing,
  tracemalloc peak, evaluations) of one setting in this process;
* :mod:`~analysis.studies.tradeoff.driver` -- :func:`tradeoff` and :func:`run_settings`: a grid
  in worker processes under time limits
  (:func:`analysis.runtime.parallel.run_with_time_limits`), with skips and a checkpoint;
  :func:`from_rows` for saved rows;
* :mod:`~analysis.studies.tradeoff.numerics` -- :func:`richardson` (extrapolation in ``N`` with
  the observed order) and :func:`pareto_front`;
* :mod:`~analysis.studies.tradeoff.evaluate` -- :func:`analyse`: references, the total, grid and
  integration errors of every setting, the fronts; :func:`presets`;
* :mod:`~analysis.studies.tradeoff.records` -- the typed results (:class:`Measurement`,
  :class:`Reference`, :class:`Payload`, ...) and their JSON form (``to_dict`` / ``from_dict``),
  the only place where plain dicts appear;
* :mod:`~analysis.studies.tradeoff.report` -- :func:`to_markdown` and :func:`plot`.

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
