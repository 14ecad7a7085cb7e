"""Bad, extreme and faulty input: refused before any work with one line naming the argument, or
computed correctly. One test (or one parametrised group) per defect of the input audit; the
comments give the behaviour before the fix."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from analysis.cli import main
from analysis.phase.boundary import BoundaryProblem, find_boundary
from analysis.phase.sweep import boundary_sweep
from analysis.reduced.model import ReducedModel
from analysis.reduced.regions import regions
from analysis.runtime.cache import CacheWarning, ResultCache
from spheroid.model.discretization import Grid
from spheroid.integrate.outcome import OutcomeOptions, classify_state
from spheroid.model.parameters import SpheroidParameters
from spheroid.solver import simulate
from symbolic.errors import KAPPA_MAX_FULL, KAPPA_MAX_REDUCED, N_MAX, VALID_RANGES, ParameterError

REPO = Path(__file__).resolve().parents[1]


def run_cli(capsys, *argv):
    """``(status, stdout, stderr)`` of ``sizecontrol argv``, timed: a refusal must be instant."""
    start = time.perf_counter()
    status = main(list(argv))
    seconds = time.perf_counter() - start
    out, err = capsys.readouterr()
    return status, out, err, seconds


def refused(capsys, *argv, name, seconds=2.0):
    """Assert exit 2, one stderr line naming ``name``, no stdout, within ``seconds``. A name in
    backticks is the argument: the line names it so, or by its flag (``argument --name:``, as
    the flags made from the parameters' fields are checked while parsing)."""
    status, out, err, took = run_cli(capsys, *argv)
    assert status == 2, (argv, status, err)
    assert err.count("\n") == 1 and err.startswith("error: "), err
    flag = "argument --" + name.strip("`").replace("_", "-") + ":"
    assert name in err or (name.startswith("`") and flag in err), (name, err)
    assert "internal error" not in err and "Traceback" not in err
    assert out == ""
    assert took < seconds, (argv, took)
    return err


# -- 1. grid size: refused before allocating -----------------------------------------------------
# before: simulate --n 1000000000 allocated until killed; --n 99999999999999999999 internal error

@pytest.mark.parametrize("argv", [
    ("simulate", "--n", "1000000000"),
    ("simulate", "--n", "99999999999999999999"),
    ("boundary", "--sigma", "0", "--chi", "2", "--n", "1000000000"),
    ("boundary", "--sigma", "0", "--chi", "2", "--n", "1000000000", "--method", "continuation"),
])
def test_grid_size_is_bounded_on_the_command_line(capsys, argv):
    refused(capsys, *argv, name="--n")


def test_grid_size_is_bounded_in_the_api():
    assert VALID_RANGES["n"] == (8, N_MAX)
    for make in (lambda: Grid(N_MAX + 1), lambda: BoundaryProblem.of(chi=1.0, sigma=0.0, n=10**12),
                 lambda: simulate(n=10**11)):
        with pytest.raises(ParameterError, match="`n` must be <= 20000"):
            make()


# -- 2. kappa: computed correctly inside the documented range, refused beyond ----------------------
# before: regions --kappa 1e16 gave c_hat = +1.5, fixed-points --kappa 1e20 said "unbounded",
# simulate --kappa 1e10 ran for more than 400 s

def test_reduced_c_hat_is_correct_up_to_the_kappa_bound():
    # large kappa: a^3 - 1 ~ p/kappa, and c_hat = p + p^2/(2 kappa) + O(kappa^-2) (sphere)
    model = ReducedModel("sphere", kappa=KAPPA_MAX_REDUCED, load=-1.0)
    assert model.c_hat == pytest.approx(-1.0 + 0.5 / KAPPA_MAX_REDUCED, abs=1e-10)
    for model_name in ("sphere", "bar"):
        with pytest.raises(ParameterError, match="`kappa` must be <= 1e\\+06"):
            ReducedModel(model_name, kappa=10 * KAPPA_MAX_REDUCED, load=-1.0)


@pytest.mark.parametrize("argv, name", [
    (("regions", "--chi", "0", "--load=-1", "--kappa", "1e16"), "`kappa`"),
    (("fixed-points", "--chi", "1", "--mu", "0", "--kappa", "1e20"), "`kappa`"),
    (("simulate", "--n", "16", "--kappa", "1e10"), "`kappa`"),
    (("simulate", "--n", "16", "--kappa", "1e5"), "`kappa`"),
])
def test_large_kappa_is_refused(capsys, argv, name):
    refused(capsys, *argv, name=name)


def test_full_model_kappa_bound():
    assert VALID_RANGES["kappa"] == (0.0, KAPPA_MAX_FULL)
    SpheroidParameters(kappa=KAPPA_MAX_FULL)
    with pytest.raises(ParameterError, match="`kappa`"):
        SpheroidParameters(kappa=2 * KAPPA_MAX_FULL)


# -- 3. bisection stops at float resolution -------------------------------------------------------
# before: boundary --sigma 0 --chi 2 --n 12 --tol 1e-300 never ended

def test_tol_below_the_float_resolution_is_refused(capsys):
    refused(capsys, "boundary", "--sigma", "0", "--chi", "2", "--n", "12", "--tol", "1e-300",
            name="`tol`")


@pytest.mark.parametrize("strategy", ["bisection", "secant"])
def test_bisection_stops_when_the_midpoint_is_an_end(monkeypatch, strategy):
    """Near mu* = 5e5 neighbouring floats are 1.2e-10 apart: a bracket of tol = 1e-12 cannot be
    reached, and the bisection must stop at two neighbouring floats (it looped for ever)."""
    import analysis.phase.boundary as boundary
    from analysis.phase.boundary import RunRecord

    problem = BoundaryProblem.of(chi=1e6, sigma=0.0, n=12)
    edge = problem.analytic()[1] + 0.123  # a fake outcome, no simulation: unbounded above edge
    calls = []

    def fake(problem, mu, cache=None):
        calls.append(mu)
        assert len(calls) < 500, "the bisection does not stop"
        return RunRecord(mu=float(mu), outcome="unbounded" if mu >= edge else "size_control",
                         t_final=1.0, t_end=1.0, reason="", volume_ratio=1.0,
                         resorbed_fraction=0.0, resorbed_region="none", seconds=0.0)

    monkeypatch.setattr(boundary, "classify", fake)
    point = find_boundary(problem, "unbounded", tol=1e-12, strategy=strategy)
    lo, hi = point.bracket
    assert lo < edge <= hi and np.nextafter(lo, math.inf) == hi
    assert len(calls) < 100


# -- 4. tiny g0: every cell resorbed is collapse --------------------------------------------------
# before: simulate --n 16 --g0 1e-9 (to 1e-30) said size_control at t = 1e-06

@pytest.mark.parametrize("g0", ["1e-8", "1e-9", "1e-12", "1e-30"])
def test_tiny_g0_collapses(capsys, g0):
    status, out, err, _ = run_cli(capsys, "simulate", "--n", "16", "--g0", g0, "--json")
    assert status == 0
    payload = json.loads(out)
    assert payload["outcome"] == "collapse" and payload["resorbed_cells"] == 16


def test_a_damped_cell_below_the_floor_is_resorbed():
    log_g = np.full(8, math.log(1e-10))
    zero = np.zeros((2, 8))
    verdict = classify_state(1e-10, zero, log_g, zero - 1.0, OutcomeOptions())
    assert verdict.outcome == "collapse" and verdict.resorbed.all()


def test_a_steady_body_of_dead_cells_is_a_collapse():
    """Every cell below the resorbed size, two of them creeping up slower than the steady test
    sees (volume rate 3e-7 >= steady_rate / 10, so not "not growing"): before, the steady test
    called this size control at a volume of 1e-10 V0; a living cell keeps it size control."""
    n = 8
    log_g = np.full(n, math.log(1e-8))
    rates = np.zeros((2, n))
    rates[:, 2:4] = 1e-7  # d log|G|/dt = 3e-7: below steady_rate, above zero
    options = OutcomeOptions(steady_rate=1e-7 * 2.5)
    verdict = classify_state(1e-10, rates, log_g, rates - 1.0, options)
    assert verdict.outcome == "collapse" and verdict.resorbed.all()
    assert "every cell below" in verdict.reason
    log_g[5] = 0.0  # one living cell: a (partially resorbed) size-controlled body
    verdict = classify_state(1e-3, rates, log_g, rates - 1.0, options)
    assert verdict.outcome == "size_control" and not verdict.resorbed[5]


# -- 5. SIGINT --------------------------------------------------------------------------------------
# before: exit after 120 s (signal to the process) or 31 s (to the group), 44 lines of tracebacks

@pytest.mark.parametrize("to_group", [True, False])
def test_sigint_stops_a_parallel_sweep_at_once(tmp_path, to_group):
    cache = tmp_path / "cache"
    process = subprocess.Popen(
        [sys.executable, "-m", "analysis.cli", "boundary", "--sigma", "0.15", "--chi", "2", "4",
         "6", "8", "--n", "1000", "--accuracy", "accurate", "--jobs", "2", "--cache-dir",
         str(cache), "--json"],  # minutes of work
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO,
        start_new_session=True,
        # SIGINT as a terminal delivers it: a test run started in the background of a
        # non-interactive shell inherits SIGINT ignored, and so would the command
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.perf_counter() + 20.0
    while time.perf_counter() < deadline:  # until both workers are started
        listing = subprocess.run(["ps", "-ww", "-o", "args=", "-g", str(process.pid)],
                                 capture_output=True, text=True).stdout
        if listing.count("spawn_main") >= 2:
            break
        time.sleep(0.2)
    time.sleep(1.0)  # and busy
    assert process.poll() is None
    start = time.perf_counter()
    if to_group:
        os.killpg(process.pid, signal.SIGINT)
    else:
        process.send_signal(signal.SIGINT)
    try:
        out, err = process.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        raise
    assert time.perf_counter() - start < 2.0
    assert process.returncode == 130
    lines = [line for line in err.splitlines() if line.strip() and not line.startswith("[")]
    assert lines == ["error: interrupted"], err
    assert json.loads(out) == {"error": "interrupted", "argument": None}
    time.sleep(0.3)
    listing = subprocess.run(["ps", "-ww", "-o", "stat=,args=", "-g", str(process.pid)],
                             capture_output=True, text=True).stdout.splitlines()
    workers = [line for line in listing if "spawn_main" in line and not line.startswith("Z")]
    assert workers == []  # no worker left running
    # the cache holds complete entries only: every entry reads back, none is rejected
    reader = ResultCache(cache)
    entries = [p for p in cache.rglob("*.json")] if cache.exists() else []
    for path in entries:
        json.loads(path.read_text())
    assert reader.rejected == 0


# -- 6. output paths checked first -----------------------------------------------------------------
# before: checked after the work: internal error, rc 1; --plot <dir> wrote <dir>.png

@pytest.mark.parametrize("argv", [
    ("simulate", "--plot", "/proc/x.png"),
    ("simulate", "--plot", "{tmp}/missing/x.png"),
    ("simulate", "--plot", "{tmp}/x.xyz"),
    ("simulate", "--plot", "{tmp}"),
    ("boundary", "--sigma", "0", "--chi", "1", "--plot", "/proc/x.png"),
    ("figures", "--out", "{tmp}/a-file"),
    ("diagrams", "--out", "/proc/x"),
    ("stability-map", "--out", "/proc/x.md"),
    ("tradeoff", "--quick", "--checkpoint", "/proc/x.jsonl"),
    ("tradeoff", "--quick", "--save", "{tmp}/x.txt"),
])
def test_output_paths_are_checked_before_any_work(capsys, tmp_path, argv):
    (tmp_path / "a-file").write_text("x")
    argv = [a.format(tmp=tmp_path) for a in argv]
    flag = next(a for a in argv if a in ("--plot", "--out", "--checkpoint", "--save"))
    refused(capsys, *argv, name=flag, seconds=1.0)
    assert not (tmp_path.parent / f"{tmp_path.name}.png").exists()


# -- 7. negative numbers in any notation -----------------------------------------------------------
# before: "expected one argument"

@pytest.mark.parametrize("argv, expected", [
    (("regions", "--chi", "1", "--load", "-1e0", "--json"), {"rows"}),
    (("regions", "--chi", "1", "2", "--kappa", "1", "--load", "-.5", "--json"), {"rows"}),
    (("fixed-points", "--chi", "1", "--mu", "-1e-3", "--json"), {"regime"}),
])
def test_negative_numbers_in_exponent_form_are_values(capsys, argv, expected):
    status, out, err, _ = run_cli(capsys, *argv)
    assert status == 0, err
    assert expected <= set(json.loads(out))


def test_negative_infinity_is_a_value_and_refused_by_name(capsys):
    refused(capsys, "regions", "--chi", "-inf", name="`chi`")
    refused(capsys, "simulate", "--mu", "-1e300", name="`mu`")


# -- 8. named errors instead of "internal error" ---------------------------------------------------

@pytest.mark.parametrize("argv, name", [
    (("simulate", "--seed=-3"), "`seed`"),
    (("simulate", "--n", "99999999999999999999"), "--n"),
    (("bench", "reduced", "--repeat", "0"), "--repeat"),
    (("regions", "--chi", "1", "--load", "1e300"), "`load`"),
    (("tradeoff", "--jobs", "0"), "--jobs"),
])
def test_bad_values_are_named(capsys, argv, name):
    refused(capsys, *argv, name=name)


@pytest.mark.parametrize("content", ['{"grid": NaN, "rows": []}', '{"bad": 1}', "[1, 2]",
                                     "garbage", ""])
def test_tradeoff_from_json_refuses_what_is_not_a_payload(capsys, tmp_path, content):
    path = tmp_path / "payload.json"
    path.write_text(content)
    refused(capsys, "tradeoff", "--from-json", str(path), name="`from_json`")
    # with --json the refusal is one JSON object, not the echo of the file with status 0
    status, out, err, _ = run_cli(capsys, "tradeoff", "--from-json", str(path), "--json")
    assert status == 2 and json.loads(out)["argument"] == "from_json"


def test_tradeoff_refuses_a_garbage_checkpoint_before_work(capsys, tmp_path):
    path = tmp_path / "c.jsonl"
    path.write_text("not json\n")
    refused(capsys, "tradeoff", "--quick", "--checkpoint", str(path), name="`checkpoint`")
    path.write_text('{"workload": "fig6"}\n')
    refused(capsys, "tradeoff", "--quick", "--checkpoint", str(path), name="`checkpoint`")


# -- 9. tol names tol; ignored flags; warnings; read-only cache; kappa = 0 ------------------------

def test_tol_nan_names_tol(capsys):
    # before: the error named `key` (the cache key)
    refused(capsys, "boundary", "--sigma", "0", "--chi", "1", "--tol", "nan", name="`tol`")


@pytest.mark.parametrize("flags, name", [(("--survival",), "--survival"),
                                         (("--plot", "c.png"), "--plot"),
                                         (("--tol", "1e-3"), "--tol")])
def test_flags_ignored_by_continuation_are_an_error(capsys, flags, name):
    # before: silently ignored
    refused(capsys, "boundary", "--sigma", "0", "--chi", "1", "--method", "continuation", *flags,
            name=name)


@pytest.mark.parametrize("argv, name", [
    (("regions", "--chi", "1", "--kappa", "1e300"), "`kappa`"),
    (("fixed-points", "--chi", "1e300", "--mu", "1"), "`chi`"),
    (("simulate", "--atol", "1e-300"), "`atol`"),
])
def test_inputs_that_raised_runtime_warnings_are_refused(capsys, argv, name):
    # before: RuntimeWarnings on stderr (and for --load 1e300 an internal error)
    err = refused(capsys, *argv, name=name)
    assert "RuntimeWarning" not in err


def test_an_unwritable_cache_folder_warns_once(tmp_path, monkeypatch):
    """A cache folder that cannot be created (its parent is a file: unwritable for every user,
    root included, unlike a chmod'ed folder) warns once, however many cache objects use it."""
    import analysis.runtime.cache as cache_module

    monkeypatch.setattr(cache_module, "_WARNED_ROOTS", set())
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    with pytest.warns(CacheWarning) as caught:
        for _ in range(3):  # a sweep opens one cache object per task
            cache = ResultCache(blocker / "cache")
            cache.put("kind", {"x": 1}, {"y": 2})
    assert len([w for w in caught if issubclass(w.category, CacheWarning)]) == 1


def test_a_failed_cache_write_warns_once_per_directory(tmp_path, monkeypatch):
    """The same through a failing write (works as root, too)."""
    import analysis.runtime.cache as cache_module

    from symbolic.errors import OutputError

    def fail(path, data):  # what the atomic writer raises when the folder refuses the file
        raise OutputError(f"cannot write {path} (Permission denied)")

    monkeypatch.setattr(cache_module, "write_bytes", fail)
    monkeypatch.setattr(cache_module, "_WARNED_ROOTS", set())
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for i in range(3):
            ResultCache(tmp_path).get_or_compute("kind", {"x": i}, lambda: {"y": 1})
    assert len([w for w in caught if issubclass(w.category, CacheWarning)]) == 1


def test_kappa_zero_is_accepted_by_the_reduced_and_the_full_model(capsys):
    # before: regions --kappa 0 worked where simulate --kappa 0 refused
    status, _, err, _ = run_cli(capsys, "regions", "--chi", "1", "--kappa", "0", "--load", "-1")
    assert status == 0, err
    status, out, err, _ = run_cli(capsys, "simulate", "--kappa", "0", "--n", "8", "--json")
    assert status == 0, err
    assert json.loads(out)["outcome"] == "size_control"


# -- 10. Python API errors are ParameterError naming the argument ---------------------------------

_PROBLEM = BoundaryProblem.of(chi=1.0, sigma=0.0, n=8)


@pytest.mark.parametrize("name, call", [
    ("seed", lambda: simulate(seed=-1, n=8)),
    ("seed", lambda: simulate(seed=1.5, n=8)),
    ("seed", lambda: simulate(seed="a", n=8)),
    ("y0", lambda: simulate(y0="abc", n=8)),
    ("outcome", lambda: simulate(outcome="x", n=8)),
    ("mu", lambda: SpheroidParameters(mu=10**400)),
    ("model", lambda: regions("bar", [1])),
    ("problem", lambda: find_boundary(None, "collapse")),
    ("cache", lambda: boundary_sweep(_PROBLEM, [1.0], cache="/path")),
    ("executor", lambda: boundary_sweep(_PROBLEM, [1.0], executor="x")),
    ("chi", lambda: boundary_sweep(_PROBLEM, chi="abc")),
    ("chi", lambda: boundary_sweep(_PROBLEM, chi=[[1.0, 2.0]])),
    ("chi", lambda: boundary_sweep(_PROBLEM, chi=None)),
    ("chi", lambda: boundary_sweep(_PROBLEM, chi=[])),
    ("max_bracket_steps", lambda: find_boundary(_PROBLEM, "collapse", max_bracket_steps=-1)),
    ("rtol", lambda: BoundaryProblem.of(chi=1.0, sigma=0.0, rtol=2)),
    ("core_radius", lambda: BoundaryProblem.of(chi=1.0, sigma=0.0, core_radius=2)),
    ("outcome", lambda: BoundaryProblem.of(chi=1.0, sigma=0.0, outcome="x")),
])
def test_api_errors_name_the_argument(name, call):
    with pytest.raises(ParameterError, match=f"`{name}`") as caught:
        call()
    assert "nan" not in str(caught.value)  # chi=None was reported as "got nan"


# -- 11. --json errors are one JSON object ---------------------------------------------------------
# before: nothing on stdout

@pytest.mark.parametrize("argv, status, argument", [
    (("simulate", "--seed", "-1", "--json"), 2, "seed"),
    (("regions", "--chi", "1", "--kappa", "1e300", "--json"), 2, "kappa"),
    (("simulate", "--n", "3", "--json"), 2, "n"),
    (("regions", "--json"), 2, "chi"),
    (("boundary", "--sigma", "0", "--chi", "1", "--plot", "/proc/x.png", "--json"), 2, "plot"),
])
def test_json_errors_are_one_object(capsys, argv, status, argument):
    code, out, err, _ = run_cli(capsys, *argv)
    assert code == status
    assert out.count("\n") == 1
    payload = json.loads(out)
    assert set(payload) == {"error", "argument"} and payload["argument"] == argument
    assert err == f"error: {payload['error']}\n"


# -- results out: save and load ---------------------------------------------------------------------

def test_a_saved_run_loads_back_identical(tmp_path, capsys):
    """The Fig. 6 scenario (the CLI's default parameters), saved by ``simulate --save``."""
    from spheroid.results.run import SpheroidRun
    from spheroid.model.scenarios import FIG6

    path = tmp_path / "run.npz"
    status, out, err, _ = run_cli(capsys, "simulate", "--n", "12", "--t-end", "2",
                                  "--noise", "0.1", "--seed", "3", "--save", str(path), "--json")
    assert status == 0, err
    assert json.loads(out)["save"] == str(path)
    run = simulate(FIG6.params, n=12, t_end=2.0, noise=0.1, seed=3)
    loaded = SpheroidRun.load(path)
    assert loaded.params == FIG6.params
    assert (loaded.status, loaded.t_final) == (run.status, run.t_final)
    for name in ("t", "y", "z"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(run, name))
    assert (loaded.params, loaded.grid.n, loaded.outcome, loaded.reason) == \
        (run.params, run.grid.n, run.outcome, run.reason)
    assert loaded.volume0 == run.volume0 and loaded.outcome_options == run.outcome_options
    assert loaded.stats.steps == run.stats.steps  # the CLI's run: same work, other seconds
    again = SpheroidRun.load(run.save(tmp_path / "again.npz"))
    assert again.stats == run.stats


def test_load_refuses_what_is_not_a_run(tmp_path):
    from spheroid.results.run import SpheroidRun

    path = tmp_path / "x.npz"
    np.savez(path, t=np.zeros(2))
    with pytest.raises(ParameterError, match="`path`"):
        SpheroidRun.load(path)
    with pytest.raises(ParameterError, match="`path`"):
        SpheroidRun.load(tmp_path / "x.txt")


def test_simulate_save_path_is_checked_first(capsys):
    refused(capsys, "simulate", "--save", "/proc/run.npz", name="--save")
    refused(capsys, "simulate", "--save", "run.txt", name="--save")


def test_the_command_line_names_the_workers_interrupt_variable():
    """The command line spells the variable without importing analysis.runtime (start-up)."""
    import analysis.cli
    from analysis.runtime.parallel import IGNORE_INTERRUPT_VARIABLE

    assert analysis.cli._IGNORE_INTERRUPT_VARIABLE == IGNORE_INTERRUPT_VARIABLE
