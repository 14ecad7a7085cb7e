"""Where the project starts worker processes: a parallel map, and tasks under time limits.

:func:`parallel_map`
    ``[fn(item) for item in items]`` serially or in parallel, results in input order. It accepts
    any :class:`concurrent.futures.Executor` (a thread or process pool), a ``dask.distributed``
    ``Client`` (as ``executor`` or as ``jobs``), or creates a process pool itself for
    ``jobs > 1``, so a sweep gives the same list serially and in parallel. The sweeps of the
    analysis (boundaries, stability maps, continuation) use it.
:func:`run_with_time_limits`
    tasks in fresh worker processes, each warmed up before it is timed, with single-threaded
    BLAS and a time limit per task; a task over its limit is stopped (its worker is ended and
    replaced) and reported as a :class:`TaskOutcome`, as is an exception. The measurements of
    :mod:`analysis.studies.tradeoff` use it.

The workers of both never outlive the process that started them (:func:`die_with_parent`).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from multiprocessing.connection import wait as connection_wait
from typing import Any, TypeVar

from spheroid.integrate.progress import ProgressBar, progress_bar
from symbolic.errors import ParameterError, SolverError, check_int

__all__ = ["TaskOutcome", "parallel_map", "resolve_workers", "is_dask_client",
           "connect_scheduler", "run_with_time_limits", "process_pool", "start_worker",
           "die_with_parent"]

T = TypeVar("T")
R = TypeVar("R")

def is_dask_client(obj) -> bool:
    """Whether ``obj`` is a ``dask.distributed`` ``Client`` (checked without importing dask)."""
    return any(cls.__module__.split(".")[0] == "distributed" and cls.__name__ == "Client"
               for cls in type(obj).__mro__)


def resolve_workers(jobs, executor) -> tuple[int, Executor | None]:
    """``(jobs, executor)`` as :func:`parallel_map` uses them.

    A ``dask.distributed`` ``Client`` given as ``jobs`` or as ``executor`` becomes its
    :class:`concurrent.futures.Executor` (``client.get_executor()``, whose futures
    :func:`concurrent.futures.wait` understands; the client's own futures it does not), with
    ``jobs = 1``.

    Raises
    ------
    ParameterError
        if ``jobs`` is neither a client nor an integer >= 1, if ``jobs`` is not 1 while an
        ``executor`` is given, or if ``executor`` has no ``submit`` method.
    """
    if is_dask_client(jobs):
        if executor is not None:
            raise ParameterError("`jobs` must be 1 when an `executor` is given (the executor "
                                 "sets the number of workers), got a dask Client")
        jobs, executor = 1, jobs
    jobs = check_int("jobs", jobs, lower=1)
    if executor is not None and jobs != 1:
        raise ParameterError(f"`jobs` must be 1 when an `executor` is given (the executor sets "
                             f"the number of workers), got {jobs}")
    if is_dask_client(executor):
        executor = executor.get_executor()
    elif executor is not None and not callable(getattr(executor, "submit", None)):
        raise ParameterError(f"`executor` must be a concurrent.futures.Executor or a "
                             f"dask.distributed Client, got {executor!r}")
    return jobs, executor


def connect_scheduler(address: str):
    """A ``dask.distributed`` ``Client`` connected to the scheduler at ``address``.

    Raises
    ------
    ParameterError
        naming ``scheduler`` if dask.distributed is not installed (the ``dask`` extra) or the
        scheduler does not answer within 10 s.
    """
    try:
        import distributed
    except ImportError:
        raise ParameterError("`scheduler` needs dask.distributed: pip install "
                             "'sizecontrol[dask]'") from None
    try:
        # not the default client: dask code run later in this process (an xarray write, say)
        # must not find a closed one
        return distributed.Client(address, timeout=10, set_as_default=False)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise ParameterError(f"`scheduler`: cannot connect to {address!r} "
                             f"({type(exc).__name__}: {exc})") from None


def parallel_map(fn: Callable[[T], R], items: Iterable[T], *, executor: Executor | None = None,
                 jobs: int = 1, progress: bool = False, label: str = "") -> list[R]:
    """``[fn(item) for item in items]``, computed serially or in parallel, in input order.

    Parameters
    ----------
    fn : function of one item. With a process pool (``jobs > 1``, or a process-based
        ``executor``) it and the items must be picklable: a function defined at the top level of
        an importable module, not a lambda or a closure.
    items : iterable of arguments; it is read to the end before any work starts.
    executor : a :class:`concurrent.futures.Executor` or a ``dask.distributed`` ``Client`` to
        submit to; it is used as is and not shut down. ``None`` means serial in this process for
        ``jobs == 1``, else a new process pool of ``jobs`` workers (started with the "spawn"
        method, the same on every platform) that is shut down at the end.
    jobs : number of worker processes when ``executor`` is None; must be 1 with an executor,
        which has its own number of workers. A ``dask.distributed`` ``Client`` here is taken as
        the ``executor``.
    progress : draw a progress bar on stderr (:mod:`spheroid.integrate.progress`: items done, rate and
        time left), updated as items finish; nothing when stderr is not a terminal.
    label : text shown in the progress bar.

    Returns
    -------
    list
        ``fn(item)`` for every item, in the order of ``items``.

    Raises
    ------
    ParameterError
        if ``jobs`` is not an integer >= 1, or is not 1 while an ``executor`` is given.
    SolverError
        if a worker of the pool made here dies (most often: a script that starts a sweep
        without an ``if __name__ == "__main__":`` guard); the message says what to do.
    Exception
        the first exception raised by ``fn`` (the first to arrive, in parallel), after the items
        not yet started have been cancelled.

    Examples
    --------
    >>> parallel_map(abs, [-2, 1, -3])
    [2, 1, 3]
    """
    jobs, executor = resolve_workers(jobs, executor)
    if not callable(fn):
        raise ParameterError(f"`fn` must be callable, got {fn!r}")
    items = list(items)
    if not items:
        return []
    bar = progress_bar(len(items), label=label, enabled=progress)
    try:
        if executor is None and jobs == 1:
            results = []
            for item in items:
                results.append(fn(item))
                bar.update()
            return results
        if executor is not None:
            return _submit_all(fn, items, executor, bar)
        try:
            with process_pool(jobs) as pool:
                return _submit_all(fn, items, pool, bar)
        except BrokenProcessPool as exc:
            raise SolverError(
                f"a worker process of the pool of {jobs} died ({exc}). Worker processes start "
                "by importing the main module: in a script, put the call under "
                "`if __name__ == \"__main__\":`; a worker killed for memory also ends here; "
                "or run with jobs=1") from exc
    finally:
        bar.close()


def _submit_all(fn, items: list, executor: Executor, bar: ProgressBar) -> list:
    futures = [executor.submit(fn, item) for item in items]
    position = {future: i for i, future in enumerate(futures)}
    try:
        pending = set(futures)
        while pending:
            # FIRST_COMPLETED, not FIRST_EXCEPTION: the latter returns only when every future is
            # done (or one fails), so the progress bar would jump from 0 to the end
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in sorted(done, key=position.__getitem__):
                future.result()  # raises fn's exception, if any
                bar.update()
        return [future.result() for future in futures]
    except BaseException:
        # also on KeyboardInterrupt: do not leave queued work behind on a shared executor
        for future in futures:
            future.cancel()
        raise


#: set (to "1") by a caller that ends its worker processes itself on SIGINT (the command line);
#: inherited by the workers, which then ignore SIGINT: a worker interrupted while it starts or
#: waits for work would print a traceback of its own
IGNORE_INTERRUPT_VARIABLE = "SIZECONTROL_WORKERS_IGNORE_SIGINT"


def process_pool(jobs: int) -> ProcessPoolExecutor:
    """The package's pool of ``jobs`` worker processes: started by ``spawn`` (no state forked
    from the caller), each ignoring SIGINT if asked and ending itself when its parent is gone
    (:func:`start_worker`). Use it as a context manager; :func:`parallel_map` makes one when
    given neither executor nor a single job, and a caller that runs several maps on one pool
    passes it as ``executor``."""
    return ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                               initializer=start_worker)


#: seconds between two checks of a worker that its parent is alive
PARENT_POLL_INTERVAL = 0.5
#: the parent this process watches (set once by die_with_parent)
_watched: dict = {}


def start_worker() -> None:
    """First call of a worker process of this package: ignore SIGINT if asked
    (:func:`ignore_interrupt_if_asked`) and never outlive the parent (:func:`die_with_parent`)."""
    ignore_interrupt_if_asked()
    die_with_parent()


def die_with_parent() -> None:
    """End this worker process as soon as the process that started it is gone, whatever ended
    it (SIGKILL included): at once on Linux (``PR_SET_PDEATHSIG``), and everywhere by a thread
    that compares the parent's pid every :data:`PARENT_POLL_INTERVAL` seconds (a worker
    whose parent died is re-parented, so its ``getppid`` changes)."""
    parent = multiprocessing.parent_process()
    if parent is None or parent.pid is None:
        return
    expected = parent.pid
    if _watched.get("parent") == expected:
        return  # already watching
    _watched["parent"] = expected
    from symbolic.lifetime import watch_parent

    watch_parent(expected, lambda: os._exit(1), signum=signal.SIGKILL, poll=PARENT_POLL_INTERVAL)


def ignore_interrupt_if_asked() -> None:
    """First call of a worker process: ignore SIGINT if :data:`IGNORE_INTERRUPT_VARIABLE` is
    set. Without it the worker keeps Python's default (KeyboardInterrupt ends the running task,
    and the pool reports it)."""
    if (os.environ.get(IGNORE_INTERRUPT_VARIABLE) == "1"
            and threading.current_thread() is threading.main_thread()):
        signal.signal(signal.SIGINT, signal.SIG_IGN)


# ----------------------------------------------------------------------------- time limits
#: the variables that set the thread count of OpenBLAS, OpenMP and MKL
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
#: seconds between two checks of the time limits
POLL_INTERVAL = 0.25


@dataclass(frozen=True)
class TaskOutcome:
    """How one task of :func:`run_with_time_limits` ended.

    Attributes
    ----------
    status : ``"done"`` (``fn`` returned), ``"error"`` (``fn`` raised, or the worker process
        died) or ``"timeout"`` (stopped at its time limit).
    result : the return value of ``fn`` (``"done"``); for ``"timeout"`` the last partial result
        the task reported before it was stopped (None if it reported none); else None.
    message : what went wrong (``"TypeError: ..."``, ``"the worker process died"``,
        ``"stopped at the time limit 2 s"``); empty when done.
    seconds : wall time from handing the task to its worker until the outcome was known.
    """

    status: str
    result: Any = None
    message: str = ""
    seconds: float = 0.0


def run_with_time_limits(fn: Callable, tasks: Iterable, *, jobs: int = 1,
                         time_limit: float | Callable | None = None,
                         warm_up: Callable | None = None, blas_threads: int | None = 1,
                         on_outcome: Callable | None = None) -> list[tuple[Any, TaskOutcome]]:
    """Run ``fn(task, report)`` for every task in worker processes, each under a time limit.

    Where :func:`parallel_map` maps a function and waits for it, this is for measurements:
    each worker is a fresh process (started with "spawn"), warmed up before its first task so
    that the start-up is not timed, and a task over its time limit is stopped by ending its
    worker, which is replaced. Failures never end the run: every task gets a
    :class:`TaskOutcome`.

    Parameters
    ----------
    fn : picklable function (top level of an importable module, or a
        :func:`functools.partial` of one) called in a worker as ``fn(task, report)``.
        ``report(partial)`` sends a partial result to this process at once: if the task is
        stopped later, the last one is its outcome's ``result`` (a measurement keeps its timing
        when a slower second phase runs out of time, say).
    tasks : iterable of picklable tasks, read lazily: the next task is taken only when a
        worker is free, after the outcomes known by then have been passed to ``on_outcome``,
        so a generator may skip tasks according to them.
    jobs : worker processes.
    time_limit : seconds per task, or a function of the task returning seconds (evaluated in
        this process); None: no limit.
    warm_up : picklable function of no arguments that each worker runs once before its first
        task (imports, lazily built kernels); None: nothing.
    blas_threads : threads of OpenBLAS, OpenMP and MKL in each worker (the variables
        :data:`BLAS_THREAD_VARIABLES`), so that concurrent workers do not compete for cores;
        None: inherited.
    on_outcome : optional callable ``on_outcome(task, outcome)`` called in this process as each
        task ends.

    Returns
    -------
    list of ``(task, outcome)``
        in the order the tasks were taken from ``tasks``.

    Raises
    ------
    ParameterError
        if ``jobs`` is not an integer >= 1 or ``blas_threads`` not None or >= 1.
    SolverError
        if a worker process dies before its warm-up has finished (in a script, most often
        the missing ``if __name__ == "__main__":`` guard).

    Examples
    --------
    >>> def square(x, report):  # doctest: +SKIP
    ...     return x * x
    >>> [o.result for _, o in run_with_time_limits(square, [1, 2], time_limit=10)]  # doctest: +SKIP
    [1, 4]
    """
    jobs = check_int("jobs", jobs, lower=1)
    if blas_threads is not None:
        check_int("blas_threads", blas_threads, lower=1)
    limit_of = time_limit if callable(time_limit) else (lambda task: time_limit)
    tasks = iter(tasks)
    taken: list[list] = []  # [task, outcome] in the order taken
    first = next(tasks, _NO_TASK)
    if first is _NO_TASK:
        return []
    backlog = deque([first])

    def take():
        if backlog:
            return backlog.popleft()
        return next(tasks, _NO_TASK)

    def settle(worker: _LimitedWorker, outcome: TaskOutcome) -> None:
        entry = worker.entry
        worker.entry = None
        entry[1] = outcome
        if on_outcome is not None:
            on_outcome(entry[0], outcome)

    context = multiprocessing.get_context("spawn")

    def start() -> _LimitedWorker:
        return _LimitedWorker(context, fn, warm_up, blas_threads)

    workers = [start() for _ in range(jobs)]
    exhausted = False
    try:
        while True:
            for w in workers:
                while w.ready and w.entry is None and not exhausted:
                    task = take()
                    if task is _NO_TASK:
                        exhausted = True
                        break
                    entry = [task, None]
                    taken.append(entry)
                    w.submit(entry, limit_of(task))
            busy = [w for w in workers if w.entry is not None or not w.ready]
            if exhausted and not any(w.entry is not None for w in workers):
                break
            for conn in connection_wait([w.conn for w in busy], timeout=POLL_INTERVAL):
                w = next(w for w in busy if w.conn is conn)
                try:
                    kind, data = conn.recv()
                except (EOFError, OSError):
                    kind, data = "died", None
                if kind == "ready":
                    w.ready = True
                elif w.entry is None:  # died while warming up
                    raise SolverError(
                        "a worker process died while starting. Worker processes start by "
                        "importing the main module: in a script, put the call under "
                        "`if __name__ == \"__main__\":`")
                elif kind == "partial":
                    w.partial = data
                elif kind == "done":
                    settle(w, TaskOutcome("done", data, "", w.elapsed()))
                elif kind == "error":
                    settle(w, TaskOutcome("error", None, data, w.elapsed()))
                else:
                    settle(w, TaskOutcome("error", None, "the worker process died",
                                          w.elapsed()))
                    w.kill()
                    workers[workers.index(w)] = start()
            for i, w in enumerate(workers):
                if w.entry is not None and w.limit is not None and w.elapsed() > w.limit:
                    w.kill()
                    settle(w, TaskOutcome("timeout", w.partial,
                                          f"stopped at the time limit {w.limit:g} s",
                                          w.elapsed()))
                    workers[i] = start()
    finally:
        for w in workers:
            if w.entry is not None:
                w.kill()
            else:
                w.stop()
    return [(task, outcome) for task, outcome in taken]


_NO_TASK = object()


def _limited_worker_main(conn, fn, warm_up) -> None:
    """Loop of a worker of :func:`run_with_time_limits`: warm up, then run the tasks received,
    sending ``ready``, ``partial``, ``done`` and ``error`` messages."""
    start_worker()
    if warm_up is not None:
        warm_up()
    conn.send(("ready", None))
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        try:
            result = fn(task, lambda partial: conn.send(("partial", partial)))
            conn.send(("done", result))
        except Exception as exc:  # noqa: BLE001 - reported as the task's outcome, never lost
            conn.send(("error", f"{type(exc).__name__}: {exc}"))


class _LimitedWorker:
    """One worker process of :func:`run_with_time_limits` and the task it runs."""

    def __init__(self, context, fn, warm_up, blas_threads: int | None):
        saved = {k: os.environ.get(k) for k in BLAS_THREAD_VARIABLES}
        if blas_threads is not None:  # the child inherits the environment at its start
            os.environ.update({k: str(blas_threads) for k in BLAS_THREAD_VARIABLES})
        try:
            self.conn, child = context.Pipe()
            self.process = context.Process(target=_limited_worker_main,
                                           args=(child, fn, warm_up), daemon=True)
            self.process.start()
            child.close()
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        self.ready = False  # warmed up: the time limit does not count the start-up
        self.entry: list | None = None  # [task, outcome] while a task runs
        self.limit: float | None = None
        self.started = 0.0
        self.partial = None

    def submit(self, entry: list, limit: float | None) -> None:
        self.entry, self.limit, self.partial = entry, limit, None
        self.started = time.perf_counter()
        self.conn.send(entry[0])

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def stop(self) -> None:
        with contextlib.suppress(Exception):
            self.conn.send(None)
        self.process.join(timeout=5)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join()

    def kill(self) -> None:
        self.process.terminate()
        self.process.join()
