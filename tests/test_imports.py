"""The direction of dependence (docs/design.md, "Layout and direction of dependence"), read from
the syntax tree of every module, lazy imports inside functions included.

* A package imports only packages below it: ``symbolic <- spheroid <- analysis <- paper_figs``.
* The one exception: the command line, ``analysis.cli`` and its modules, is the top of the stack
  and may import everything (``paper_figs`` for ``sizecontrol figures``).
* No module imports itself through others: the graph of imports has no cycle.
"""

from __future__ import annotations

import pytest

from analysis.runtime.fingerprint import PACKAGES, ROOT, import_closure, project_imports

#: rank of each top-level package in the stack (a module may import ranks <= its own)
LAYER = {name: rank for rank, name in enumerate(PACKAGES)}
#: the one allowed exception: the command line may import every layer
TOP_OF_STACK = "analysis.cli"


def _modules() -> list[str]:
    names = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


MODULES = _modules()
GRAPH = {name: project_imports(name) for name in MODULES}


def _is_cli(module: str) -> bool:
    return module == TOP_OF_STACK or module.startswith(TOP_OF_STACK + ".")


#: the sub-packages of spheroid (one concept each); only the driver sits beside them
SPHEROID_PACKAGES = ("model", "integrate", "kernels", "results", "steady")


def test_the_modules_are_found():
    assert {"symbolic.errors", "spheroid.solver", "analysis.phase.boundary", "analysis.cli",
            "paper_figs.fig6"} <= set(MODULES)
    assert {f"spheroid.{sub}" for sub in SPHEROID_PACKAGES} <= set(MODULES)
    assert {"spheroid.model.discretization", "spheroid.integrate.dae", "spheroid.kernels.aot",
            "spheroid.results.run", "spheroid.steady.newton"} <= set(MODULES)


def test_spheroid_is_sub_packages_and_the_driver():
    top = sorted(m for m in MODULES if m.startswith("spheroid.") and m.count(".") == 1)
    assert top == sorted(["spheroid.solver"] + [f"spheroid.{s}" for s in SPHEROID_PACKAGES])
    # a lazy import inside a function counts (build is imported inside the figures handler)
    assert "paper_figs.build" in GRAPH["analysis.cli.figures"]


@pytest.mark.parametrize("module", MODULES)
def test_no_upward_import(module):
    if _is_cli(module):
        return
    rank = LAYER[module.split(".")[0]]
    upward = sorted(m for m in GRAPH[module] if LAYER[m.split(".")[0]] > rank)
    assert not upward, f"{module} imports {upward} from a layer above it"


def test_only_the_command_line_imports_it():
    users = sorted(m for m, deps in GRAPH.items()
                   if not _is_cli(m) and any(_is_cli(d) for d in deps))
    assert not users


def test_no_import_cycle():
    """Depth-first search for a back edge; the cycle found is printed in full."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node):
        state[node] = 1
        path.append(node)
        for dep in sorted(GRAPH.get(node, ())):
            if state.get(dep) == 1:
                cycle = path[path.index(dep):] + [dep]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if dep not in state:
                visit(dep)
        path.pop()
        state[node] = 2

    for module in MODULES:
        if module not in state:
            visit(module)


def test_import_closure_follows_lazy_imports_and_parents():
    closure = import_closure("analysis.phase.fold")
    assert {"spheroid.solver", "spheroid.steady.continuation", "analysis.phase",
            "symbolic.errors"} <= set(closure)
    assert not any(m.startswith("paper_figs") for m in closure)
