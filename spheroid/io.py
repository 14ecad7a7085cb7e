"""Saving and loading a :class:`spheroid.result.SpheroidRun` as a NumPy ``.npz`` archive.

The format is open and self-describing: any NumPy (``numpy.load``) reads it, no pickle involved
(``allow_pickle=False`` on both sides). The archive holds

==================  ==================  ====================================================
name                shape, type         meaning
==================  ==================  ====================================================
``t``               ``(m,)`` float      recorded times
``y``               ``(m, 2n)`` float   growth state: ``log gamma_R`` then ``log gamma_theta``
                                        of the ``n`` cells
``z``               ``(m, 2n)`` float   elastic state of the run (as :mod:`spheroid.elastic`)
``metadata``        0-d str             JSON: ``format`` (``"sizecontrol-run"``),
                                        ``version`` (1), ``params``, ``n``, ``method``,
                                        ``rtol``, ``atol``, ``outcome_options``, ``volume0``,
                                        ``outcome``, ``reason``, ``stats``
==================  ==================  ====================================================

A loaded run equals the saved one: arrays bit for bit, every other field as written (floats go
through JSON's shortest round-tripping representation, which is exact).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, fields

import numpy as np

from symbolic.errors import ParameterError

__all__ = ["FORMAT", "VERSION", "save_run", "load_run"]

FORMAT = "sizecontrol-run"
VERSION = 1


def _path(path, *, writing: bool) -> str:
    if not isinstance(path, (str, os.PathLike)):
        raise ParameterError(f"`path` must be a file name, got {path!r}")
    path = os.fspath(path)
    if not path.endswith(".npz"):
        raise ParameterError(f"`path` must end in .npz, got {path!r}")
    if writing:
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise ParameterError(f"`path`: the folder {folder} does not exist")
    return path


def save_run(run, path) -> str:
    """Write ``run`` to ``path`` (``.npz``) in the format of the module docstring; returns it."""
    from .result import SpheroidRun

    if not isinstance(run, SpheroidRun):
        raise ParameterError(f"`run` must be a SpheroidRun, got {type(run).__name__}")
    path = _path(path, writing=True)
    metadata = {"format": FORMAT, "version": VERSION, "params": asdict(run.params),
                "n": run.grid.n, "method": run.method, "rtol": run.rtol, "atol": run.atol,
                "outcome_options": asdict(run.outcome_options), "volume0": run.volume0,
                "outcome": run.outcome, "reason": run.reason, "stats": asdict(run.stats)}
    with open(path, "wb") as handle:
        np.savez(handle, t=np.asarray(run.t), y=np.asarray(run.y), z=np.asarray(run.z),
                 metadata=np.array(json.dumps(metadata, allow_nan=False)))
    return path


def load_run(path):
    """Read a run written by :func:`save_run`.

    Raises
    ------
    ParameterError
        naming ``path`` if the file cannot be read or is not a run of this format.
    """
    from .discretization import Grid, SpheroidParameters
    from .outcome import OutcomeOptions
    from .result import SpheroidRun
    from .solver import SolverStats

    path = _path(path, writing=False)
    try:
        with np.load(path, allow_pickle=False) as archive:
            t, y, z = (np.array(archive[name]) for name in ("t", "y", "z"))
            metadata = json.loads(str(archive["metadata"]))
        if metadata.get("format") != FORMAT or metadata.get("version") != VERSION:
            raise ValueError(f"not a {FORMAT} archive of version {VERSION}")
        stats_fields = {f.name for f in fields(SolverStats)}
        stats = SolverStats(**{k: v for k, v in metadata["stats"].items() if k in stats_fields})
        return SpheroidRun(params=SpheroidParameters(**metadata["params"]),
                           grid=Grid(metadata["n"]), method=metadata["method"],
                           rtol=metadata["rtol"], atol=metadata["atol"],
                           outcome_options=OutcomeOptions(**metadata["outcome_options"]),
                           t=t, y=y, z=z, volume0=metadata["volume0"],
                           outcome=metadata["outcome"], reason=metadata["reason"], stats=stats)
    except ParameterError:
        raise
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ParameterError(f"`path`: cannot load a run from {path} ({exc})") from None
