"""The compiled kernels ahead of time: a cached extension module, so a run need not load numba.

This module compiles the ``.py_func`` of the just-in-time kernels (:data:`SIGNATURES`) with
``numba.pycc`` into an extension module that needs only numpy to import; a run on it computes
what the just-in-time run computes, operation for operation (the growth laws
``eq:full-sphere-gamma-R``, ``eq:full-sphere-gamma-Theta`` of :mod:`symbolic.spheroid_kernels`). It saves a process the
import of numba and the load of its cache (docs/numerics.md, "Compiled kernels", with the
measurement).

:func:`kernels` builds the module on first use by ``kernels="auto"`` (or ``python -m
spheroid.kernels.aot build``) into the cache keyed by :func:`cache_key`, falls back to the
just-in-time kernels with the reason in :func:`status`, and never raises for ``"auto"``;
``SIZECONTROL_AOT=0`` turns it off. Where the cache lives, when a build happens, the fallbacks
and which native code is trusted: docs/numerics.md, "The ahead-of-time cache
(`spheroid/kernels/aot.py`)", and docs/files.md, "Native kernels".
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

from . import closure
from . import files as kernel_files

if TYPE_CHECKING:
    from pathlib import Path

__all__ = ["Kernels", "KernelWarning", "SIDECAR", "SIGNATURES", "MODULE_NAME", "cache_key", "cache_folder", "build",
           "load", "loaded", "kernels", "status"]

MODULE_NAME = "_sizecontrol_kernels"
#: the record of a built module's size and sha256, beside it
SIDECAR = kernel_files.RECORD
#: part of the key: folders of this layout (module and record) never meet a module built
#: without a record by an earlier version sharing the cache folder
_LAYOUT = "recorded-1"


class KernelWarning(UserWarning):
    """The ahead-of-time kernels cannot be used safely; the just-in-time kernels run."""


class _Untrusted(RuntimeError):
    """The kernels folder or module may have been written by someone else."""

_F1, _F2, _I1 = "f8[::1]", "f8[:, ::1]", "i8[::1]"
#: exported name -> (module, function, numba signature) of every compiled entry point
SIGNATURES = {
    "bdf_step": ("dae_compiled", "bdf_step",
                 f"i8({_F1}, {_F2}, {_F2}, {_F2}, {_I1}, {_F1}, {_I1}, {_F2}, {_F1}, {_F2}, "
                 f"{_F1}, {_F1}, {_F1}, {_F1})"),
    "may_be_terminal": ("dae_compiled", "_may_be_terminal", f"b1({_F1}, {_F1}, f8, {_F1}, f8)"),
    "iteration_matrix": ("dae_compiled", "_iteration_matrix", f"i8({_F2}, f8, {_F2}, {_I1})"),
    "band_factor": ("banded", "band_factor", f"i8({_F2}, {_I1}, i8, i8)"),
    "band_solve": ("banded", "band_solve", f"void({_F2}, {_I1}, i8, i8, {_F1})"),
    "dae_residual": ("assembly", "dae_residual", f"b1({_F1}, {_F2}, {_F1}, {_F2}, {_F1}, {_F1})"),
    "dae_jacobian": ("assembly", "dae_jacobian", f"b1({_F1}, {_F2}, {_F1}, {_F2}, {_F2})"),
    "cell_table": ("assembly", "cell_table", f"b1({_F1}, {_F2}, {_F1}, {_F2})"),
}
#: seconds a build may take before it counts as failed
BUILD_TIMEOUT = 900.0


@dataclass(frozen=True)
class Kernels:
    """The compiled entry points of one run, ahead-of-time or just-in-time.

    Attributes
    ----------
    source : ``"aot"`` (the cached extension module), ``"jit"`` (numba's dispatchers) or
        ``"python"`` (the same functions uncompiled: numba is not installed).
    bdf_step, may_be_terminal, iteration_matrix : :mod:`spheroid.kernels.dae_compiled`'s
        ``bdf_step``, ``_may_be_terminal``, ``_iteration_matrix``.
    band_factor, band_solve : those of :mod:`spheroid.kernels.banded`.
    dae_residual, dae_jacobian, cell_table : those of :mod:`spheroid.kernels.assembly`.
    """

    source: str
    bdf_step: Callable
    may_be_terminal: Callable
    iteration_matrix: Callable
    band_factor: Callable
    band_solve: Callable
    dae_residual: Callable
    dae_jacobian: Callable
    cell_table: Callable


_state = {"module": None, "loaded_key": None, "reason": "not looked up yet"}
#: what this process looked up once: numba's version, and the last cache key with the
#: ``os.stat`` of the sources it was computed from
_memo: dict = {}


def loaded() -> Kernels | None:
    """The ahead-of-time :class:`Kernels` if this process has loaded them, else None."""
    return _state["module"]


def status() -> str:
    """Why the last :func:`kernels` call used the kernels it did (one sentence)."""
    return _state["reason"]


def _debug(message: str) -> None:
    """A debug message of the ``spheroid.kernels.aot`` logger (logging is imported only then)."""
    import logging

    logging.getLogger(__name__).debug(message)


def _root() -> str:
    """The folder that holds the packages (``spheroid/``, ``symbolic/``)."""
    return closure.ROOT


def _numba_version() -> str | None:
    """numba's version from its distribution folder, without importing it (None: absent);
    looked up once per process."""
    if "numba_version" not in _memo:
        _memo["numba_version"] = _find_numba_version()
    return _memo["numba_version"]


def _find_numba_version() -> str | None:
    import importlib.util

    spec = importlib.util.find_spec("numba")
    if spec is None or not spec.origin:
        return None
    site = os.path.dirname(os.path.dirname(spec.origin))
    try:
        names = os.listdir(site)
    except OSError:
        return "unknown"
    for name in names:
        if name.startswith("numba-") and name.endswith((".dist-info", ".egg-info")):
            return name[len("numba-"):].rsplit(".", 1)[0]
    return "unknown"


def _extension_suffix() -> str:
    """The file suffix of this interpreter's own extension modules (``sysconfig``'s
    ``EXT_SUFFIX``, which ``numba.pycc`` gives the module; the import system lists it first)."""
    import importlib.machinery

    return importlib.machinery.EXTENSION_SUFFIXES[0]


def cache_key() -> str | None:
    """The sha256 (hex, first 24 digits) that names the module of these sources and versions;
    None without numba (nothing can be built, and nothing built elsewhere is trusted).

    The sources are the import closure of the compiled modules
    (:func:`spheroid.kernels.closure.source_key`): an edit to any module whose values the
    kernels read builds a new module."""
    numba_version = _numba_version()
    if numba_version is None:
        return None
    stamp = (closure.source_key(_root()), numba_version)
    if _memo.get("key_stamp") == stamp:
        return _memo["key"]
    import numpy

    digest = closure._sha256()
    for part in (*stamp, numpy.__version__, sys.implementation.cache_tag, _extension_suffix(),
                 sys.platform, _LAYOUT):
        digest.update(b"\0" + str(part).encode())
    _memo["key_stamp"], _memo["key"] = stamp, digest.hexdigest()[:24]
    return _memo["key"]


def cache_folder() -> Path:
    """``$SIZECONTROL_KERNELS`` if that variable is set (and not empty), else ``aot/`` in the
    per-user cache folder of :func:`platformdirs.user_cache_dir`."""
    from pathlib import Path

    return Path(_folder())


def _folder() -> str:
    """:func:`cache_folder` as a string (loading the kernels needs no :mod:`pathlib`)."""
    explicit = os.environ.get("SIZECONTROL_KERNELS")
    if explicit:
        return os.path.expanduser(explicit)
    import platformdirs

    return os.path.join(platformdirs.user_cache_dir("sizecontrol", appauthor=False), "aot")


def _module_path(folder) -> str | None:
    """The module's file in ``folder`` if something is there (checked before use)."""
    path = os.path.join(folder, MODULE_NAME + _extension_suffix())
    return path if os.path.lexists(path) else None


