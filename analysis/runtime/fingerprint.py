"""The fingerprint of the source code a computation depends on, part of every cache key.

A cached result is valid only as long as the code that computed it is unchanged. The fingerprint
of a computation is the sha256 of the source of its entry module and of every module of this
project that it imports, directly or through others, at module level or inside a function
(read statically from the syntax tree, so a lazy import counts too): an edit to any of them
changes the key, and an edit elsewhere (a figure, the command line) does not invalidate results.
"""

from __future__ import annotations

import ast
import hashlib
from functools import lru_cache
from pathlib import Path

__all__ = ["PACKAGES", "ROOT", "module_path", "project_imports", "import_closure",
           "code_fingerprint"]

#: the project's top-level packages
PACKAGES = ("symbolic", "spheroid", "analysis", "paper_figs")
#: the folder that holds them
ROOT = Path(__file__).resolve().parents[2]


def module_path(module: str) -> Path | None:
    """Source file of the project module ``module`` (dotted name), or None if there is none."""
    base = ROOT.joinpath(*module.split("."))
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _is_package(module: str) -> bool:
    path = module_path(module)
    return path is not None and path.name == "__init__.py"


def project_imports(module: str) -> set[str]:
    """The project modules that ``module`` imports anywhere in its source (relative imports
    resolved; ``from pkg import name`` counts ``pkg.name`` when that is a module)."""
    path = module_path(module)
    if path is None:
        raise ValueError(f"no project module {module!r}")
    package = module if _is_package(module) else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1])
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module or ""
            names = [base] + [f"{base}.{alias.name}" for alias in node.names]
        else:
            continue
        for name in names:
            if name.split(".")[0] in PACKAGES and module_path(name) is not None:
                found.add(name)
    found.discard(module)
    return found


def import_closure(*modules: str) -> list[str]:
    """``modules`` and every project module they import, transitively, sorted (with the
    packages whose ``__init__`` runs on the way; the walk of
    :func:`spheroid.kernels.closure.import_closure` over :func:`project_imports`)."""
    from spheroid.kernels.closure import import_closure as walk

    return walk(modules, project_imports)


@lru_cache(maxsize=None)
def code_fingerprint(*modules: str) -> str:
    """sha256 (16 hex digits) of the source of :func:`import_closure` of ``modules``."""
    digest = hashlib.sha256()
    for name in import_closure(*modules):
        digest.update(name.encode())
        digest.update(module_path(name).read_bytes())
    return digest.hexdigest()[:16]
