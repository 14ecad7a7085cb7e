"""Files another process or user may plant where the toolkit reads: result-cache entries that
are FIFOs, links to /dev/zero, folders, truncated or oversized files are never read (no hang,
no unbounded memory), rejected as misses and replaced by the next write."""

from __future__ import annotations

import os

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.runtime import cache as cache_module
from analysis.runtime.cache import ResultCache
from deadline import with_deadline

MAX_ENTRY_BYTES = getattr(cache_module, "MAX_ENTRY_BYTES", 64 << 20)

#: kinds of plant
PLANTS = ("fifo", "dev_zero", "folder", "link_to_folder", "truncated", "garbage", "empty",
          "oversized", "dangling")




def plant(path, kind: str, valid: bytes = b"") -> None:
    """Put a ``kind`` of non-entry at ``path`` (its folder exists)."""
    if os.path.lexists(path):
        if os.path.isdir(path) and not os.path.islink(path):
            os.rmdir(path)
        else:
            os.remove(path)
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "dev_zero":
        os.symlink("/dev/zero", path)
    elif kind == "folder":
        os.mkdir(path)
    elif kind == "link_to_folder":
        os.symlink(os.path.dirname(path), path)
    elif kind == "truncated":
        with open(path, "wb") as handle:
            handle.write(valid[: len(valid) // 2])
    elif kind == "garbage":
        with open(path, "wb") as handle:
            handle.write(os.urandom(64))
    elif kind == "empty":
        open(path, "wb").close()
    elif kind == "oversized":  # sparse: no disk used
        with open(path, "wb") as handle:
            handle.truncate(MAX_ENTRY_BYTES + 1)
    elif kind == "dangling":
        os.symlink(os.path.join(os.path.dirname(path), "nowhere"), path)
    else:
        raise ValueError(kind)


def _unblock(path) -> None:
    if os.path.exists(path) and not os.path.isfile(path) and not os.path.isdir(path):
        try:
            os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass


@pytest.mark.parametrize("kind", ["fifo", "dev_zero"])
def test_a_fifo_or_dev_zero_entry_neither_hangs_nor_exhausts_memory(tmp_path, kind):
    cache = ResultCache(tmp_path)
    cache.put("outcome", {"x": 1}, {"y": 2})
    path = cache.path("outcome", {"x": 1})
    plant(path, kind)
    try:
        assert with_deadline(lambda: cache.get("outcome", {"x": 1})) is None
    finally:
        _unblock(path)
    assert cache.rejected == 1
    cache.put("outcome", {"x": 1}, {"y": 3})
    assert cache.get("outcome", {"x": 1}) == {"y": 3}


@settings(max_examples=40)
@given(st.lists(st.tuples(st.integers(0, 3), st.sampled_from(PLANTS)), min_size=1, max_size=4))
def test_fuzz_planted_cache_entries_are_misses_then_rewritten(tmp_path_factory, plants):
    cache = ResultCache(tmp_path_factory.mktemp("cache"))
    keys = [{"x": i} for i in range(4)]
    for key in keys:
        cache.put("outcome", key, {"y": key["x"]})
    valid = cache.path("outcome", keys[0]).read_bytes()
    planted = {}
    for index, kind in plants:
        planted[index] = kind
        plant(cache.path("outcome", keys[index]), kind, valid)
    try:
        for i, key in enumerate(keys):
            got = with_deadline(lambda key=key: cache.get("outcome", key))
            assert got == (None if i in planted else {"y": i})
    finally:
        for i in planted:
            _unblock(cache.path("outcome", keys[i]))
    for i in planted:  # a put replaces whatever was planted (an empty folder included)
        cache.put("outcome", keys[i], {"y": -i})
        assert with_deadline(lambda i=i: cache.get("outcome", keys[i])) == {"y": -i}
