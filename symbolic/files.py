"""Files the toolkit writes and reads: atomic replacement, regular files only, private folders.

Every file a command writes (figures, saved runs, tables, cache entries, checkpoints, documents)
goes through :func:`atomic_write`: the bytes go to a temporary file in the same folder, which is
flushed, synced and renamed over the final name only when complete. A write that fails (a full
disk, a file size limit, an exception in the writer) removes the temporary file, keeps the
previous file as it was and raises :class:`~symbolic.errors.OutputError` saying why.

Files read back (runs, cache entries, kernel modules) are opened by :func:`open_regular`, which
refuses anything but a regular file *before* reading (a FIFO would block, a link to
``/dev/zero`` never ends) and, given a bound, a file larger than it.

Native code is loaded only from a folder that :func:`untrusted_reason` accepts: owned by this
user, writable by no one else, and reached through folders that no one else can rename (owned by
this user or root, not writable by others unless sticky, as ``/tmp``). :func:`private_folder`
creates folders ``0700`` whatever the umask. The guarantees are collected in ``docs/files.md``.
This module uses the standard library only and lives in the bottom layer, so that every layer
(``symbolic.codegen`` included) can use it.
"""

from __future__ import annotations

import contextlib
import os
import stat

from symbolic.errors import OutputError

__all__ = ["atomic_write", "write_bytes", "write_text", "append_text", "save_figure",
           "open_regular",
           "read_regular", "NotRegularFileError", "private_folder", "untrusted_reason",
           "TEMP_PREFIX"]

#: name prefix of the temporary files of :func:`atomic_write` (a leftover is safe to delete)
TEMP_PREFIX = ".tmp-"


class NotRegularFileError(OSError):
    """A path to read is not a regular file (a FIFO, a device, a folder) or is too large."""


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_write(path, mode: str = "wb", *, encoding: str | None = None):
    """``with atomic_write(path) as handle:`` write ``handle``; on a clean exit the file
    replaces ``path`` at once, on any error ``path`` is unchanged.

    The temporary file ``.tmp-<name>-<random>`` lies in the folder of ``path`` (a rename
    across folders would not be atomic); it gets the permissions a new file gets
    (``0666 & ~umask``), or those of the file it replaces. A symbolic link to a file is
    followed (the file it names is replaced, the link stays); a path that is not a regular
    file (``/dev/null``, a FIFO, a terminal) is written through, as there is no file to keep.

    Raises
    ------
    OutputError
        if the file cannot be written or renamed (the ``OSError``'s reason in the message);
        an exception of the writer itself propagates unchanged, after the clean-up.
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"`mode` must be 'wb' or 'w', got {mode!r}")
    path = os.fspath(path)
    try:
        info = os.stat(path)
    except OSError:
        info = None
    if info is not None and not stat.S_ISREG(info.st_mode):
        try:
            with open(path, mode, encoding=encoding) as handle:
                yield handle
        except OSError as exc:
            raise OutputError(f"cannot write {path} ({exc.strerror or exc})") from None
        return
    if os.path.islink(path):
        path = os.path.realpath(path)
    folder, name = os.path.split(os.path.abspath(path))
    permissions = 0o666 & ~_umask() if info is None else stat.S_IMODE(info.st_mode)
    temporary = None
    try:
        for _ in range(100):
            temporary = os.path.join(folder, f"{TEMP_PREFIX}{name}-{os.urandom(4).hex()}")
            try:
                fd = os.open(temporary, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
                break
            except FileExistsError:
                continue
        else:  # pragma: no cover - 100 collisions of 32 random bits
            raise FileExistsError(f"no free temporary name in {folder}")
        with os.fdopen(fd, mode, encoding=encoding) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(temporary, permissions)
        os.replace(temporary, path)
        temporary = None
    except OSError as exc:
        raise OutputError(f"cannot write {path} ({exc.strerror or exc}); "
                          "the previous file, if any, is unchanged") from None
    finally:
        if temporary is not None:
            with contextlib.suppress(OSError):
                os.remove(temporary)


def write_bytes(path, data: bytes) -> str:
    """Write ``data`` to ``path`` atomically (:func:`atomic_write`); returns the path."""
    with atomic_write(path, "wb") as handle:
        handle.write(data)
    return os.fspath(path)


def write_text(path, text: str, *, encoding: str = "utf-8") -> str:
    """Write ``text`` to ``path`` atomically (:func:`atomic_write`); returns the path."""
    return write_bytes(path, text.encode(encoding))


def save_figure(figure, path, **savefig) -> str:
    """``figure.savefig`` into ``path`` atomically (the format from the extension unless
    ``format`` is given); a failed write keeps the previous file. Returns the path."""
    path = os.fspath(path)
    savefig.setdefault("format", os.path.splitext(path)[1][1:].lower() or None)
    with atomic_write(path) as handle:
        figure.savefig(handle, **savefig)
    return path


def append_text(path, text: str, *, encoding: str = "utf-8",
                max_bytes: int = 1 << 30) -> str:
    """Append ``text`` to ``path`` by rewriting it atomically: a failed append leaves the file
    as it was, never with half a line."""
    try:
        old = read_regular(path, max_bytes=max_bytes)
    except FileNotFoundError:
        old = b""
    except OSError as exc:
        raise OutputError(f"cannot append to {os.fspath(path)} "
                          f"({exc.strerror or exc})") from None
    return write_bytes(path, old + text.encode(encoding))


def open_regular(path, *, max_bytes: int | None = None):
    """``path`` opened for binary reading, if it is a regular file of at most ``max_bytes``.

    The file is opened without blocking (a FIFO would wait for a writer) and checked on the
    open descriptor, so a link to a device or a FIFO is refused before a byte is read.

    Raises
    ------
    NotRegularFileError
        if ``path`` is not a regular file or is larger than ``max_bytes``.
    OSError
        if it cannot be opened (``FileNotFoundError``, ``PermissionError``, ...).
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0)
    fd = os.open(os.fspath(path), flags)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise NotRegularFileError(f"{os.fspath(path)} is not a regular file")
        if max_bytes is not None and info.st_size > max_bytes:
            raise NotRegularFileError(f"{os.fspath(path)} has {info.st_size} bytes, more than "
                                      f"the {max_bytes} expected at most")
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_regular(path, *, max_bytes: int | None = None) -> bytes:
    """The bytes of ``path`` read through :func:`open_regular` (same errors); never more than
    ``max_bytes`` even if the file grows while it is read."""
    with open_regular(path, max_bytes=max_bytes) as handle:
        data = handle.read() if max_bytes is None else handle.read(max_bytes + 1)
    if max_bytes is not None and len(data) > max_bytes:
        raise NotRegularFileError(f"{os.fspath(path)} grew beyond {max_bytes} bytes")
    return data


