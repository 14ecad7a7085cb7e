"""Saved runs trust nothing in the file: SpheroidRun.load refuses, with one ParameterError naming
`path`, anything but a regular file holding a well-formed run (keys, types, shapes, lengths,
finite and physical values, sizes against the file's size); a fuzz property over crafted files."""

from __future__ import annotations

import io
import json
import os
import resource
import zipfile

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spheroid.results.run import SpheroidRun
from spheroid.solver import simulate
from symbolic.errors import ParameterError
from deadline import with_deadline


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A small valid run, its file, its arrays and its metadata."""
    run = simulate(n=8, t_end=0.5)
    path = tmp_path_factory.mktemp("run") / "run.npz"
    run.save(path)
    with np.load(path) as archive:
        arrays = {k: np.array(archive[k]) for k in ("t", "y", "z")}
        meta = json.loads(str(archive["metadata"]))
    return run, path, arrays, meta


def _write(path, arrays, meta, *, compress=False, extra=None):
    members = {**arrays, "metadata": np.array(json.dumps(meta) if not isinstance(meta, str)
                                              else meta)}
    members.update(extra or {})
    (np.savez_compressed if compress else np.savez)(path, **members)
    return path


def _refused(path):
    with pytest.raises(ParameterError, match="`path`: cannot load a run") as info:
        SpheroidRun.load(path)
    return str(info.value)




def test_a_valid_run_round_trips(saved):
    run, path, _, _ = saved
    loaded = SpheroidRun.load(path)
    np.testing.assert_array_equal(loaded.y, run.y)
    assert loaded.params == run.params and loaded.volume0 == run.volume0


def test_a_fifo_is_refused_at_once(tmp_path):
    fifo = tmp_path / "run.npz"
    os.mkfifo(fifo)
    try:
        with pytest.raises(ParameterError, match="not a regular file"):
            with_deadline(lambda: SpheroidRun.load(fifo))
    finally:  # unblock a reader stuck in open() (the defect), so that its thread can end
        try:
            os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:  # no reader waiting: nothing to unblock
            pass


def test_a_link_to_a_device_and_a_folder_are_refused(tmp_path):
    link = tmp_path / "zero.npz"
    link.symlink_to("/dev/zero")
    assert "not a regular file" in with_deadline(lambda: _refused(link))
    folder = tmp_path / "dir.npz"
    folder.mkdir()
    _refused(folder)


@pytest.mark.parametrize("change, expected", [
    (lambda a, m: a.update(y=a["y"][:, :-2], z=a["z"][:, :-2]), "columns"),  # vs `n`
    (lambda a, m: a.update(z=a["z"][:, :-2]), "shapes"),
    (lambda a, m: a.update(t=a["t"][:-1]), "rows"),                 # t and y of other lengths
    (lambda a, m: a.update(y=a["y"] + 0j), "complex"),
    (lambda a, m: a.update(y=a["y"].astype(str)), "type"),
    (lambda a, m: a.update(t=a["t"].astype(np.float32)), "float32"),
    (lambda a, m: a.update(t=a["t"][:0], y=a["y"][:0], z=a["z"][:0]), "no recorded state"),
    (lambda a, m: a.update(t=a["t"][::-1].copy()), "decrease"),
    (lambda a, m: a["y"].__setitem__((0, 0), np.nan), "NaN"),
    (lambda a, m: m.update(volume0=-1.0), "`volume0`"),
    (lambda a, m: m.update(volume0=0), "`volume0`"),
    (lambda a, m: m.pop("params"), "`params`"),
    (lambda a, m: m.update(params=[1, 2]), "`params`"),
    (lambda a, m: m.update(n="8"), "`n`"),
    (lambda a, m: m.update(n=9), "columns"),
    (lambda a, m: m.update(method="Euler"), "`method`"),
    (lambda a, m: m.update(outcome="maybe"), "`outcome`"),
    (lambda a, m: m.update(status=7), "`status`"),
    (lambda a, m: m.update(t_stop=-1.0), "`t_stop`"),
    (lambda a, m: m.update(resorbed_at=[0.0]), "`resorbed_at`"),
    (lambda a, m: m.update(stats={"steps": -1}), "`stats`"),
    (lambda a, m: m["params"].update(mu=1e300), "`mu`"),
    (lambda a, m: m["params"].update(colour="red"), "colour"),
    (lambda a, m: m.update(rtol=True), "`rtol`"),
])
def test_each_malformed_field_is_refused_naming_it(saved, tmp_path, change, expected):
    _, _, arrays, meta = saved
    arrays = {k: v.copy() for k, v in arrays.items()}
    meta = json.loads(json.dumps(meta))
    change(arrays, meta)
    assert expected in _refused(_write(tmp_path / "bad.npz", arrays, meta))


def test_deep_json_metadata_is_refused(saved, tmp_path):
    _, _, arrays, _ = saved
    _refused(_write(tmp_path / "deep.npz", arrays, "[" * 100_000 + "]" * 100_000))
    _refused(_write(tmp_path / "list.npz", arrays, "[]"))


def test_members_are_exactly_those_of_the_format(saved, tmp_path):
    _, _, arrays, meta = saved
    assert "members" in _refused(_write(tmp_path / "extra.npz", arrays, meta,
                                        extra={"w": np.zeros(3)}))
    assert "members" in _refused(_write(tmp_path / "missing.npz",
                                        {k: arrays[k] for k in ("t", "y")}, meta))


def _npy_declaring(shape) -> bytes:
    """A .npy member whose header declares ``shape`` but whose data is 16 bytes."""
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buffer, {"descr": "<f8", "fortran_order": False, "shape": shape})
    return buffer.getvalue() + b"\0" * 16


def test_a_small_file_cannot_make_the_reader_allocate(saved, tmp_path):
    """A header declaring 4 GB of data in a file of kilobytes, and a deflated member of 64 MB
    of zeros in a file of 64 KB, are refused before any array is read."""
    _, path, _, _ = saved
    liar = tmp_path / "liar.npz"
    with zipfile.ZipFile(path) as source, zipfile.ZipFile(liar, "w") as out:
        for info in source.infolist():
            data = source.read(info)
            out.writestr(info.filename, _npy_declaring((500_000_000,)) if info.filename ==
                         "t.npy" else data)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    assert "declares" in _refused(liar)
    meta = saved[3]
    rows = 1 << 20
    bomb = _write(tmp_path / "bomb.npz", {"t": np.zeros(rows), "y": np.zeros((rows, 16)),
                                         "z": np.zeros((rows, 16))}, meta, compress=True)
    assert os.path.getsize(bomb) < 2e6
    assert "times the file's" in _refused(bomb)
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert grown_mb < 400, f"peak memory grew by {grown_mb:.0f} MB"


# --------------------------------------------------------------------------- fuzz property
_json = st.recursive(st.none() | st.booleans() | st.integers(-10**20, 10**20)
                     | st.floats(allow_nan=False) | st.text(max_size=8),
                     lambda inner: st.lists(inner, max_size=4)
                     | st.dictionaries(st.text(max_size=6), inner, max_size=4), max_leaves=12)
_FIELDS = ["params", "n", "method", "rtol", "atol", "outcome_options", "volume0", "outcome",
           "reason", "stats", "status", "t_stop", "observe_at", "resorbed_at", "format",
           "version"]
_arrays = st.sampled_from([
    None, np.zeros(0), np.zeros((3, 16)), np.ones(5, dtype=np.int64), np.ones((2, 16), complex),
    np.array(["a", "b"]), np.full((2, 16), np.inf), np.zeros((2, 2, 2)), np.array(1.0),
    np.zeros((2, 15))])


@st.composite
def _crafted(draw):
    """An edit of a valid run: metadata fields replaced by any JSON or removed, arrays swapped,
    the file's bytes cut or one byte changed."""
    fields = draw(st.dictionaries(st.sampled_from(_FIELDS), st.none() | _json, max_size=3))
    arrays = draw(st.dictionaries(st.sampled_from(["t", "y", "z"]), _arrays, max_size=2))
    cut = draw(st.none() | st.floats(0.0, 1.0))
    flip = draw(st.none() | st.tuples(st.floats(0.0, 1.0), st.integers(1, 255)))
    return fields, arrays, cut, flip


