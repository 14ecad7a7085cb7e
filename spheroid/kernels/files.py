"""The ahead-of-time module on disk: trust, the checksum record, setting aside, the build process.

:mod:`spheroid.kernels.aot` loads native code, so what it loads must be what its own build wrote:

* :func:`untrusted` -- the kernels folder, the key's folder and the module file must be owned by
  this user and writable by no one else (:func:`symbolic.files.untrusted_reason`);
* :func:`write_record` / :func:`damage` -- a build records the module's size and sha256 in
  :data:`RECORD` beside it; before an import the module is compared with the record, so a
  truncated module (whose import would crash the process with SIGBUS) is never imported;
* :func:`set_aside` -- a damaged module's folder is renamed ``<key>.damaged-<time>-<pid>``;
* :func:`run_compile` / :func:`die_with_parent` -- the compile subprocess runs in a process
  group of its own, killed whole when the build is interrupted, and ending itself as soon as
  its parent is gone; :func:`clean_stale` removes the temporary folders of builds whose
  process is gone.

Standard library only (numba and the C compiler run in the subprocess).
"""

from __future__ import annotations

import json
import os
import re
import signal
import time

from .closure import _sha256 as sha256

__all__ = ["RECORD", "sha256", "untrusted", "write_record", "damage", "set_aside",
           "temporary_prefix", "clean_stale", "run_compile", "die_with_parent"]

#: the record of a built module's size and sha256, beside it
RECORD = "_sizecontrol_kernels.sha256.json"
#: largest module file read for its checksum
MODULE_MAX_BYTES = 256 << 20


def _digest_of(path: str) -> tuple[int, str]:
    """``(size, sha256 hex)`` of a regular file."""
    from symbolic.files import read_regular

    data = read_regular(path, max_bytes=MODULE_MAX_BYTES)
    digest = sha256()
    digest.update(data)
    return len(data), digest.hexdigest()


def untrusted(base: str, folder: str | None = None, path: str | None = None) -> str | None:
    """None if native code in ``base`` / ``folder`` / ``path`` can be loaded, else why not."""
    from symbolic.files import untrusted_reason

    for target, kind in ((base, "folder"), (folder, "folder"), (path, "file")):
        if target is not None:
            why = untrusted_reason(target, kind=kind)
            if why is not None:
                return why
    return None


def _stamp(module: str) -> list[int]:
    """Size, modification and change times (ns) and inode of ``module``: a write of any kind
    changes the change time, which no user but root can set back."""
    info = os.lstat(module)
    return [info.st_size, info.st_mtime_ns, info.st_ctime_ns, info.st_ino]


def write_record(folder: str, module: str, key: str) -> None:
    """Record the size, sha256 and stamp of ``module`` (built for ``key``) in ``folder``."""
    from symbolic.files import write_text

    size, sha = _digest_of(module)
    write_text(os.path.join(folder, RECORD), json.dumps(
        {"key": key, "file": os.path.basename(module), "size": size, "sha256": sha,
         "stamp": _stamp(module)}))


def damage(folder: str, module: str, key: str) -> str | None:
    """None if ``module`` is the file its build recorded (key, name, size, sha256), else why
    not (one phrase). The sha256 is computed only if the file's stamp (:func:`_stamp`) differs
    from the recorded one (about 10 ms for the module: every process would pay it)."""
    from symbolic.files import read_regular

    try:
        record = json.loads(read_regular(os.path.join(folder, RECORD), max_bytes=4096))
        expected = (record["key"], record["file"], record["size"], record["sha256"])
        stamp = record.get("stamp")
    except FileNotFoundError:
        return "it has no checksum record"
    except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError):
        return "its checksum record is unreadable"
    try:
        if (expected[:2] == (key, os.path.basename(module)) and stamp == _stamp(module)
                and stamp[0] == expected[2]):
            return None  # not written since its build recorded it
    except (OSError, TypeError, IndexError):
        pass
    try:
        size, sha = _digest_of(module)
    except OSError as exc:
        return f"it cannot be read ({exc})"
    if expected != (key, os.path.basename(module), size, sha):
        return (f"it is {size} bytes with sha256 {sha[:12]}..., its build recorded "
                f"{expected[2]} bytes with {str(expected[3])[:12]}... (truncated or changed)")
    return None


def set_aside(folder: str, why: str) -> str | None:
    """Rename the damaged module's ``folder`` out of the way (kept for inspection); returns
    the new name (None if another process set it aside first)."""
    aside = (f"{folder}.damaged-{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}-"
             f"{os.urandom(3).hex()}")
    try:
        os.rename(folder, aside)
    except FileNotFoundError:
        return None
    except OSError as exc:
        raise RuntimeError(f"the ahead-of-time module in {folder} is damaged ({why}) and "
                           f"cannot be set aside ({exc})") from None
    return aside


def temporary_prefix(key: str) -> str:
    """Name prefix of a build's temporary folder: the key and the building process."""
    return f".{key}-{os.getpid()}-"


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # it exists and belongs to someone else
        return True
    return True


def clean_stale(base: str, max_age: float) -> list[str]:
    """Remove the temporary build folders in ``base`` whose building process is gone, or that
    are older than ``max_age`` seconds; returns their names."""
    import shutil

    try:
        names = os.listdir(base)
    except OSError:
        return []
    removed = []
    for name in names:
        found = re.fullmatch(r"\.[0-9a-f]{24}-(\d+)-.+", name)
        if found is None:
            continue
        path = os.path.join(base, name)
        try:
            age = time.time() - os.lstat(path).st_mtime
        except OSError:
            continue
        if _alive(int(found.group(1))) and age < max_age:
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(name)
    return removed


def run_compile(command: list[str], cwd: str, timeout: float, env: dict):
    """Run the compile ``command`` in a process group of its own and return ``(returncode,
    stdout, stderr)``; whatever ends this call early (the timeout, an exception, a signal
    turned into one) kills the whole group, the C compiler included."""
    import subprocess

    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env=env, cwd=cwd, start_new_session=True)
    try:
        out, err = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"building the ahead-of-time kernels took over {timeout:g} s"
                           ) from None
    finally:
        if process.returncode is None:
            try:
                os.killpg(process.pid, signal.SIGKILL)
            except (OSError, AttributeError):
                process.kill()
            process.wait()
    return process.returncode, out, err


def die_with_parent(parent: int) -> None:
    """In the compile subprocess: end this process group (the C compiler included) as soon
    as ``parent`` is gone, by SIGTERM at its death (Linux's PR_SET_PDEATHSIG) and by polling
    the parent's pid every 0.2 s (everywhere)."""
    from symbolic.lifetime import watch_parent

    def end_group(*_):
        os.killpg(os.getpgrp(), signal.SIGKILL)

    signal.signal(signal.SIGTERM, end_group)
    watch_parent(parent, end_group, signum=signal.SIGTERM, poll=0.2,
                 name="sizecontrol-compile-watch")
