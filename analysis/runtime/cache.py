"""An on-disk cache of computed results, keyed by plain JSON.

A result is stored under a *kind* (a short name such as ``"outcome"``) and a *key* (a dict of the
parameters that determine it). Both, with the package version, are written as canonical JSON

.. code-block:: text

    {"key": {...}, "kind": "...", "version": "0.1.0"}    (sorted keys, no spaces, no NaN)

whose sha256 digest names the entry ``root/<kind>/<first two hex digits>/<digest>.json``. Floats
are written with ``repr`` precision, so ``0.1`` and ``0.1000000001`` are different keys, and so
are ``1`` and ``1.0``. A new package version never reads an older version's entries.

An entry is plain JSON, never a pickle: opening one cannot run code. It carries its kind, key,
version and a sha256 checksum of them and of the value; a truncated, corrupted, hand-edited or
misplaced entry fails these checks, is counted in :attr:`ResultCache.rejected`, removed, and
treated as a miss; so is anything but a regular file of at most :data:`MAX_ENTRY_BYTES` (a FIFO
or a link to a device planted under an entry's name is never read). Entries are written
atomically (:func:`symbolic.files.atomic_write`: a temporary file in the same directory,
flushed and fsynced, then :func:`os.replace`), so concurrent writers of the same entry leave one
complete entry. A cache directory that cannot be written warns once and the computation goes on
without caching.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
import warnings
from collections.abc import Callable
from pathlib import Path

# the one version lookup of the package (every output's provenance uses it too)
from spheroid.results.provenance import package_version
from symbolic.errors import ParameterError, short_repr
from symbolic.files import TEMP_PREFIX, NotRegularFileError, open_regular, write_bytes

__all__ = ["CacheWarning", "ResultCache", "canonical_json", "default_cache_dir",
           "package_version"]

#: version of the entry layout; bump it when the layout changes
FORMAT = 1
_ENTRY_FIELDS = frozenset({"format", "kind", "key", "version", "value", "checksum"})
_KIND_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")
_ENTRY_NAME = re.compile(r"[0-9a-f]{64}\.json")
_TEMP_PREFIX = TEMP_PREFIX
#: largest entry read (an entry holds one result's numbers: kilobytes)
MAX_ENTRY_BYTES = 64 << 20


class CacheWarning(UserWarning):
    """The cache cannot be read or written; the computation goes on without it."""


def default_cache_dir() -> Path:
    """``$SIZECONTROL_CACHE`` if set, else the platform's per-user cache folder
    (:func:`platformdirs.user_cache_dir`): ``$XDG_CACHE_HOME/sizecontrol`` or
    ``~/.cache/sizecontrol`` on Linux and the BSDs, ``~/Library/Caches/sizecontrol`` on macOS,
    ``%LOCALAPPDATA%\\sizecontrol\\Cache`` on Windows. Empty variables count as unset."""
    explicit = os.environ.get("SIZECONTROL_CACHE")
    if explicit:
        return Path(explicit).expanduser()
    import platformdirs

    return Path(platformdirs.user_cache_dir("sizecontrol", appauthor=False))


def canonical_json(obj) -> str:
    """``obj`` as canonical JSON: sorted keys, no whitespace, ASCII only, floats as ``repr``.

    Raises
    ------
    TypeError
        if ``obj`` holds something JSON cannot represent (a set, a numpy array, ...).
    ValueError
        if ``obj`` holds NaN or an infinity, or dict keys that cannot be sorted together.
    """
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=False)


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode("ascii")).hexdigest()


def _reject_constant(name: str):
    # json.loads accepts NaN, Infinity and -Infinity unless told otherwise
    raise ValueError(f"non-finite constant {name} in a cache entry")


def _check_kind(kind) -> str:
    if not isinstance(kind, str) or not _KIND_PATTERN.fullmatch(kind):
        raise ParameterError(
            "`kind` must be a non-empty string of letters, digits, '_', '.' and '-' "
            f"(not starting with '.' or '-'), got {short_repr(kind)}")
    return kind


def _encode(kind: str, name: str, obj) -> str:
    """Canonical JSON of the dict ``obj`` (the argument ``name`` of a ``kind`` request)."""
    if not isinstance(obj, dict):
        raise ParameterError(f"`{name}` of a {kind!r} result must be a dict, "
                             f"got {type(obj).__name__}")
    try:
        return canonical_json(obj)
    except ValueError as exc:  # NaN or an infinity (json's message says which)
        raise ParameterError(f"`{name}` of a {kind!r} result must be finite JSON: {exc}") from None
    except TypeError as exc:  # a set, an array, a non-string dict key that cannot be sorted, ...
        raise ParameterError(f"`{name}` of a {kind!r} result must be plain JSON: {exc}") from None


class ResultCache:
    """Computed results on disk, one JSON file per ``(kind, key)``.

    Parameters
    ----------
    root : directory of the cache; ``None`` means :func:`default_cache_dir`. It is created on the
        first write.
    enabled : if False nothing is read or written: :meth:`get` always misses, :meth:`put` only
        validates its arguments, :meth:`get_or_compute` always computes.

    Attributes
    ----------
    root : Path
    enabled : bool
    version : str
        the package version written into every key (read once, at construction).
    hits, misses : int
        lookups that found a valid entry, and those that did not (including rejected ones).
    rejected : int
        entries found but invalid (truncated, corrupted, edited, misplaced); each is removed and
        also counted as a miss.

    Notes
    -----
    Counters are per instance and per process; a cache handed to worker processes counts there.
    Keys and values must be dicts of plain JSON (str, int, float, bool, None, lists, dicts with
    string keys). Tuples are stored as lists, so a value comes back with lists; to make a result
    the same whether it was computed or read, :meth:`get_or_compute` returns the stored form.

    Examples
    --------
    >>> import tempfile
    >>> cache = ResultCache(tempfile.mkdtemp())
    >>> cache.get_or_compute("square", {"x": 3}, lambda: {"y": 9})
    {'y': 9}
    >>> cache.get("square", {"x": 3}), cache.hits, cache.misses
    ({'y': 9}, 1, 1)
    """

    def __init__(self, root: str | os.PathLike | None = None, *, enabled: bool = True):
        if root is not None and not isinstance(root, (str, os.PathLike)):
            raise ParameterError(f"`root` must be a path (str or os.PathLike) or None, got "
                                 f"{short_repr(root)}")
        try:
            self.root = Path(default_cache_dir() if root is None else root).expanduser()
        except (TypeError, ValueError) as exc:  # a PathLike of bytes, a NUL character
            raise ParameterError(f"`root` must be a path, got {short_repr(root)}: {exc}") from None
        if not isinstance(enabled, bool):
            raise ParameterError(f"`enabled` must be True or False, got {short_repr(enabled)}")
        self.enabled = bool(enabled)
        self.version = package_version()
        self.hits = 0
        self.misses = 0
        self.rejected = 0
        self._writable = True  # becomes False after the first failed write
        self._warned = False

    def __repr__(self) -> str:
        return (f"ResultCache(root={str(self.root)!r}, enabled={self.enabled}, "
                f"hits={self.hits}, misses={self.misses}, rejected={self.rejected})")

    # -- keys and paths ---------------------------------------------------------------------------

    def _digest(self, kind: str, key: dict) -> str:
        # ``key`` has passed _encode, so this cannot fail
        return _sha256(canonical_json({"kind": kind, "key": key, "version": self.version}))

    def path(self, kind: str, key: dict) -> Path:
        """Where the entry of ``(kind, key)`` lives (whether or not it exists)."""
        kind = _check_kind(kind)
        _encode(kind, "key", key)
        digest = self._digest(kind, key)
        return self.root / kind / digest[:2] / f"{digest}.json"

    # -- reading ----------------------------------------------------------------------------------

    def get(self, kind: str, key: dict) -> dict | None:
        """The stored value of ``(kind, key)``, or None if there is no valid entry."""
        kind = _check_kind(kind)
        key_text = _encode(kind, "key", key)
        if not self.enabled:
            self.misses += 1
            return None
        value = self._read(kind, key, key_text)
        if value is None:
            self.misses += 1
        else:
            self.hits += 1
        return value

    def _read(self, kind: str, key: dict, key_text: str) -> dict | None:
        digest = self._digest(kind, key)
        path = self.root / kind / digest[:2] / f"{digest}.json"
        try:
            # a regular file of bounded size only: a FIFO planted here would block the read,
            # a link to /dev/zero would never end
            with open_regular(path, max_bytes=MAX_ENTRY_BYTES) as handle:
                identity = os.fstat(handle.fileno())
                raw = handle.read(MAX_ENTRY_BYTES + 1)
        except (FileNotFoundError, NotADirectoryError):
            return None
        except NotRegularFileError:
            self.rejected += 1
            self._remove(path, None)
            return None
        except OSError as exc:  # unreadable file or directory: not evidence of a bad entry
            self._warn(f"cannot read cache entry {path}: {exc}")
            return None
        value = self._validate(raw, kind, key_text)
        if value is None:
            self.rejected += 1
            self._remove(path, identity)
        return value

    def _validate(self, raw: bytes, kind: str, key_text: str) -> dict | None:
        """The value of an entry's bytes, or None unless every check passes."""
        try:
            entry = json.loads(raw.decode("ascii"), parse_constant=_reject_constant)
        except (UnicodeDecodeError, ValueError, RecursionError):
            return None
        if not isinstance(entry, dict) or set(entry) != _ENTRY_FIELDS:
            return None
        if entry["format"] != FORMAT or type(entry["format"]) is not int:
            return None
        if entry["kind"] != kind or entry["version"] != self.version:
            return None
        if not isinstance(entry["value"], dict) or not isinstance(entry["checksum"], str):
            return None
        try:
            if canonical_json(entry["key"]) != key_text:
                return None
            payload = canonical_json({"kind": kind, "key": entry["key"],
                                      "version": self.version, "value": entry["value"]})
        except (TypeError, ValueError):
            return None
        if _sha256(payload) != entry["checksum"]:
            return None
        return entry["value"]

    def _remove(self, path: Path, identity: os.stat_result) -> None:
        # best effort; skip it if another process has meanwhile replaced the bad entry (a
        # planted non-file, identity None, is removed as the link or node it is; a folder only
        # if empty)
        try:
            now = os.lstat(path) if identity is None else os.stat(path)
            if identity is None:
                (os.rmdir if stat.S_ISDIR(now.st_mode) else os.remove)(path)
            elif (now.st_ino, now.st_dev) == (identity.st_ino, identity.st_dev):
                os.remove(path)
        except OSError:
            pass

    # -- writing ----------------------------------------------------------------------------------

    def put(self, kind: str, key: dict, value: dict) -> None:
        """Store ``value`` as the result of ``(kind, key)``, replacing any previous entry.

        Raises
        ------
        ParameterError
            if ``kind`` is not a valid name, or ``key`` or ``value`` is not a dict of finite
            plain JSON (checked even when the cache is disabled).
        """
        kind = _check_kind(kind)
        _encode(kind, "key", key)
        _encode(kind, "value", value)
        self._store(kind, key, value)

    def _store(self, kind: str, key: dict, value: dict) -> None:
        # ``key`` and ``value`` have passed _encode
        if not self.enabled or not self._writable:
            return
        checksum = _sha256(canonical_json(
            {"kind": kind, "key": key, "version": self.version, "value": value}))
        entry = canonical_json({"format": FORMAT, "kind": kind, "key": key,
                                "version": self.version, "value": value, "checksum": checksum})
        digest = self._digest(kind, key)
        directory = self.root / kind / digest[:2]
        try:
            directory.mkdir(parents=True, exist_ok=True)
            write_bytes(directory / f"{digest}.json", entry.encode("ascii"))
        except OSError as exc:  # OutputError included
            self._writable = False
            self._warn(f"cannot write to the result cache {self.root} ({exc}); "
                       "continuing without caching")

    def get_or_compute(self, kind: str, key: dict, compute: Callable[[], dict]) -> dict:
        """The stored value of ``(kind, key)``, or ``compute()`` stored and returned.

        The returned dict is the value as stored (read back from its JSON), so it is the same
        whether it was computed now or read from disk.

        Raises
        ------
        ParameterError
            as :meth:`put`, if ``compute()`` does not return a dict of finite plain JSON.
        """
        kind = _check_kind(kind)
        key_text = _encode(kind, "key", key)
        if self.enabled:
            value = self._read(kind, key, key_text)
            if value is not None:
                self.hits += 1
                return value
        self.misses += 1
        value = compute()
        value_text = _encode(kind, "value", value)
        self._store(kind, key, value)
        return json.loads(value_text)

    # -- housekeeping -----------------------------------------------------------------------------

    def clear(self, kind: str | None = None) -> int:
        """Remove the entries of ``kind`` (every kind if None); return how many were removed.

        Only files the cache writes (entries and leftover temporary files) are removed, and then
        the directories they leave empty; anything else under ``root`` is left alone.
        """
        if kind is not None:
            kinds = [self.root / _check_kind(kind)]
        else:
            try:
                kinds = [p for p in self.root.iterdir()
                         if p.is_dir() and _KIND_PATTERN.fullmatch(p.name)]
            except OSError:
                return 0
        removed = 0
        for kind_dir in kinds:
            for bucket in _subdirs(kind_dir):
                for path in _subdirs(bucket, files=True):
                    is_entry = _ENTRY_NAME.fullmatch(path.name) is not None
                    if is_entry or path.name.startswith(_TEMP_PREFIX):
                        try:
                            path.unlink()
                            removed += is_entry
                        except OSError:
                            pass
                _rmdir_if_empty(bucket)
            _rmdir_if_empty(kind_dir)
        return removed

    def _warn(self, message: str) -> None:
        # once per process and cache directory: a sweep opens one ResultCache per task
        if not self._warned and str(self.root) not in _WARNED_ROOTS:
            self._warned = True
            _WARNED_ROOTS.add(str(self.root))
            warnings.warn(message, CacheWarning, stacklevel=4)


#: cache directories that have warned in this process
_WARNED_ROOTS: set[str] = set()


def _subdirs(directory: Path, *, files: bool = False) -> list[Path]:
    """The sub-directories of ``directory`` (its files if ``files``); [] if it cannot be listed."""
    try:
        return [p for p in directory.iterdir() if (p.is_file() if files else p.is_dir())]
    except OSError:
        return []


def _rmdir_if_empty(directory: Path) -> None:
    try:
        directory.rmdir()
    except OSError:
        pass

