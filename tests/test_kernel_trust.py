"""Native kernels are loaded only from folders this user owns and no one else can write, only
when the module is the one its build recorded (size and sha256, checked before the import), and
a module that is damaged, does not load or lacks an entry point is set aside and rebuilt or
replaced by the just-in-time kernels -- never a crash. Interrupted builds leave nothing running
and nothing behind. A fuzz property over planted kernel folders."""

from __future__ import annotations

import glob
import os
import signal
import stat
import subprocess
import sys
import time
import types
import warnings

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from spheroid.kernels import aot
from spheroid.kernels import files as kernel_files

pytest.importorskip("numba")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _cached_module() -> str | None:
    """A module built earlier on this machine (a build takes half a minute: not done here)."""
    found = sorted(glob.glob(os.path.expanduser(
        f"~/.cache/sizecontrol/aot/*/{aot.MODULE_NAME}{aot._extension_suffix()}")))
    return found[0] if found else None


def _real_module() -> str:
    """The module built on this machine, built now (half a minute) if no earlier test or run
    did; skipped only where this machine cannot build one (no compiler or numba.pycc)."""
    found = _cached_module()
    if found is not None:
        return found
    try:
        return str(aot.build())
    except RuntimeError as exc:
        pytest.skip(f"the ahead-of-time module cannot be built on this machine: {exc}")


@pytest.fixture
def kernels_dir(monkeypatch, tmp_path):
    """The ahead-of-time module turned on, with a cache folder of its own; no real build."""
    base = tmp_path / "kernels"
    monkeypatch.setenv("SIZECONTROL_AOT", "1")
    monkeypatch.setenv("SIZECONTROL_KERNELS", str(base))
    monkeypatch.setattr(aot, "_state", {"module": None, "loaded_key": None, "reason": ""})
    monkeypatch.setattr(aot, "_warned", set())
    return base


def _fake_compile(content: bytes):
    """A stand-in for the compile subprocess that writes ``content`` as the module."""
    calls = []

    def run(command, cwd, timeout, env):
        calls.append(cwd)
        path = os.path.join(cwd, aot.MODULE_NAME + aot._extension_suffix())
        with open(path, "wb") as handle:
            handle.write(content)
        os.chmod(path, 0o777)  # as a compiler under umask 000 would leave it
        return 0, "", ""

    run.calls = calls
    return run


def _plant(base, content: bytes, *, record=True, mode=0o700):
    """A module under the current key, with a matching record unless told otherwise."""
    folder = base / aot.cache_key()
    folder.mkdir(parents=True, exist_ok=True)
    os.chmod(base, mode)
    os.chmod(folder, 0o700)
    module = folder / (aot.MODULE_NAME + aot._extension_suffix())
    module.write_bytes(content)
    os.chmod(module, 0o700)
    if record:
        kernel_files.write_record(str(folder), str(module), aot.cache_key())
    return module


def _kernels_with_warnings():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        found = aot.kernels("auto")
    return found, [w for w in caught if issubclass(w.category, aot.KernelWarning)]


def test_folders_and_module_are_private_whatever_the_umask(kernels_dir, monkeypatch):
    monkeypatch.setattr(kernel_files, "run_compile", _fake_compile(b"not a module"))
    old = os.umask(0)
    try:
        path = aot.build()
    finally:
        os.umask(old)
    for p in (kernels_dir, path.parent, path):
        assert stat.S_IMODE(os.stat(p).st_mode) == 0o700, p
    assert (path.parent / aot.SIDECAR).exists()
    assert sorted(os.listdir(kernels_dir)) == [aot.cache_key()]  # no temporary folder left


@pytest.mark.parametrize("how", ["world-writable folder", "group-writable module",
                                 "module of another user", "folder under a writable parent"])
def test_an_untrusted_folder_is_never_loaded_from(kernels_dir, monkeypatch, how):
    """A module planted by another user under the (predictable) key is not executed."""
    module = _plant(kernels_dir, b"planted")
    if how == "world-writable folder":
        os.chmod(kernels_dir, 0o777)
    elif how == "group-writable module":
        os.chmod(module, 0o770)
    elif how == "module of another user":
        if os.geteuid() != 0:
            pytest.skip("changing a file's owner needs root")
        os.chown(module, 12345, -1)
    else:
        os.chmod(kernels_dir.parent, 0o777)
    monkeypatch.setattr(aot, "_import_module", lambda p: pytest.fail(f"imported {p}"))
    monkeypatch.setattr(aot, "build", lambda *a, **k: pytest.fail("built"))
    found, warned = _kernels_with_warnings()
    assert found.source == "jit" and len(warned) == 1
    assert "not loaded" in str(warned[0].message) and "just-in-time" in str(warned[0].message)
    _, again = _kernels_with_warnings()
    assert again == []  # one warning per process
    os.chmod(kernels_dir.parent, 0o700)


