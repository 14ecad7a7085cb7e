"""Both caches of compiled code are keyed by what the kernels read: edit a constant of a module
that a kernel imports (the BDF step-size bound in spheroid/kernels/bdf_constants.py) in a scratch
copy of the packages, and the ahead-of-time key and numba's cache stamp change (slow: and the
kernels served are new ones, with the new constant's steps)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from spheroid.kernels import aot, closure

pytest.importorskip("numba")

CONSTANT = ("spheroid/kernels/bdf_constants.py", "MIN_FACTOR, MAX_FACTOR = 0.2, 10.0",
            "MIN_FACTOR, MAX_FACTOR = 0.2, 1.5")


@pytest.fixture
def scratch(tmp_path):
    """A copy of the packages the kernels are compiled from (no caches)."""
    for package in ("spheroid", "symbolic"):
        shutil.copytree(os.path.join(closure.ROOT, package), tmp_path / package,
                        ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def _edit(root):
    name, old, new = CONSTANT
    path = root / name
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))


def _in_copy(root, code, env=None):
    done = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=str(root), **(env or {})),
                          timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_closure_holds_every_module_the_kernels_read():
    files = closure.sources()
    assert {"spheroid/kernels/compiled.py", "spheroid/kernels/dae_compiled.py",
            "spheroid/kernels/bdf_constants.py", "spheroid/model/layout.py",
            "symbolic/_generated_scalar.py", "spheroid/kernels/aot.py"} <= set(files)
    assert not any(f.startswith(("analysis", "paper_figs")) for f in files)


def test_a_constant_edited_in_a_copy_gives_a_new_ahead_of_time_key(scratch, monkeypatch):
    monkeypatch.setattr(aot, "_root", lambda: scratch)
    before = aot.cache_key()
    assert before == aot.cache_key()
    assert closure.sources(root=scratch) == closure.sources()
    _edit(scratch)
    assert aot.cache_key() != before


_STAMP = """
import json
from spheroid.kernels import closure, compiled, dae_compiled
stamps = {f.__name__: f._cache._cache_file._source_stamp
          for f in (dae_compiled.bdf_step, compiled.dae_residual, compiled._cell_values)}
print(json.dumps({"key": closure.source_key(), "stamps": stamps,
                  "where": dae_compiled.__file__}))
"""


def test_a_constant_edited_in_a_copy_gives_a_new_numba_cache_stamp(scratch):
    before = _in_copy(scratch, _STAMP)
    assert before["where"].startswith(str(scratch))
    assert set(before["stamps"].values()) == {before["key"]}
    _edit(scratch)
    after = _in_copy(scratch, _STAMP)
    assert set(after["stamps"].values()) == {after["key"]} and after["key"] != before["key"]


_RUN = """
import json
from spheroid.solver import simulate
from spheroid.kernels import dae_compiled
run = simulate(n=8, t_end=30.0, kernels="numba")
stats = dae_compiled.bdf_step.stats
print(json.dumps({"steps": run.stats.steps, "hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values())}))
"""


@pytest.mark.slow
def test_a_constant_edited_in_a_copy_is_compiled_into_new_kernels(scratch):
    env = {"NUMBA_CACHE_DIR": str(scratch / "numba"), "SIZECONTROL_AOT": "0"}
    first = _in_copy(scratch, _RUN, env)
    again = _in_copy(scratch, _RUN, env)
    assert (again["hits"], again["misses"], again["steps"]) == (1, 0, first["steps"])
    _edit(scratch)
    edited = _in_copy(scratch, _RUN, env)
    assert edited["misses"] == 1 and edited["hits"] == 0
    assert edited["steps"] > first["steps"]  # the step may grow 1.5 times at most now


def test_the_ahead_of_time_compiler_is_imported_without_a_warning():
    """numba.pycc is pending deprecation; its warning is numba's, not the user's business."""
    done = subprocess.run([sys.executable, "-W", "error", "-c",
                           "from spheroid.kernels import aot; print(aot._pycc().__name__)"],
                          capture_output=True, text=True, timeout=300, cwd=closure.ROOT)
    assert done.returncode == 0 and done.stdout.strip() == "CC", done.stderr[-2000:]
    assert "deprecat" not in done.stderr.lower()