def private_folder(path) -> str:
    """Create ``path`` and its missing parents with mode ``0700`` (whatever the umask; folders
    that exist are left as they are) and return it."""
    path = os.path.abspath(os.fspath(path))
    for folder in reversed(_missing_folders(path)):
        try:
            os.mkdir(folder, 0o700)
        except FileExistsError:
            continue
        os.chmod(folder, 0o700)  # mkdir's mode is filtered by the umask
    return path


def _missing_folders(path: str) -> list[str]:
    """``path`` and its ancestors that do not exist yet, deepest first."""
    out = []
    while not os.path.exists(path):
        out.append(path)
        parent = os.path.dirname(path)
        if parent == path:
            break
        path = parent
    return out


def untrusted_reason(path, *, kind: str = "folder") -> str | None:
    """None if native code at ``path`` can be trusted, else why not (one phrase).

    ``path`` (a ``"folder"`` or a ``"file"``) must be owned by this user and writable by no one
    else (no group or world write permission), a file must be a regular file and not a link,
    and every folder above it must be owned by this user or root and not writable by others
    unless it has the sticky bit (another user could otherwise rename it away and put their
    own in its place). On a platform without POSIX owners (Windows) this returns None.
    """
    if not hasattr(os, "geteuid"):
        return None
    uid = os.geteuid()
    path = os.path.abspath(os.fspath(path))
    try:
        info = os.lstat(path)
    except OSError as exc:
        return f"{path} cannot be examined ({exc.strerror or exc})"
    if kind == "file" and not stat.S_ISREG(info.st_mode):
        return f"{path} is not a regular file"
    if kind == "folder":
        if stat.S_ISLNK(info.st_mode):
            path = os.path.realpath(path)
            try:
                info = os.stat(path)
            except OSError as exc:
                return f"{path} cannot be examined ({exc.strerror or exc})"
        if not stat.S_ISDIR(info.st_mode):
            return f"{path} is not a folder"
    if info.st_uid != uid:
        return f"{path} belongs to another user (uid {info.st_uid})"
    if info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        return f"{path} is writable by others (mode {stat.S_IMODE(info.st_mode):o})"
    parent = os.path.dirname(os.path.realpath(path))
    while True:
        try:
            above = os.stat(parent)
        except OSError as exc:
            return f"{parent} cannot be examined ({exc.strerror or exc})"
        if above.st_uid not in (uid, 0):
            return f"{parent}, above {path}, belongs to another user (uid {above.st_uid})"
        if (above.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
                and not above.st_mode & stat.S_ISVTX):
            return (f"{parent}, above {path}, is writable by others without the sticky bit "
                    f"(mode {stat.S_IMODE(above.st_mode):o})")
        up = os.path.dirname(parent)
        if up == parent:
            return None
        parent = up
