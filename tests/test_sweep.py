"""parallel_map: the same results in the same order, whatever runs the work; run_with_time_limits:
every task gets an outcome, and a task over its time limit is stopped."""

import multiprocessing
import threading
import time
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import pytest

from analysis.runtime.parallel import parallel_map, run_with_time_limits
from symbolic.errors import ParameterError

ITEMS = list(range(16))


def scrambled_square(x):
    """A pure function whose calls finish out of order (later items are often quicker)."""
    time.sleep(0.002 * ((7 * x) % 5))
    return {"x": x, "square": x * x, "third": x / 3}


def fail_on_three(x):
    if x == 3:
        raise ValueError(f"bad item {x}")
    return x


EXPECTED = [{"x": x, "square": x * x, "third": x / 3} for x in ITEMS]


@pytest.fixture(scope="module")
def process_pool():
    with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as pool:
        yield pool


def run_in(mode, fn, items, process_pool, **kwargs):
    if mode == "serial":
        return parallel_map(fn, items, **kwargs)
    if mode == "threads":
        with ThreadPoolExecutor(max_workers=4) as pool:
            return parallel_map(fn, items, executor=pool, **kwargs)
    if mode == "processes":
        return parallel_map(fn, items, executor=process_pool, **kwargs)
    if mode == "jobs=2":
        return parallel_map(fn, items, jobs=2, **kwargs)
    raise AssertionError(mode)


MODES = ["serial", "threads", "processes", "jobs=2"]


@pytest.mark.parametrize("mode", MODES)
def test_results_are_identical_and_in_input_order(mode, process_pool):
    assert run_in(mode, scrambled_square, ITEMS, process_pool) == EXPECTED


@pytest.mark.parametrize("mode", MODES)
def test_exception_in_fn_propagates(mode, process_pool):
    with pytest.raises(ValueError, match="bad item 3"):
        run_in(mode, fail_on_three, ITEMS, process_pool)


def test_pending_items_are_cancelled_after_a_failure():
    started = []
    lock = threading.Lock()

    def slow_or_failing(x):
        with lock:
            started.append(x)
        if x == 0:
            raise RuntimeError("first item fails")
        time.sleep(0.01)
        return x

    with ThreadPoolExecutor(max_workers=1) as pool, \
            pytest.raises(RuntimeError, match="first item fails"):
        parallel_map(slow_or_failing, range(100), executor=pool)
    assert len(started) < 10


def test_given_executor_is_not_shut_down():
    with ThreadPoolExecutor(max_workers=2) as pool:
        assert parallel_map(abs, [-1, -2], executor=pool) == [1, 2]
        assert pool.submit(abs, -3).result() == 3


def test_accepts_any_iterable_and_empty_input():
    assert parallel_map(abs, (x for x in [-1, 2, -3])) == [1, 2, 3]
    assert parallel_map(abs, []) == []
    assert parallel_map(abs, [], jobs=2) == []


@pytest.mark.parametrize("jobs", [0, -1, 1.5, True, "2", None])
def test_jobs_must_be_a_positive_integer(jobs):
    with pytest.raises(ParameterError, match="`jobs`"):
        parallel_map(abs, [1], jobs=jobs)


def test_jobs_cannot_be_combined_with_an_executor():
    with ThreadPoolExecutor(max_workers=1) as pool, \
            pytest.raises(ParameterError, match="`jobs` must be 1 when an `executor`"):
        parallel_map(abs, [1], executor=pool, jobs=2)


def test_fn_must_be_callable():
    with pytest.raises(ParameterError, match="`fn`"):
        parallel_map(42, [1])


@pytest.fixture
def terminal(monkeypatch):
    """stderr taken for a terminal (capsys's is not one), outside pytest (bars are silent
    under pytest)."""
    import spheroid.integrate.progress

    monkeypatch.setattr(spheroid.integrate.progress, "_stderr_is_terminal", lambda: True)
    monkeypatch.setattr(spheroid.integrate.progress, "_silenced", lambda: False)


