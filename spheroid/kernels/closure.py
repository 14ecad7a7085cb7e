"""What the compiled code is compiled from: the import closure of the kernel modules, and its key.

Compiled code freezes the values of every module-level constant it reads, in whichever module
of the project that constant lives. Both caches of compiled code are therefore keyed by the
source of every project module the kernels import, directly or through others (read from the
source text, a lazy import inside a function included): the ahead-of-time module's folder
(:func:`spheroid.kernels.aot.cache_key`) and the source stamp of numba's on-disk cache
(:func:`keyed_cache`). An edit to any module of the closure builds new kernels.

This module imports neither numba nor the kernels (the key of a run on the ahead-of-time module
is computed without them).
"""

from __future__ import annotations

import os
import re

__all__ = ["ROOT", "KERNEL_MODULES", "import_closure", "sources", "source_key", "kernel", "keyed_cache"]

#: the folder that holds the packages (``spheroid/``, ``symbolic/``)
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
#: the modules whose functions are compiled (their closure is what the kernels read)
KERNEL_MODULES = ("spheroid.kernels.assembly", "spheroid.kernels.banded",
                  "spheroid.kernels.dae_compiled")
#: files the compiled code depends on without being imported by it: the signatures of the
#: ahead-of-time build (the build's own imports do not reach the compiled code)
BUILD_FILES = ("spheroid/kernels/aot.py",)
_PACKAGES = ("spheroid", "symbolic")
_IMPORT = re.compile(r"^[ \t]*(?:from[ \t]+(\.*)([\w.]*)[ \t]+import[ \t]+\(?([\w., \t\n]*?)\)?"
                     r"[ \t]*(?:#.*)?$|import[ \t]+([\w.]+))", re.M)
#: what this process found: the stamp of the closure's files and the key computed from them
_memo: dict = {}


def _path(module: str, root: str) -> str | None:
    base = os.path.join(root, *module.split("."))
    for path in (base + ".py", os.path.join(base, "__init__.py")):
        if os.path.isfile(path):
            return path
    return None


def _imports(module: str, root: str) -> set[str]:
    """The project modules (and packages) that ``module``'s source imports anywhere."""
    path = _path(module, root)
    with open(path, encoding="utf-8") as source:
        text = source.read()
    package = module if path.endswith("__init__.py") else module.rpartition(".")[0]
    found = set()
    for dots, name, names, plain in _IMPORT.findall(text):
        if plain:
            candidates = [plain]
        else:
            if dots:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - len(dots) + 1] + ([name] if name else []))
            else:
                base = name
            candidates = [base] + [f"{base}.{n.split()[0]}" for n in names.replace("\n", " ")
                                   .split(",") if n.strip()]
        for candidate in candidates:
            if candidate.split(".")[0] in _PACKAGES and _path(candidate, root) is not None:
                found.add(candidate)
    return found


def import_closure(modules, imports) -> list[str]:
    """``modules`` and every module they import, transitively, sorted, with the packages whose
    ``__init__`` runs on the way; ``imports(name)`` gives the modules that ``name`` imports
    (here :func:`_imports`, read by pattern; :mod:`analysis.runtime.fingerprint` reads the
    syntax tree)."""
    seen: set[str] = set()
    todo = list(modules)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        parts = name.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]
        todo += sorted(set(imports(name)) - seen)
    return sorted(seen)


def sources(modules=KERNEL_MODULES, root: str | None = None) -> list[str]:
    """The files (relative to ``root``, sorted) of ``modules``, of every project module they
    import, transitively, and of the packages whose ``__init__`` runs on the way."""
    root = ROOT if root is None else root
    seen = import_closure(modules, lambda name: _imports(name, root))
    found = {os.path.relpath(_path(m, root), root).replace(os.sep, "/") for m in seen}
    return sorted(found | set(BUILD_FILES))


def _sha256():
    """A new sha256 object; the builtin implementation serves (importing :mod:`hashlib` loads
    OpenSSL, which takes longer than hashing these sources)."""
    try:
        from _sha2 import sha256  # Python >= 3.12
    except ImportError:
        try:
            from _sha256 import sha256
        except ImportError:
            from hashlib import sha256
    return sha256()


def source_key(root: str | None = None) -> str:
    """sha256 (hex) of the names and contents of :func:`sources`; computed once per process and
    again only when a file's ``os.stat`` differs from the one it was computed from."""
    root = ROOT if root is None else root
    files = _memo.get(("files", root)) or sources(root=root)
    stamp = _stamp(files, root)
    if _memo.get(("stamp", root)) != stamp:
        files = sources(root=root)  # an edit may have changed the imports
        stamp = _stamp(files, root)
        digest = _sha256()
        for name in files:
            digest.update(name.encode() + b"\0")
            with open(os.path.join(root, name), "rb") as source:
                digest.update(source.read())
        _memo[("files", root)], _memo[("stamp", root)] = files, stamp
        _memo[("key", root)] = digest.hexdigest()
    return _memo[("key", root)]


def _stamp(files, root):
    out = [root]
    for name in files:
        info = os.stat(os.path.join(root, name))
        out.append((name, info.st_size, info.st_mtime_ns, info.st_ctime_ns, info.st_ino))
    return out


def kernel(**options):
    """``numba.njit(error_model="numpy", **options)`` with the cache of :func:`keyed_cache`.

    Without numba the function is returned as it is (with ``py_func``, itself): the same code
    runs uncompiled, a few hundred times slower (docs/numerics.md, "Compiled kernels")."""
    try:
        from numba import njit
    except ImportError:
        def uncompiled(function):
            function.py_func = function
            return function

        return uncompiled
    options.setdefault("error_model", "numpy")
    return lambda function: keyed_cache(njit(**options)(function))


def keyed_cache(dispatcher):
    """Give a numba dispatcher an on-disk cache whose source stamp is :func:`source_key`.

    numba's own ``cache=True`` stamps a function's cached machine code with its own file only,
    so an edit to a constant or a function it takes from another module is not seen and the
    stale code is loaded. Here the cache lives where numba puts it (``NUMBA_CACHE_DIR``, next to
    the source, or the user-wide folder) but is valid only for the current closure. Returns the
    dispatcher.
    """
    if not hasattr(dispatcher, "py_func"):  # NUMBA_DISABLE_JIT=1: the function itself
        dispatcher.py_func = dispatcher
        return dispatcher
    from numba.core import caching

    dispatcher._cache = _keyed_function_cache(caching)(dispatcher.py_func)
    return dispatcher


def _keyed_function_cache(caching):
    cls = _memo.get("cache_class")
    if cls is None:
        class _ClosureStamp:
            def get_source_stamp(self):
                return source_key()

        impl = caching.FunctionCache._impl_class
        locators = [type("Keyed" + base.__name__, (_ClosureStamp, base), {})
                    for base in impl._locator_classes]
        keyed_impl = type("Keyed" + impl.__name__, (impl,), {"_locator_classes": locators})
        cls = _memo["cache_class"] = type("KeyedFunctionCache", (caching.FunctionCache,),
                                          {"_impl_class": keyed_impl})
    return cls