def test_a_build_refuses_an_untrusted_folder(kernels_dir, monkeypatch):
    kernels_dir.mkdir()
    os.chmod(kernels_dir, 0o777)
    monkeypatch.setattr(kernel_files, "run_compile", lambda *a: pytest.fail("compiled"))
    with pytest.raises(RuntimeError, match="writable by others"):
        aot.build()


@pytest.mark.parametrize("damage", ["truncated", "no record", "changed", "changed, mtime kept",
                                    "garbage record"])
def test_a_damaged_module_is_set_aside_before_import_and_rebuilt(kernels_dir, monkeypatch,
                                                                   damage):
    module = _plant(kernels_dir, b"x" * 4096)
    if damage == "truncated":
        with open(module, "r+b") as handle:
            handle.truncate(1000)
    elif damage == "no record":
        os.remove(module.parent / aot.SIDECAR)
    elif damage == "changed":
        module.write_bytes(b"y" * 4096)
    elif damage == "changed, mtime kept":  # the change time cannot be set back: still seen
        before = os.stat(module)
        module.write_bytes(b"y" * 4096)
        os.utime(module, ns=(before.st_atime_ns, before.st_mtime_ns))
    else:
        (module.parent / aot.SIDECAR).write_text("[" * 5000)
    imported = []
    monkeypatch.setattr(aot, "_import_module", lambda p: imported.append(p) or types.
                        SimpleNamespace(**{name: len for name in aot.SIGNATURES}))
    compile_ = _fake_compile(b"z" * 4096)
    monkeypatch.setattr(kernel_files, "run_compile", compile_)
    found, warned = _kernels_with_warnings()
    assert found.source == "aot" and warned == []
    assert len(compile_.calls) == 1 and imported == [str(module)]  # the rebuilt file only
    assert module.read_bytes() == b"z" * 4096
    aside = [p for p in os.listdir(kernels_dir) if ".damaged-" in p]
    assert len(aside) == 1


@pytest.mark.parametrize("failure", ["does not load", "lacks an entry point"])
def test_a_module_that_fails_falls_back_to_jit_with_one_warning(kernels_dir, monkeypatch,
                                                                 failure):
    _plant(kernels_dir, b"x" * 100)

    def bad_import(path):
        if failure == "does not load":
            raise ImportError("invalid ELF header")
        return types.SimpleNamespace()  # no entry point

    monkeypatch.setattr(aot, "_import_module", bad_import)
    compile_ = _fake_compile(b"w" * 100)
    monkeypatch.setattr(kernel_files, "run_compile", compile_)
    found, warned = _kernels_with_warnings()
    assert found.source == "jit" and len(warned) == 1
    assert failure in str(warned[0].message) and "set aside" in str(warned[0].message)
    assert len(compile_.calls) == 1  # rebuilt once, then given up
    assert len([p for p in os.listdir(kernels_dir) if ".damaged-" in p]) == 2


def test_a_truncated_real_module_does_not_crash_the_process(tmp_path):
    """The defect: a crash (SIGBUS, exit 135, or SIGSEGV, 139, as the cut falls) in every
    later run until the file was deleted by hand."""
    source = _real_module()
    base = tmp_path / "kernels"
    code = ("import sys; from spheroid.kernels import aot; "
            "from spheroid.kernels import files as kernel_files; "
            "key = aot.cache_key(); folder = sys.argv[1] + '/' + key; "
            "import os, shutil; os.makedirs(folder, 0o700); os.chmod(sys.argv[1], 0o700); "
            "target = folder + '/' + os.path.basename(sys.argv[2]); "
            "shutil.copy(sys.argv[2], target); kernel_files.write_record(folder, target, key); "
            "os.truncate(target, os.path.getsize(target) // 2); "
            "aot.build = lambda *a, **k: (_ for _ in ()).throw(RuntimeError('no compiler')); "
            "print(aot.kernels('auto').source); from spheroid.solver import simulate; "
            "print(simulate(n=8, t_end=0.5).outcome)")
    done = subprocess.run([sys.executable, "-c", code, str(base), source], cwd=ROOT,
                          capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, PYTHONPATH=ROOT, SIZECONTROL_AOT="1",
                                   SIZECONTROL_KERNELS=str(base)))
    assert done.returncode == 0, (done.returncode, done.stderr[-500:])
    assert done.stdout.split() == ["jit", "undecided"]
    assert "KernelWarning" in done.stderr and "truncated" in done.stderr