@settings(max_examples=80)
@given(_crafted())
def test_fuzz_a_crafted_run_file_loads_valid_or_is_refused(saved, tmp_path_factory, edit):
    _, _, arrays, meta = saved
    fields, swapped, cut, flip = edit
    meta = json.loads(json.dumps(meta))
    for name, value in fields.items():
        if value is None:
            meta.pop(name, None)
        else:
            meta[name] = value
    arrays = dict(arrays)
    for name, value in swapped.items():
        if value is None:
            arrays.pop(name)
        else:
            arrays[name] = value
    path = tmp_path_factory.mktemp("fuzz") / "run.npz"
    np.savez(path, **arrays, metadata=np.array(json.dumps(meta)))
    data = bytearray(path.read_bytes())
    if cut is not None:
        data = data[:int(cut * len(data))]
    if flip is not None and data:
        data[min(int(flip[0] * len(data)), len(data) - 1)] ^= flip[1]
    path.write_bytes(bytes(data))
    try:
        run = SpheroidRun.load(path)
    except ParameterError as exc:
        assert str(exc).startswith("`path`: cannot load a run from") and "\n" not in str(exc)
        return
    # whatever loads is a usable run
    assert run.y.shape == run.z.shape == (len(run.t), 2 * run.n) and len(run.t) >= 1
    assert run.volume0 > 0 and np.all(np.isfinite(run.volume_ratio))
    assert np.all(np.diff(run.t) >= 0)
