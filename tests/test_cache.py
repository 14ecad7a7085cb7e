"""The on-disk result cache: keys, hits and misses, rejection of bad entries, atomic writes."""

import hashlib
import json
import multiprocessing
import os
import sys
import warnings
from pathlib import Path

import pytest

import analysis.runtime.cache as cache_module
from analysis.runtime.cache import CacheWarning, ResultCache, canonical_json, default_cache_dir
from symbolic.errors import ParameterError

KEY = {"chi": 5.0, "mu": 1.5, "n": 40, "model": "sphere"}
VALUE = {"outcome": "size_control", "volume_ratio": 2.25, "runs": [1, 2]}


class Counter:
    """A ``compute`` that counts its calls."""

    def __init__(self, value=VALUE):
        self.value = value
        self.calls = 0

    def __call__(self):
        self.calls += 1
        return self.value


@pytest.fixture
def cache(tmp_path):
    return ResultCache(tmp_path / "cache")


def files_under(root):
    return sorted(p for p in root.rglob("*") if p.is_file())


# -- location ---------------------------------------------------------------------------------


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the XDG rules are Linux's")
def test_default_cache_dir_precedence(monkeypatch, tmp_path):
    monkeypatch.setenv("SIZECONTROL_CACHE", str(tmp_path / "explicit"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "explicit"
    monkeypatch.delenv("SIZECONTROL_CACHE")
    assert default_cache_dir() == tmp_path / "xdg" / "sizecontrol"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert default_cache_dir() == tmp_path / "home" / ".cache" / "sizecontrol"
    assert ResultCache().root == tmp_path / "home" / ".cache" / "sizecontrol"


def test_default_cache_dir_is_the_platform_one(monkeypatch):
    """Without ``SIZECONTROL_CACHE``: the per-user cache folder of this platform (macOS's
    ``~/Library/Caches``, Windows' ``%LOCALAPPDATA%``, XDG elsewhere)."""
    import platformdirs

    monkeypatch.delenv("SIZECONTROL_CACHE", raising=False)
    assert default_cache_dir() == Path(platformdirs.user_cache_dir("sizecontrol",
                                                                   appauthor=False))
    assert default_cache_dir().name in ("sizecontrol", "Cache")


def test_entry_layout_and_contents(cache):
    cache.put("outcome", KEY, VALUE)
    canonical = canonical_json({"kind": "outcome", "key": KEY, "version": cache.version})
    digest = hashlib.sha256(canonical.encode()).hexdigest()
    path = cache.root / "outcome" / digest[:2] / f"{digest}.json"
    assert cache.path("outcome", KEY) == path
    assert files_under(cache.root) == [path]
    entry = json.loads(path.read_text())
    assert set(entry) == {"format", "kind", "key", "version", "value", "checksum"}
    assert (entry["format"], entry["kind"], entry["key"], entry["value"]) == (1, "outcome", KEY,
                                                                              VALUE)
    payload = canonical_json({"kind": "outcome", "key": KEY, "version": cache.version,
                              "value": VALUE})
    assert entry["checksum"] == hashlib.sha256(payload.encode()).hexdigest()


def test_canonical_json_is_order_independent_and_exact():
    assert canonical_json({"b": 1, "a": [0.1, None]}) == '{"a":[0.1,null],"b":1}'
    assert canonical_json({"a": 0.1}) != canonical_json({"a": 0.1000000001})
    assert canonical_json({"x": 1 / 3}) == '{"x":' + repr(1 / 3) + "}"


# -- hits and misses --------------------------------------------------------------------------


def test_second_identical_call_does_not_compute(cache):
    compute = Counter()
    first = cache.get_or_compute("outcome", KEY, compute)
    second = cache.get_or_compute("outcome", dict(reversed(list(KEY.items()))), compute)
    assert first == second == VALUE
    assert compute.calls == 1
    assert (cache.hits, cache.misses, cache.rejected) == (1, 1, 0)
    # a new instance on the same directory (another run) reads the same entry
    again = ResultCache(cache.root)
    assert again.get_or_compute("outcome", KEY, compute) == VALUE and compute.calls == 1


@pytest.mark.parametrize("kind, key", [
    ("outcome", {**KEY, "chi": 5.000000001}),
    ("outcome", {**KEY, "n": 40.0}),          # 40 and 40.0 are different keys
    ("outcome", {**KEY, "extra": None}),
    ("outcome", {k: v for k, v in KEY.items() if k != "n"}),
    ("boundary", KEY),
])
def test_changed_key_or_kind_misses(cache, kind, key):
    compute = Counter()
    cache.get_or_compute("outcome", KEY, compute)
    assert cache.get_or_compute(kind, key, Counter({"other": True})) == {"other": True}
    assert cache.get_or_compute("outcome", KEY, compute) == VALUE
    assert compute.calls == 1 and cache.misses == 2 and cache.rejected == 0


def test_float_keys_are_compared_at_full_precision(cache):
    cache.put("outcome", {"mu": 0.1}, {"v": 1})
    assert cache.get("outcome", {"mu": 0.1000000001}) is None
    assert cache.get("outcome", {"mu": 0.1}) == {"v": 1}
    assert cache.path("outcome", {"mu": 0.1}) != cache.path("outcome", {"mu": 0.1000000001})


def test_changed_package_version_misses(cache, monkeypatch):
    compute = Counter()
    cache.get_or_compute("outcome", KEY, compute)
    monkeypatch.setattr(cache_module, "package_version", lambda: "999.0")
    newer = ResultCache(cache.root)
    assert newer.version == "999.0"
    assert newer.get("outcome", KEY) is None
    newer.get_or_compute("outcome", KEY, compute)
    assert compute.calls == 2 and newer.rejected == 0
    assert len(files_under(cache.root)) == 2  # the old version's entry is left alone


def test_returned_value_is_the_stored_form(cache):
    value = {"pair": (1, 2), "nested": {"b": 2, "a": 1}}
    computed = cache.get_or_compute("outcome", KEY, lambda: value)
    assert computed == {"pair": [1, 2], "nested": {"a": 1, "b": 2}}
    assert cache.get_or_compute("outcome", KEY, Counter()) == computed


def test_put_replaces_previous_value(cache):
    cache.put("outcome", KEY, {"v": 1})
    cache.put("outcome", KEY, {"v": 2})
    assert cache.get("outcome", KEY) == {"v": 2}
    assert len(files_under(cache.root)) == 1


# -- bad entries --------------------------------------------------------------------------------


def truncate(path, cache):
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def random_bytes(path, cache):
    path.write_bytes(os.urandom(200))


def empty_file(path, cache):
    path.write_bytes(b"")


def edit_value(path, cache):
    entry = json.loads(path.read_text())
    entry["value"]["volume_ratio"] = 3.0  # the checksum no longer matches
    path.write_text(json.dumps(entry))


def edit_value_to_nan(path, cache):
    path.write_text(path.read_text().replace("2.25", "NaN"))


def edit_version(path, cache):
    entry = json.loads(path.read_text())
    entry["version"] = "0.0.1"
    path.write_text(json.dumps(entry))


def misplace(path, cache):
    # a valid entry of another key, copied under this key's file name
    cache.put("outcome", {**KEY, "chi": 6.0}, {"outcome": "wrong"})
    other = cache.path("outcome", {**KEY, "chi": 6.0})
    path.write_bytes(other.read_bytes())


def not_an_object(path, cache):
    path.write_text("[1, 2, 3]")


def pickle_payload(path, cache):
    import pickle

    path.write_bytes(pickle.dumps({"value": VALUE}))


@pytest.mark.parametrize("damage", [truncate, random_bytes, empty_file, edit_value,
                                    edit_value_to_nan, edit_version, misplace, not_an_object,
                                    pickle_payload])
def test_bad_entry_is_rejected_removed_and_recomputed(cache, damage):
    cache.put("outcome", KEY, VALUE)
    path = cache.path("outcome", KEY)
    damage(path, cache)
    assert cache.get("outcome", KEY) is None
    assert cache.rejected == 1 and cache.misses == 1 and cache.hits == 0
    assert not path.exists()
    fresh = {"outcome": "recomputed"}
    compute = Counter(fresh)
    assert cache.get_or_compute("outcome", KEY, compute) == fresh and compute.calls == 1
    assert cache.rejected == 1  # the bad entry was removed: this lookup was a plain miss
    # the recomputed entry is valid and read back by a new instance
    reader = ResultCache(cache.root)
    assert reader.get("outcome", KEY) == fresh and reader.rejected == 0


def test_bad_entry_is_never_returned_by_get_or_compute(cache):
    cache.put("outcome", KEY, VALUE)
    edit_value(cache.path("outcome", KEY), cache)
    compute = Counter({"outcome": "recomputed"})
    assert cache.get_or_compute("outcome", KEY, compute) == {"outcome": "recomputed"}
    assert compute.calls == 1 and cache.rejected == 1


# -- concurrent writers -------------------------------------------------------------------------


def _hammer(root, writer, rounds, barrier):
    """Write the same entry ``rounds`` times (run in a spawned process)."""
    cache = ResultCache(root)
    barrier.wait()
    for i in range(rounds):
        cache.put("outcome", KEY, {"writer": writer, "round": i, "pad": "x" * 2000})


def test_concurrent_writers_leave_one_valid_entry(cache):
    context = multiprocessing.get_context("spawn")
    barrier = context.Barrier(3)
    rounds = 300
    writers = [context.Process(target=_hammer, args=(str(cache.root), w, rounds, barrier))
               for w in (0, 1)]
    for process in writers:
        process.start()
    barrier.wait()
    # read while they write: a reader sees the previous or the next entry, never a partial one
    reader = ResultCache(cache.root)
    while any(process.is_alive() for process in writers):
        reader.get("outcome", KEY)
    for process in writers:
        process.join(timeout=60)
        assert process.exitcode == 0
    assert reader.rejected == 0
    assert files_under(cache.root) == [cache.path("outcome", KEY)]
    value = ResultCache(cache.root).get("outcome", KEY)
    assert value is not None and value["writer"] in (0, 1) and value["round"] == rounds - 1


# -- invalid arguments --------------------------------------------------------------------------


@pytest.mark.parametrize("value", [{"x": float("nan")}, {"x": [1.0, float("inf")]},
                                   {"x": {"y": -float("inf")}}])
def test_non_finite_values_are_rejected(cache, value):
    with pytest.raises(ParameterError, match=r"`value` of a 'outcome' result must be finite"):
        cache.put("outcome", KEY, value)
    with pytest.raises(ParameterError, match="'outcome'"):
        cache.get_or_compute("outcome", KEY, lambda: value)
    with pytest.raises(ParameterError, match="'outcome'"):
        ResultCache(cache.root, enabled=False).put("outcome", KEY, value)
    assert not cache.root.exists()


@pytest.mark.parametrize("key, value, name", [
    ({"x": float("nan")}, VALUE, "key"),
    ([1, 2], VALUE, "key"),
    (KEY, [1, 2], "value"),
    (KEY, {"x": {1, 2}}, "value"),
    (KEY, {"x": object()}, "value"),
])
def test_non_json_keys_and_values_are_rejected(cache, key, value, name):
    with pytest.raises(ParameterError, match=f"`{name}` of a 'outcome' result"):
        cache.put("outcome", key, value)


@pytest.mark.parametrize("kind", ["", "../escape", "a/b", ".hidden", "-x", 3, None])
def test_bad_kind_is_rejected(cache, kind):
    with pytest.raises(ParameterError, match="`kind`"):
        cache.get(kind, KEY)
    with pytest.raises(ParameterError, match="`kind`"):
        cache.put(kind, KEY, VALUE)


# -- disabled and unwritable caches ---------------------------------------------------------------


def test_disabled_cache_never_touches_disk(tmp_path):
    cache = ResultCache(tmp_path / "cache", enabled=False)
    compute = Counter()
    assert cache.get_or_compute("outcome", KEY, compute) == VALUE
    assert cache.get_or_compute("outcome", KEY, compute) == VALUE
    cache.put("outcome", KEY, VALUE)
    assert cache.get("outcome", KEY) is None
    assert compute.calls == 2 and cache.hits == 0
    assert list(tmp_path.iterdir()) == []
    # nor does it read an entry that exists
    ResultCache(tmp_path / "cache").put("outcome", KEY, VALUE)
    assert cache.get("outcome", KEY) is None


def test_unwritable_cache_warns_once_and_computes(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    cache = ResultCache(blocker / "cache")  # cannot be created, whoever runs the tests
    compute = Counter()
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        first = cache.get_or_compute("outcome", KEY, compute)
        second = cache.get_or_compute("outcome", KEY, compute)
        cache.put("outcome", {"other": 1}, VALUE)
    assert first == second == VALUE
    assert len(record) == 1 and record[0].category is CacheWarning
    assert "continuing without caching" in str(record[0].message)
    assert record[0].filename == __file__  # points at the caller, not at the cache
    assert compute.calls == 2 and cache.rejected == 0


def test_failed_write_leaves_no_temporary_file(cache, monkeypatch):
    def refuse(src, dst):
        raise PermissionError("refused")

    monkeypatch.setattr(cache_module.os, "replace", refuse)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CacheWarning)
        cache.put("outcome", KEY, VALUE)
    assert files_under(cache.root) == []


# -- housekeeping -------------------------------------------------------------------------------


def test_clear_removes_entries_only(cache):
    cache.put("outcome", KEY, VALUE)
    cache.put("outcome", {"other": 1}, VALUE)
    cache.put("boundary", KEY, VALUE)
    stray = cache.path("outcome", KEY).parent / ".tmp-leftover.part"
    stray.write_text("partial")
    unrelated = cache.root / "README.txt"
    unrelated.write_text("keep me")
    assert cache.clear("outcome") == 2
    assert cache.get("outcome", KEY) is None and cache.get("boundary", KEY) == VALUE
    assert not (cache.root / "outcome").exists()
    assert cache.clear() == 1
    assert files_under(cache.root) == [unrelated]
    assert ResultCache(cache.root / "missing").clear() == 0


def test_repr_shows_root_and_counters(cache):
    cache.get("outcome", KEY)
    text = repr(cache)
    assert text.startswith("ResultCache(") and str(cache.root) in text
    assert "misses=1" in text and "hits=0" in text and "rejected=0" in text