def _module_file(folder: Path) -> Path | None:
    path = _module_path(folder)
    return None if path is None else folder / os.path.basename(path)


def _compile_into(folder: Path) -> None:
    """Compile the entry points of :data:`SIGNATURES` into ``folder`` (needs numba and a C
    compiler; runs in the build subprocess)."""
    import importlib

    cc = _pycc()(MODULE_NAME)
    cc.output_dir = str(folder)
    cc.verbose = False
    for exported, (module, function, signature) in SIGNATURES.items():
        dispatcher = getattr(importlib.import_module(f"spheroid.kernels.{module}"), function)
        cc.export(exported, signature)(dispatcher.py_func)
    cc.compile()


def _pycc():
    """``numba.pycc.CC``, imported without its pending-deprecation warning (the build runs in a
    subprocess whose output is not shown; the warning is about numba's plans, not this build)."""
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*pycc.*", category=Warning)
        from numba.pycc import CC
    return CC


def _compile_command(tmp: str) -> list[str]:
    """The command of the compile subprocess (the parent's pid lets it watch the parent)."""
    return [sys.executable, "-m", "spheroid.kernels.aot", "compile", tmp, str(os.getpid())]


def build(folder: Path | None = None, *, timeout: float = BUILD_TIMEOUT) -> Path:
    """Build the module for the current :func:`cache_key` (if it is not there yet) and return
    its path.

    The compilation runs in a subprocess (``python -m spheroid.kernels.aot compile TMP PID``) into a
    temporary folder next to the final one, which is renamed into place when complete, with
    the module's size and sha256 recorded beside it (:data:`SIDECAR`).

    Parameters
    ----------
    folder : the cache folder (default :func:`cache_folder`); created ``0700``.
    timeout : seconds the compilation may take.

    Raises
    ------
    RuntimeError
        without numba, if the folder is not trusted (:func:`symbolic.files.untrusted_reason`),
        or if the compilation fails (its output in the message).
    """
    import shutil
    import tempfile
    from pathlib import Path

    from symbolic.files import private_folder

    key = cache_key()
    if key is None:
        raise RuntimeError("building the ahead-of-time kernels needs numba "
                           "(a core dependency: pip install numba)")
    base = os.fspath(cache_folder() if folder is None else folder)
    private_folder(base)
    why = kernel_files.untrusted(base)
    if why is not None:
        raise _Untrusted(f"no ahead-of-time kernels are built in {base}: {why}")
    final = os.path.join(base, key)
    existing = _module_path(final)
    if existing is not None:
        return Path(existing)
    kernel_files.clean_stale(base, 2 * BUILD_TIMEOUT)
    tmp = tempfile.mkdtemp(prefix=kernel_files.temporary_prefix(key), dir=base)  # mode 0700
    try:
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [str(_root())] + [p for p in [os.environ.get("PYTHONPATH")] if p]))
        code, out, err = kernel_files.run_compile(_compile_command(tmp), tmp, timeout, env)
        module = _module_path(tmp)
        if code != 0 or module is None:
            tail = (err or out).strip().splitlines()[-5:]
            raise RuntimeError("building the ahead-of-time kernels failed: " + " | ".join(tail))
        for stray in os.listdir(tmp):  # keep the module only
            if stray != os.path.basename(module):
                stray = os.path.join(tmp, stray)
                shutil.rmtree(stray, ignore_errors=True) if os.path.isdir(stray) \
                    else os.remove(stray)
        os.chmod(module, 0o700)  # the compiler's mode follows the umask
        kernel_files.write_record(tmp, module, key)
        try:
            os.rename(tmp, final)
        except OSError:  # another process finished first: use its module
            if _module_path(final) is None:
                raise
    finally:
        if os.path.exists(tmp):
            shutil.rmtree(tmp, ignore_errors=True)
    return Path(_module_path(final))


