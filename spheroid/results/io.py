"""The file format of a saved :class:`spheroid.results.run.SpheroidRun`: a NumPy ``.npz`` archive.

The format is open and self-describing: any NumPy (``numpy.load``) reads it, no pickle involved
(``allow_pickle=False`` on both sides). The archive holds exactly four members: ``t`` (recorded
times), ``y`` (growth state ``log gamma_R``, ``log gamma_theta``), ``z`` (elastic state, as
:mod:`spheroid.model.elastic`) and ``metadata`` (JSON, ``format = "sizecontrol-run"``,
``version`` 1). A loaded run equals the saved one.

:func:`read_archive` trusts nothing in the file and refuses anything else with one
:class:`~symbolic.errors.ParameterError` naming ``path``; writing is atomic
(:mod:`symbolic.files`). The table of members, their shapes and metadata fields, and every check
of the reader (:data:`MAX_EXPANSION`): docs/files.md, "The run archive
(`spheroid/results/io.py`)".
"""

from __future__ import annotations

import json
import os

import numpy as np

from symbolic.errors import ParameterError
from symbolic.files import atomic_write, open_regular

__all__ = ["FORMAT", "VERSION", "MAX_EXPANSION", "write_archive", "read_archive"]

FORMAT = "sizecontrol-run"
VERSION = 1
#: the members of an archive may declare at most this many times the file's size (plus 1 MiB):
#: ``np.savez`` stores them uncompressed (ratio 1), ``np.savez_compressed`` compresses a run
#: by less than 2
MAX_EXPANSION = 16
_ARRAYS = ("t", "y", "z")
_MEMBERS = frozenset(f"{name}.npy" for name in _ARRAYS + ("metadata",))


def _path(path, *, writing: bool) -> str:
    if not isinstance(path, (str, os.PathLike)):
        raise ParameterError(f"`path` must be a file name, got {path!r}")
    path = os.fspath(path)
    if not isinstance(path, str) or not path.endswith(".npz"):
        raise ParameterError(f"`path` must end in .npz, got {path!r}")
    if writing:
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise ParameterError(f"`path`: the folder {folder} does not exist")
    return path


def write_archive(path, arrays: dict, metadata: dict) -> str:
    """Write the arrays ``t``, ``y``, ``z`` and the JSON ``metadata`` (with ``format`` and
    ``version`` added) to ``path`` (``.npz``), atomically; returns the path.

    Raises
    ------
    OutputError
        if the file cannot be written (the previous file at ``path`` is then unchanged).
    """
    path = _path(path, writing=True)
    metadata = {"format": FORMAT, "version": VERSION, **metadata}
    text = json.dumps(metadata, allow_nan=False)
    with atomic_write(path) as handle:
        np.savez(handle, **{name: np.asarray(arrays[name]) for name in _ARRAYS},
                 metadata=np.array(text))
    return path


class _Refused(Exception):
    """Why an archive is refused (turned into one ParameterError by read_archive)."""


def _member_header(archive, info):
    """``(shape, dtype)`` from the ``.npy`` header of ``info``, checked against its size."""
    from numpy.lib import format as npy

    with archive.open(info) as member:
        try:
            version = npy.read_magic(member)
            if version == (1, 0):
                shape, _, dtype = npy.read_array_header_1_0(member)
            elif version == (2, 0):
                shape, _, dtype = npy.read_array_header_2_0(member)
            else:
                raise _Refused(f"{info.filename}: .npy version {version} is not read")
        except ValueError as exc:
            raise _Refused(f"{info.filename}: bad .npy header ({exc})") from None
        offset = member.tell()
    if dtype.hasobject:
        raise _Refused(f"{info.filename}: object arrays are not read")
    count = 1
    for extent in shape:
        count *= int(extent)
    if offset + count * dtype.itemsize != info.file_size:
        raise _Refused(f"{info.filename}: its header declares {count * dtype.itemsize} bytes "
                       f"of data, the member holds {info.file_size - offset}")
    return shape, dtype


def _check_headers(archive, size: int) -> None:
    infos = archive.infolist()
    names = sorted(info.filename for info in infos)
    if len(names) != len(set(names)) or set(names) != _MEMBERS:
        raise _Refused(f"members {names}, expected {sorted(_MEMBERS)}")
    declared = sum(info.file_size for info in infos)
    if declared > MAX_EXPANSION * size + (1 << 20):
        raise _Refused(f"its members declare {declared} bytes, over {MAX_EXPANSION} times the "
                       f"file's {size}")
    headers = {info.filename[:-4]: _member_header(archive, info) for info in infos}
    rows = None
    for name in _ARRAYS:
        shape, dtype = headers[name]
        if dtype != np.dtype(float):
            raise _Refused(f"`{name}` has type {dtype}, expected float64")
        if len(shape) != (1 if name == "t" else 2):
            raise _Refused(f"`{name}` has shape {shape}")
        rows = shape[0] if rows is None else rows
        if shape[0] != rows:
            raise _Refused(f"`{name}` has {shape[0]} rows, `t` {rows}")
    if rows == 0:
        raise _Refused("it holds no recorded state")
    if headers["y"][0] != headers["z"][0] or headers["y"][0][1] % 2 or headers["y"][0][1] < 2:
        raise _Refused(f"`y` and `z` have shapes {headers['y'][0]} and {headers['z'][0]}, "
                       "expected (m, 2n) both")
    shape, dtype = headers["metadata"]
    if shape != () or dtype.kind != "U":
        raise _Refused(f"`metadata` is a {dtype} array of shape {shape}, expected a string")