_SLEEPER = ("import os, subprocess, sys, time; from spheroid.kernels import files as kernel_files; "
            "kernel_files.die_with_parent(int(sys.argv[1])); "
            "child = subprocess.Popen(['sleep', '60']); "
            "open(sys.argv[2], 'w').write(f'{os.getpid()} {child.pid}'); time.sleep(60)")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie not yet reaped counts as gone
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return True


@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM])
def test_an_interrupted_build_leaves_nothing_running_and_nothing_behind(tmp_path, signum):
    """A parent killed while it builds: its compile process and the compiler under it end
    within 2 s, and the next build removes the temporary folder."""
    base, pids = tmp_path / "kernels", tmp_path / "pids"
    parent_code = (
        "import sys; from spheroid.kernels import aot; "
        f"aot._compile_command = lambda tmp: [sys.executable, '-c', {_SLEEPER!r}, "
        f"str(__import__('os').getpid()), {str(pids)!r}]; aot.build()")
    parent = subprocess.Popen([sys.executable, "-c", parent_code], cwd=ROOT,
                              env=dict(os.environ, PYTHONPATH=ROOT, SIZECONTROL_AOT="1",
                                       SIZECONTROL_KERNELS=str(base)))
    deadline = time.monotonic() + 60
    while not (pids.exists() and pids.read_text().strip()) and time.monotonic() < deadline:
        time.sleep(0.1)
    compile_pid, compiler_pid = map(int, pids.read_text().split())
    parent.send_signal(signum)
    parent.wait(timeout=10)
    deadline = time.monotonic() + 2.0
    while (_alive(compile_pid) or _alive(compiler_pid)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(compile_pid) and not _alive(compiler_pid)
    leftovers = [p for p in os.listdir(base) if p.startswith(".")]
    assert len(leftovers) == 1  # a SIGKILLed parent cannot clean up ...
    assert kernel_files.clean_stale(str(base), 1800.0) == leftovers  # ... the next build does
    assert os.listdir(base) == []


# --------------------------------------------------------------------------- fuzz property
_PLANTS = ("garbage", "empty", "fifo", "dev_zero", "folder", "dangling", "truncated")
_RECORDS = ("missing", "matching", "garbage", "deep", "fifo")


def _plant_kind(module, kind: str):
    if kind == "garbage":
        module.write_bytes(os.urandom(200))
    elif kind == "empty":
        module.write_bytes(b"")
    elif kind == "fifo":
        os.mkfifo(module)
    elif kind == "dev_zero":
        os.symlink("/dev/zero", module)
    elif kind == "folder":
        module.mkdir()
    elif kind == "dangling":
        os.symlink(str(module) + ".nowhere", module)
    else:
        module.write_bytes(b"\x7fELF" + b"\0" * 60)


@settings(max_examples=50)
@given(st.sampled_from(_PLANTS), st.sampled_from(_RECORDS), st.sampled_from([0o700, 0o777]))
def test_fuzz_planted_kernel_folders_give_jit_kernels_never_a_crash(tmp_path_factory, plant,
                                                                   record, mode):
    base = tmp_path_factory.mktemp("planted") / "kernels"
    folder = base / aot.cache_key()
    folder.mkdir(parents=True)
    os.chmod(base, mode)
    os.chmod(folder, 0o700)
    module = folder / (aot.MODULE_NAME + aot._extension_suffix())
    _plant_kind(module, plant)
    sidecar = folder / aot.SIDECAR
    if record == "matching" and plant in ("garbage", "empty", "truncated"):
        kernel_files.write_record(str(folder), str(module), aot.cache_key())
    elif record == "garbage":
        sidecar.write_bytes(os.urandom(50))
    elif record == "deep":
        sidecar.write_text("{\"a\":" * 2000)
    elif record == "fifo":
        os.mkfifo(sidecar)
    saved = {k: os.environ.get(k) for k in ("SIZECONTROL_AOT", "SIZECONTROL_KERNELS")}
    state, warned_before = aot._state, aot._warned
    build = aot.build
    os.environ.update(SIZECONTROL_AOT="1", SIZECONTROL_KERNELS=str(base))
    aot._state, aot._warned = {"module": None, "loaded_key": None, "reason": ""}, set()
    aot.build = lambda *a, **k: (_ for _ in ()).throw(RuntimeError("no C compiler"))
    try:
        start = time.monotonic()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            found = aot.kernels("auto")
        assert time.monotonic() - start < 5.0
        assert found.source == "jit"
    finally:
        aot.build, aot._state, aot._warned = build, state, warned_before
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        os.chmod(base, 0o700)
