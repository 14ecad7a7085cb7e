"""Every file the toolkit writes is replaced atomically: a failed write (a file size limit, an
exception in the writer) keeps the previous file and says why; output that stdout cannot take
(closed, /dev/full) is one clear line and a non-zero exit; deep JSON read back is a clear error."""

from __future__ import annotations

import os
import resource
import subprocess
import sys

import matplotlib.pyplot as plt
import pytest

from spheroid.results.run import SpheroidRun
from symbolic.errors import OutputError
from symbolic.files import append_text, atomic_write, save_figure, write_text

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _cli(*args, limit_bytes=None, stdout=subprocess.PIPE, close_stdout=False, cwd=ROOT):
    """``python -m analysis.cli ARGS`` from this checkout, optionally under ``ulimit -f``."""

    def setup():
        if limit_bytes is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))
        if close_stdout:
            os.close(1)

    env = dict(os.environ, PYTHONPATH=ROOT, SIZECONTROL_AOT="0")
    return subprocess.run([sys.executable, "-m", "analysis.cli", *args], cwd=cwd, env=env,
                          stdout=stdout, stderr=subprocess.PIPE, text=True, timeout=120,
                          preexec_fn=setup)


def _no_leftovers(folder):
    return [p.name for p in folder.iterdir() if p.name.startswith(".tmp-")] == []


def test_a_failing_writer_keeps_the_old_file(tmp_path):
    path = tmp_path / "table.md"
    write_text(path, "old\n")
    with pytest.raises(RuntimeError, match="boom"):
        with atomic_write(path, "w") as handle:
            handle.write("half")
            raise RuntimeError("boom")
    assert path.read_text() == "old\n" and _no_leftovers(tmp_path)
    append_text(path, "line\n")
    assert path.read_text() == "old\nline\n"


def test_new_files_get_the_usual_permissions(tmp_path):
    old = os.umask(0o027)
    try:
        write_text(tmp_path / "a.md", "x")
    finally:
        os.umask(old)
    assert (tmp_path / "a.md").stat().st_mode & 0o777 == 0o640


def test_a_write_over_the_file_size_limit_keeps_the_previous_run(tmp_path):
    """``ulimit -f 40``: a good run file used to become 40 960 unreadable bytes."""
    good = tmp_path / "run.npz"
    done = _cli("simulate", "--n", "16", "--t-end", "4", "--save", str(good), "--json")
    assert done.returncode == 0, done.stderr
    before = good.read_bytes()
    assert len(before) > 50 * 1024
    done = _cli("simulate", "--n", "16", "--t-end", "5", "--save", str(good),
                limit_bytes=40 * 1024)
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot write" in lines[0] and "File too large" in lines[0]
    assert "Traceback" not in done.stderr
    assert good.read_bytes() == before and _no_leftovers(tmp_path)
    SpheroidRun.load(good)


def test_a_figure_over_the_file_size_limit_keeps_the_previous_figure(tmp_path):
    path = tmp_path / "fig.png"
    figure, ax = plt.subplots()
    ax.plot(range(10))
    save_figure(figure, path, dpi=50)
    before = path.read_bytes()
    code = ("import resource, sys; import matplotlib; matplotlib.use('Agg'); "
            "import matplotlib.pyplot as plt; import numpy as np; "
            "from paper_figs._common import save; "
            "resource.setrlimit(resource.RLIMIT_FSIZE, (40960, 40960)); "
            "f, a = plt.subplots(); a.imshow(np.random.default_rng(0).random((400, 400))); "
            "save(f, sys.argv[1])")
    done = subprocess.run([sys.executable, "-c", code, str(path)], cwd=ROOT, text=True,
                          capture_output=True, env=dict(os.environ, PYTHONPATH=ROOT),
                          timeout=120)
    assert done.returncode != 0 and "OutputError" in done.stderr
    assert "File too large" in done.stderr
    assert path.read_bytes() == before and _no_leftovers(tmp_path)
    plt.close(figure)


def test_outputerror_names_the_file(tmp_path):
    with pytest.raises(OutputError, match="cannot write .*missing"):
        write_text(tmp_path / "missing" / "x.md", "x")


def test_closed_stdout_is_an_error_not_a_silent_success():
    done = _cli("regions", "--model", "none", "--chi", "1", close_stdout=True)
    assert done.returncode == 1
    assert done.stderr.strip().splitlines() == [done.stderr.strip()]
    assert "stdout is closed" in done.stderr


def test_a_full_stdout_is_one_clear_line():
    with open("/dev/full", "w") as full:
        done = _cli("regions", "--model", "none", "--chi", "1", "--json", stdout=full)
    assert done.returncode == 1
    assert done.stderr.strip() == ("error: cannot write the output to stdout "
                                   "(No space left on device)")


@pytest.mark.parametrize("flag, suffix", [("--from-json", ".json"), ("--checkpoint", ".jsonl"),
                                          ("--from-json", ".jsonl")])
def test_deep_json_is_a_clear_error(tmp_path, flag, suffix):
    path = tmp_path / f"deep{suffix}"
    path.write_text("[" * 200_000 + "]" * 200_000 + "\n")
    done = _cli("tradeoff", "--quick", flag, str(path), "--json")
    assert done.returncode == 2, done.stderr
    assert "internal error" not in done.stderr and "RecursionError" in done.stderr
    assert flag.lstrip("-").replace("-", "_") in done.stderr


def test_a_link_is_followed_and_a_device_is_written_through(tmp_path):
    """Replacing ``/dev/null`` (root may) or a user's link by a regular file would be wrong."""
    target = tmp_path / "real.md"
    write_text(target, "old")
    link = tmp_path / "link.md"
    link.symlink_to(target)
    write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new"
    write_text("/dev/null", "nothing")
    assert not os.path.isfile("/dev/null")
    with pytest.raises(OutputError, match="No space left"):
        write_text("/dev/full", "x" * 100_000)