def read_archive(path) -> tuple[dict, dict]:
    """The arrays and the metadata of an archive written by :func:`write_archive`, checked as
    the module docstring says before any array is read.

    Raises
    ------
    ParameterError
        naming ``path`` if the file cannot be read or is not an archive of this format.
    """
    import zipfile

    path = _path(path, writing=False)
    try:
        with open_regular(path) as handle:
            size = os.fstat(handle.fileno()).st_size
            with zipfile.ZipFile(handle) as archive:
                _check_headers(archive, size)
            handle.seek(0)
            with np.load(handle, allow_pickle=False) as loaded:
                arrays = {name: np.array(loaded[name]) for name in _ARRAYS}
                text = str(loaded["metadata"])
        metadata = json.loads(text, parse_constant=_no_constant)
        if not isinstance(metadata, dict):
            raise _Refused("its metadata is not a JSON object")
        for name, values in arrays.items():
            if not np.all(np.isfinite(values)):
                raise _Refused(f"`{name}` holds NaN or infinite values")
        if np.any(np.diff(arrays["t"]) < 0):
            raise _Refused("its times `t` decrease")
    except _Refused as exc:
        raise ParameterError(f"`path`: cannot load a run from {path} ({exc})") from None
    except (OSError, ValueError, KeyError, TypeError, EOFError, RecursionError, MemoryError,
            zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError) as exc:
        why = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        raise ParameterError(f"`path`: cannot load a run from {path} ({why})") from None
    if metadata.get("format") != FORMAT or metadata.get("version") != VERSION:
        raise ParameterError(f"`path`: cannot load a run from {path} (not a {FORMAT} archive of "
                             f"version {VERSION})")
    return arrays, metadata


def _no_constant(name: str):
    raise ValueError(f"non-finite constant {name} in the metadata")


#: metadata field -> the JSON types it may have (None: may be null)
_FIELDS = {"params": (dict,), "n": (int,), "method": (str,), "rtol": (int, float),
           "atol": (int, float), "outcome_options": (dict,), "volume0": (int, float),
           "outcome": (str,), "reason": (str,), "stats": (dict,)}
_OPTIONAL = {"status": (int,), "t_stop": (int, float), "observe_at": (int, float),
             "resorbed_at": (list,)}


def check_metadata(path, arrays: dict, meta: dict) -> None:
    """Check the fields of a run's metadata against each other and the arrays (types, the
    grid size against the columns, finite and physical values: ``volume0 > 0``, a known
    method, outcome and status, ``t_stop`` not before the last time, ``resorbed_at`` one
    non-negative time or null per cell). The fields' own ranges (parameters, tolerances,
    thresholds) are checked by the classes that hold them.

    Raises
    ------
    ParameterError
        naming ``path`` and the field at fault.
    """
    from ..integrate.methods import METHODS
    from ..integrate.outcome import OUTCOMES

    def refuse(why):
        raise ParameterError(f"`path`: cannot load a run from {path} ({why})")

    def number(value):
        return type(value) in (int, float) and np.isfinite(value)

    for name, types in {**_FIELDS, **_OPTIONAL}.items():
        if name not in meta:
            if name in _FIELDS:
                refuse(f"the metadata has no `{name}`")
            continue
        value = meta[name]
        if value is None and name in _OPTIONAL:
            continue
        if type(value) not in types or (float in types and not number(value)):
            refuse(f"the metadata's `{name}` is {type(value).__name__} {str(value)[:40]!r}")
    n = meta["n"]
    if arrays["y"].shape[1] != 2 * n:
        refuse(f"`y` has {arrays['y'].shape[1]} columns, `n` = {n} cells need {2 * n}")
    if not meta["volume0"] > 0:
        refuse(f"`volume0` must be > 0, got {meta['volume0']!r}")
    if meta["method"] not in METHODS:
        refuse(f"unknown `method` {meta['method'][:40]!r}")
    if meta["outcome"] not in OUTCOMES:
        refuse(f"unknown `outcome` {meta['outcome'][:40]!r}")
    if meta.get("status") is not None and meta["status"] not in (-2, -1, 0, 1):
        refuse(f"unknown `status` {meta['status']!r}")
    if meta.get("t_stop") is not None and not meta["t_stop"] >= arrays["t"][-1]:
        refuse(f"`t_stop` = {meta['t_stop']!r} is before the last recorded time")
    if meta.get("observe_at") is not None and not meta["observe_at"] > 0:
        refuse(f"`observe_at` must be > 0, got {meta['observe_at']!r}")
    resorbed = meta.get("resorbed_at")
    if resorbed is not None and (len(resorbed) != n or not all(
            v is None or (number(v) and v >= 0) for v in resorbed)):
        refuse(f"`resorbed_at` must hold one time >= 0 or null for each of the {n} cells")
    if not all(isinstance(k, str) and number(v) and v >= 0 for k, v in meta["stats"].items()
               if k != "fallback_at" or v is not None):
        refuse("`stats` must hold non-negative counts and seconds")
