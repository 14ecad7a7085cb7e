"""The file format of a saved :class:`spheroid.results.run.SpheroidRun`: a NumPy ``.npz`` archive.

The format is open and self-describing: any NumPy (``numpy.load``) reads it, no pickle involved
(``allow_pickle=False`` on both sides). The archive holds

==================  ==================  ====================================================
name                shape, type         meaning
==================  ==================  ====================================================
``t``               ``(m,)`` float      recorded times
``y``               ``(m, 2n)`` float   growth state: ``log gamma_R`` then ``log gamma_theta``
                                        of the ``n`` cells
``z``               ``(m, 2n)`` float   elastic state of the run (as :mod:`spheroid.model.elastic`)
``metadata``        0-d str             JSON: ``format`` (``"sizecontrol-run"``),
                                        ``version`` (1), ``params``, ``n``, ``method``,
                                        ``rtol``, ``atol``, ``outcome_options``, ``volume0``,
                                        ``outcome``, ``reason``, ``stats``, ``status``
                                        (:class:`~spheroid.results.run.RunStatus` as an
                                        integer), ``t_stop`` (the last two may be absent
                                        and are then derived)
==================  ==================  ====================================================

A loaded run equals the saved one: arrays bit for bit, every other field as written (floats go
through JSON's shortest round-tripping representation, which is exact).
"""

from __future__ import annotations

import json
import os

import numpy as np

from symbolic.errors import ParameterError

__all__ = ["FORMAT", "VERSION", "write_archive", "read_archive"]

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


def write_archive(path, arrays: dict, metadata: dict) -> str:
    """Write the arrays ``t``, ``y``, ``z`` and the JSON ``metadata`` (with ``format`` and
    ``version`` added) to ``path`` (``.npz``); returns the path."""
    path = _path(path, writing=True)
    metadata = {"format": FORMAT, "version": VERSION, **metadata}
    with open(path, "wb") as handle:
        np.savez(handle, **{name: np.asarray(arrays[name]) for name in ("t", "y", "z")},
                 metadata=np.array(json.dumps(metadata, allow_nan=False)))
    return path


def read_archive(path) -> tuple[dict, dict]:
    """The arrays and the metadata of an archive written by :func:`write_archive`.

    Raises
    ------
    ParameterError
        naming ``path`` if the file cannot be read or is not an archive of this format.
    """
    path = _path(path, writing=False)
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: np.array(archive[name]) for name in ("t", "y", "z")}
            metadata = json.loads(str(archive["metadata"]))
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ParameterError(f"`path`: cannot load a run from {path} ({exc})") from None
    if metadata.get("format") != FORMAT or metadata.get("version") != VERSION:
        raise ParameterError(f"`path`: cannot load a run from {path} (not a {FORMAT} archive of "
                             f"version {VERSION})")
    return arrays, metadata