@pytest.mark.parametrize("mode", ["serial", "threads"])
def test_progress_bar_goes_to_stderr_with_rate_and_eta(mode, capsys, process_pool, terminal):
    assert run_in(mode, abs, [-1, -2, -3], process_pool, progress=True, label="sweep") == [1, 2, 3]
    out, err = capsys.readouterr()
    assert out == ""
    assert err.endswith("\n") and err.count("\n") == 1
    final = err.rstrip("\n").split("\r")[-1]
    assert final.startswith("sweep: 100%") and " 3/3 [" in final and "it/s]" in final
    assert "<" in final  # elapsed<remaining


def test_progress_bar_is_closed_after_a_failure(capsys, terminal):
    with pytest.raises(ValueError):
        parallel_map(fail_on_three, ITEMS, progress=True)
    err = capsys.readouterr().err
    assert err.endswith("\n") and " 3/16 [" in err  # items 0, 1, 2 finished


def test_progress_is_silent_when_stderr_is_not_a_terminal(capsys):
    parallel_map(abs, [-1, -2], progress=True, label="sweep")
    from spheroid.solver import simulate

    simulate(n=8, t_end=0.5, progress=True)
    assert capsys.readouterr() == ("", "")


def test_a_run_draws_its_progress_in_time(capsys, terminal):
    from spheroid.solver import simulate

    simulate(n=8, t_end=0.5, progress=True)
    final = capsys.readouterr().err.rstrip("\n").split("\r")[-1]
    assert final.startswith("100%") and "0.5/0.5" in final and "t/s]" in final


@pytest.mark.parametrize("mode", ["serial", "threads"])
def test_no_output_without_progress(mode, capsys, process_pool):
    run_in(mode, abs, [-1, -2, -3], process_pool, label="sweep")
    assert capsys.readouterr() == ("", "")


@pytest.fixture(scope="module")
def dask_client():
    """A LocalCluster of 2 worker processes, one thread each (the ``dask`` extra, in ``test``)."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, \
            distributed.Client(cluster, set_as_default=False) as client:
        yield client


def test_dask_client_is_taken_as_executor_or_jobs(dask_client):
    """A Client itself, not only ``client.get_executor()``: same results, same order, and the
    first exception of ``fn`` arrives."""
    assert parallel_map(scrambled_square, ITEMS, executor=dask_client) == EXPECTED
    assert parallel_map(scrambled_square, ITEMS, jobs=dask_client) == EXPECTED
    assert parallel_map(scrambled_square, ITEMS,
                        executor=dask_client.get_executor()) == EXPECTED
    with pytest.raises(ValueError, match="bad item 3"):
        parallel_map(fail_on_three, ITEMS, executor=dask_client)
    with pytest.raises(ParameterError, match="`jobs` must be 1"):
        parallel_map(abs, [1], executor=dask_client, jobs=2)


def test_boundary_sweep_on_a_local_cluster_equals_the_serial_run(dask_client):
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.sweep import boundary_sweep

    problem = BoundaryProblem.of(chi=0.0, sigma=0.0, n=8)
    serial = boundary_sweep(problem, [0.5, 2.0], tol=1e-2, chain=1, strategy="secant")
    remote = boundary_sweep(problem, [0.5, 2.0], tol=1e-2, chain=1, executor=dask_client,
                            strategy="secant")

    def strip(rows):  # wall times differ; everything else is identical
        return [{k: v for k, v in row.items() if k != "seconds"} for row in rows]

    assert strip(remote.rows()) == strip(serial.rows())


def test_executor_without_submit_is_refused():
    from analysis.phase.boundary import BoundaryProblem
    from analysis.phase.sweep import boundary_sweep

    with pytest.raises(ParameterError, match="`executor` must be"):
        boundary_sweep(BoundaryProblem.of(chi=1.0, sigma=0.0, n=8), [1.0], executor="x")


def test_an_unguarded_script_gets_one_clear_error(tmp_path):
    """Spawned workers import the main module: a script without the ``__main__`` guard kills
    them, and the pool's death is reported with what to do."""
    import subprocess
    import sys

    script = tmp_path / "unguarded.py"
    script.write_text("from analysis.runtime.parallel import parallel_map\n"
                      "parallel_map(abs, [-1, -2, 3], jobs=2)\n")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode != 0
    # the error is the traceback's last line; under load the resource tracker may add a warning
    # about the dead pool's semaphores after it
    errors = [line for line in done.stderr.splitlines()
              if line.startswith("symbolic.errors.SolverError")]
    assert len(errors) == 1 and "__main__" in errors[0]