def _import_module(path):
    import importlib.machinery
    import importlib.util

    loader = importlib.machinery.ExtensionFileLoader(MODULE_NAME, str(path))
    spec = importlib.util.spec_from_file_location(MODULE_NAME, str(path), loader=loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def _open(folder: str, path: str, key: str) -> Kernels:
    """The kernels of a checked module, or RuntimeError saying what is wrong with it."""
    why = kernel_files.damage(folder, path, key)
    if why is None:
        try:
            module = _import_module(path)
            return Kernels("aot", *(getattr(module, name) for name in SIGNATURES))
        except (ImportError, OSError) as exc:
            why = f"it does not load ({exc})"
        except AttributeError as exc:
            why = f"it lacks an entry point ({exc})"
    raise _Damaged(why)


class _Damaged(RuntimeError):
    """The module on disk is not the one built (or does not load)."""


def load(*, build_missing: bool = True, folder: Path | None = None):
    """The ahead-of-time :class:`Kernels`, building them first if ``build_missing``.

    Nothing is loaded from an untrusted folder; a damaged module is set aside and, if
    ``build_missing``, rebuilt (module docstring).

    Raises
    ------
    RuntimeError
        if they are turned off (``SIZECONTROL_AOT=0``), untrusted, cannot be built or cannot
        be loaded.
    """
    if os.environ.get("SIZECONTROL_AOT", "1").strip().lower() in ("0", "off", "false", "no"):
        raise RuntimeError("the ahead-of-time kernels are turned off (SIZECONTROL_AOT=0)")
    key = cache_key()
    if key is None:
        raise RuntimeError("numba is not installed, so no ahead-of-time module is trusted")
    base = _folder() if folder is None else os.fspath(folder)
    if _state["loaded_key"] == (base, key):
        return _state["module"]
    target = os.path.join(base, key)
    set_aside = None  # why the module found was set aside
    for attempt in range(2):
        path = _module_path(target)
        if path is None:
            if not build_missing:
                raise RuntimeError(f"no ahead-of-time module in {target}")
            try:
                path = os.fspath(build(base))
            except RuntimeError as exc:
                if set_aside is None:
                    raise
                raise _Damaged(f"{set_aside}; rebuilding it failed ({exc})") from None
        why = kernel_files.untrusted(base, target, path)
        if why is not None:
            raise _Untrusted(f"the ahead-of-time kernels in {base} are not loaded: {why}")
        try:
            found = _open(target, path, key)
            break
        except _Damaged as exc:
            aside = kernel_files.set_aside(target, str(exc))
            _debug(f"set aside the ahead-of-time module in {target} as {aside}: {exc}")
            set_aside = f"the ahead-of-time module {path} was set aside: {exc}"
            if not build_missing or attempt == 1:
                raise _Damaged(set_aside) from None
    _state["module"], _state["loaded_key"] = found, (base, key)
    return found


#: warnings given in this process (each once)
_warned: set = set()


def _warn(message: str) -> None:
    if message not in _warned:
        _warned.add(message)
        import warnings

        warnings.warn(message, KernelWarning, stacklevel=3)


def _jit() -> Kernels:
    """numba's dispatchers, or without numba the same functions uncompiled."""
    from . import assembly, banded, dae_compiled

    source = "python" if _numba_version() is None else "jit"
    return Kernels(source, dae_compiled.bdf_step, dae_compiled._may_be_terminal,
                   dae_compiled._iteration_matrix, banded.band_factor, banded.band_solve,
                   assembly.dae_residual, assembly.dae_jacobian, assembly.cell_table)


def kernels(choice: str = "auto") -> Kernels | None:
    """The compiled kernels for ``kernels=choice`` of :func:`spheroid.solver.simulate`.

    ``"auto"``: the ahead-of-time module (built on first use), else numba's just-in-time
    kernels, else None (the numpy path), the reason in :func:`status`; ``"aot"``: the
    ahead-of-time module or :class:`RuntimeError`; ``"numba"``: the just-in-time kernels or
    :class:`ImportError`; ``"numpy"``: None.
    """
    if choice == "numpy":
        _state["reason"] = "numpy kernels requested"
        return None
    if choice in ("auto", "aot"):
        try:
            found = load()
            _state["reason"] = "ahead-of-time kernels from " + _folder()
            return found
        except (RuntimeError, OSError) as exc:
            if choice == "aot":
                raise RuntimeError(str(exc)) from None
            reason = f"no ahead-of-time kernels ({exc})"
            if isinstance(exc, (_Untrusted, _Damaged)):
                _warn(f"{exc}; the just-in-time kernels run instead")
    else:
        reason = "just-in-time kernels requested"
    try:
        found = _jit()
    except ImportError:
        if choice == "numba":
            raise
        _state["reason"] = reason + "; numba is not installed: numpy kernels"
        _debug(_state["reason"])
        return None
    _state["reason"] = reason + ("; numba's just-in-time kernels" if choice == "auto" else "")
    _debug(_state["reason"])
    return found


def _main(argv: list[str]) -> int:
    if len(argv) == 3 and argv[0] == "compile":
        from pathlib import Path

        kernel_files.die_with_parent(int(argv[2]))
        _compile_into(Path(argv[1]))
        return 0
    if argv in ([], ["build"]):
        import time

        start = time.perf_counter()
        path = build()
        print(f"{path} ({time.perf_counter() - start:.1f} s)")
        return 0
    print("usage: python -m spheroid.kernels.aot [build]", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
