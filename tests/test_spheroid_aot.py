"""The ahead-of-time kernels of spheroid.kernels.aot: the cache key, the fallback to numba's
just-in-time kernels, and (slow: a build takes about half a minute) the run on a freshly built
module, identical to the just-in-time run, in a process that imports neither numba nor scipy,
and a whole ``sizecontrol simulate`` process on it that imports none of scipy, sympy, matplotlib
and numba."""

from __future__ import annotations

import json
import logging
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from spheroid.kernels import aot, closure
from spheroid.solver import simulate
from symbolic.errors import ParameterError

pytest.importorskip("numba")

#: what a run on the ahead-of-time kernels must not import
HEAVY = ("scipy", "sympy", "matplotlib", "numba")


@pytest.fixture
def aot_on(monkeypatch, tmp_path):
    """The ahead-of-time module turned on, with an empty cache folder of its own."""
    monkeypatch.setenv("SIZECONTROL_AOT", "1")
    monkeypatch.setenv("SIZECONTROL_KERNELS", str(tmp_path / "kernels"))
    monkeypatch.setattr(aot, "_state", {"module": None, "loaded_key": None, "reason": ""})
    return tmp_path / "kernels"


def _copy_sources(root):
    for name in closure.sources():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(os.path.join(aot._root(), name), root / name)


def test_cache_key_follows_the_compiled_sources(tmp_path, monkeypatch):
    _copy_sources(tmp_path)
    monkeypatch.setattr(aot, "_root", lambda: tmp_path)
    key = aot.cache_key()
    assert key == aot.cache_key() and len(key) == 24
    scalar = tmp_path / "symbolic" / "_generated_scalar.py"
    scalar.write_text(scalar.read_text() + "\n# changed\n")
    assert aot.cache_key() != key
    monkeypatch.setattr(aot, "_numba_version", lambda: "0.0.0")
    assert aot.cache_key() not in (key, None)
    monkeypatch.setattr(aot, "_numba_version", lambda: None)
    assert aot.cache_key() is None  # no numba: nothing built is trusted


def test_cache_folder_honours_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv("SIZECONTROL_KERNELS", str(tmp_path))
    assert aot.cache_folder() == tmp_path
    monkeypatch.setenv("SIZECONTROL_KERNELS", "")
    monkeypatch.setenv("SIZECONTROL_CACHE", str(tmp_path))  # the result cache: not the kernels'
    assert aot.cache_folder().name == "aot" and tmp_path not in aot.cache_folder().parents


def test_a_failed_build_falls_back_to_numba_and_says_why(aot_on, monkeypatch, caplog):
    def fail(folder=None, **kwargs):
        raise RuntimeError("building the ahead-of-time kernels failed: no C compiler")

    monkeypatch.setattr(aot, "build", fail)
    with caplog.at_level(logging.DEBUG, logger="spheroid.kernels.aot"):
        found = aot.kernels("auto")
    assert found.source == "jit"
    assert "no C compiler" in aot.status() and "just-in-time" in aot.status()
    assert any("no C compiler" in r.getMessage() for r in caplog.records)
    run = simulate(n=8, t_end=2.0)  # kernels="auto": the just-in-time path, no error
    assert run.success or run.outcome is not None
    with pytest.raises(ParameterError, match="`kernels` = 'aot' is not available"):
        simulate(n=8, t_end=2.0, kernels="aot")


def test_turned_off_means_no_build(monkeypatch, aot_on):
    monkeypatch.setenv("SIZECONTROL_AOT", "0")
    monkeypatch.setattr(aot, "build", lambda *a, **k: pytest.fail("built while turned off"))
    assert aot.kernels("auto").source == "jit"
    assert "turned off" in aot.status()
    assert aot.kernels("numpy") is None


@pytest.mark.slow
def test_aot_run_equals_jit_run_without_numba_or_scipy(aot_on):
    path = aot.build()
    assert path.parent.parent == aot_on and path.parent.name == aot.cache_key()
    assert [p.name for p in aot_on.iterdir()] == [aot.cache_key()]  # no temporary folder left
    runs = {k: simulate(n=25, kernels=k) for k in ("aot", "numba")}
    a, j = runs["aot"], runs["numba"]
    assert aot.loaded() is not None and aot.loaded().source == "aot"
    assert a.stats.steps == j.stats.steps
    np.testing.assert_allclose(a.y, j.y, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(a.z, j.z, rtol=1e-12, atol=1e-12)
    assert a.volume_ratio[-1] == pytest.approx(j.volume_ratio[-1], rel=1e-12)
    code = ("import json, sys; from spheroid.solver import simulate; r = simulate(n=25); "
            "d = r.as_dict(); from spheroid.kernels import aot; "
            "print(json.dumps([aot.status(), d['volume_ratio'], "
            "sorted(m for m in sys.modules if m.split('.')[0] in ('numba', 'scipy'))]))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=dict(os.environ), check=True)
    status, volume_ratio, heavy = json.loads(done.stdout)
    assert status.startswith("ahead-of-time"), status
    assert heavy == []
    assert volume_ratio == pytest.approx(j.volume_ratio[-1], rel=1e-12)
    # the whole ``sizecontrol simulate --n 50 --json`` process on these kernels
    code = ("import json, sys; from analysis.cli import main; status = main(sys.argv[1:]); "
            "from spheroid.kernels import aot; print(json.dumps([status, aot.status(), "
            "sorted({m.split('.')[0] for m in sys.modules} & set(HEAVY))]))")
    done = subprocess.run([sys.executable, "-c", code.replace("HEAVY", repr(HEAVY)), "simulate",
                           "--n", "50", "--json"], capture_output=True, text=True,
                          env=dict(os.environ), check=True)
    payload, verdict = done.stdout.strip().splitlines()
    status, kernels, heavy = json.loads(verdict)
    assert status == 0 and json.loads(payload)["n"] == 50
    assert kernels.startswith("ahead-of-time"), kernels
    assert heavy == []