def timed_task(task, report):
    """``("sleep", s)`` reports a partial result, then sleeps; ``("fail", _)`` raises;
    ``("threads", _)`` returns the BLAS thread setting the worker sees."""
    import os

    kind, value = task
    if kind == "fail":
        raise ValueError(f"bad task {value}")
    if kind == "threads":
        return os.environ.get("OPENBLAS_NUM_THREADS")
    report(f"started {value}")
    time.sleep(value)
    return value


@pytest.mark.parametrize("jobs", [1, 2])
def test_time_limited_tasks_are_stopped_and_reported(jobs):
    tasks = [("sleep", 0.0), ("sleep", 60.0), ("fail", 3), ("threads", None), ("sleep", 0.1)]
    seen = []
    start = time.perf_counter()
    outcomes = run_with_time_limits(timed_task, tasks, jobs=jobs,
                                    time_limit=lambda task: 1.0 if task[1] == 60.0 else 30.0,
                                    on_outcome=lambda task, outcome: seen.append(task))
    assert time.perf_counter() - start < 30  # the 60 s task did not run to its end
    assert [task for task, _ in outcomes] == tasks  # in the order taken
    assert sorted(seen) == sorted(tasks)
    status = {task: outcome for task, outcome in outcomes}
    assert status[("sleep", 0.0)].status == "done" and status[("sleep", 0.0)].result == 0.0
    stopped = status[("sleep", 60.0)]
    assert stopped.status == "timeout" and stopped.message == "stopped at the time limit 1 s"
    assert stopped.result == "started 60.0" and 1.0 <= stopped.seconds < 10.0
    failed = status[("fail", 3)]
    assert failed.status == "error" and failed.message == "ValueError: bad task 3"
    assert status[("threads", None)].result == "1"  # single-threaded BLAS in the workers
    assert status[("sleep", 0.1)].status == "done"  # the replaced worker goes on


def test_time_limited_tasks_are_read_lazily_and_may_be_skipped():
    """The next task is taken after the outcomes before it are known: a generator can skip."""
    stopped = []

    def tasks():
        for value in (60.0, 0.0):
            if stopped:  # the first one was stopped: skip the rest
                return
            yield ("sleep", value)

    outcomes = run_with_time_limits(timed_task, tasks(), time_limit=0.5,
                                    on_outcome=lambda task, o: stopped.append(o.status))
    assert [o.status for _, o in outcomes] == ["timeout"]
    assert run_with_time_limits(timed_task, []) == []
    with pytest.raises(ParameterError, match="`jobs`"):
        run_with_time_limits(timed_task, [("sleep", 0.0)], jobs=0)


def test_cli_scheduler_runs_the_sweep_on_the_cluster(dask_client, capsys):
    import json

    from analysis.cli import main

    argv = ["boundary", "--sigma", "0", "--chi", "2", "--n", "8", "--tol", "1e-2", "--no-cache",
            "--json"]
    assert main(argv) == 0
    local = json.loads(capsys.readouterr().out)
    assert main(argv + ["--scheduler", dask_client.scheduler.address]) == 0
    remote = json.loads(capsys.readouterr().out)
    for row in local["rows"] + remote["rows"]:
        row.pop("seconds")
    assert remote == local


@pytest.mark.parametrize("extra", [["--scheduler", "nonsense://x"],
                                   ["--scheduler", "tcp://127.0.0.1:8786", "--jobs", "2"]])
def test_cli_scheduler_errors_name_the_argument(extra, capsys):
    from analysis.cli import main

    assert main(["boundary", "--sigma", "0", "--chi", "2", "--n", "8", *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "scheduler" in err[0]
