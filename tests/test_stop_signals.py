"""SIGTERM and SIGHUP stop a parallel command as SIGINT does (within 2 s, exit status 128 +
signal, no worker left, the cache valid), and a parent killed outright leaves no worker behind.

Before: after SIGTERM to ``boundary --jobs 2`` both workers kept computing at 100 % CPU with
parent 1."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from analysis.runtime.cache import ResultCache

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _workers(session: int) -> list[str]:
    """The live worker processes of the session (process group) ``session``."""
    listing = subprocess.run(["ps", "-ww", "-e", "-o", "sid=,stat=,args="], capture_output=True,
                             text=True).stdout.splitlines()
    return [line for line in listing if line.split()[0] == str(session)
            and "spawn_main" in line and not line.split()[1].startswith("Z")]


def _start_sweep(cache):
    process = subprocess.Popen(
        [sys.executable, "-m", "analysis.cli", "boundary", "--sigma", "0.15", "--chi", "2", "4",
         "6", "8", "--n", "1000", "--accuracy", "accurate", "--jobs", "2", "--cache-dir",
         str(cache), "--json"],  # minutes of work
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO,
        start_new_session=True, env=dict(os.environ, PYTHONPATH=REPO),
        preexec_fn=lambda: [signal.signal(s, signal.SIG_DFL)
                            for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)])
    deadline = time.perf_counter() + 30.0
    while time.perf_counter() < deadline and len(_workers(process.pid)) < 2:
        time.sleep(0.2)
    time.sleep(0.5)  # and busy
    assert process.poll() is None and len(_workers(process.pid)) == 2
    return process


def _gone_within(session: int, seconds: float) -> bool:
    deadline = time.perf_counter() + seconds
    while time.perf_counter() < deadline:
        if not _workers(session):
            return True
        time.sleep(0.1)
    return False


def _cache_is_valid(cache) -> None:
    reader = ResultCache(cache)
    for path in cache.rglob("*.json") if cache.exists() else []:
        json.loads(path.read_text())
    assert reader.rejected == 0


@pytest.mark.parametrize("signum", [signal.SIGTERM,
                                    pytest.param(signal.SIGHUP, marks=pytest.mark.slow)])
def test_sigterm_and_sighup_stop_a_parallel_sweep_like_sigint(tmp_path, signum):
    cache = tmp_path / "cache"
    process = _start_sweep(cache)
    start = time.perf_counter()
    process.send_signal(signum)
    try:
        out, err = process.communicate(timeout=10)
    except subprocess.TimeoutExpired:  # end the workers of this test's own process group
        os.killpg(process.pid, signal.SIGKILL)
        raise
    assert time.perf_counter() - start < 2.0
    assert process.returncode == 128 + signum
    name = signal.Signals(signum).name
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith("[")]
    assert lines == [f"error: stopped by {name}"], err
    assert json.loads(out) == {"error": f"stopped by {name}", "argument": None}
    assert _gone_within(process.pid, 1.0)
    _cache_is_valid(cache)


def test_workers_do_not_outlive_a_killed_parent(tmp_path):
    """SIGKILL cannot be handled: the workers notice the parent's death themselves."""
    cache = tmp_path / "cache"
    process = _start_sweep(cache)
    try:
        os.kill(process.pid, signal.SIGKILL)
        process.wait(timeout=10)
        assert _gone_within(process.pid, 2.0), _workers(process.pid)
    finally:  # on failure, end the workers of this test's own process group
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    _cache_is_valid(cache)
