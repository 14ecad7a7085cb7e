"""Apply a function to many parameter sets, serially or on any executor, results in input order.

:func:`parallel_map` is the one place where the analysis layer fans work out. It accepts any
:class:`concurrent.futures.Executor` (a thread or process pool, or the executor of a
``dask.distributed`` client, ``client.get_executor()``), or creates a process pool itself for
``jobs > 1``. Whatever runs the work, the results come back in the order of the items, so a sweep
gives the same list serially and in parallel.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Executor, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import TypeVar

from symbolic.errors import ParameterError, SolverError, check_int

__all__ = ["parallel_map"]

T = TypeVar("T")
R = TypeVar("R")

#: characters of the progress bar between the brackets
BAR_WIDTH = 20
#: seconds between two redraws of the progress bar (the last one is always drawn)
REDRAW_INTERVAL = 0.1


def parallel_map(fn: Callable[[T], R], items: Iterable[T], *, executor: Executor | None = None,
                 jobs: int = 1, progress: bool = False, label: str = "") -> list[R]:
    """``[fn(item) for item in items]``, computed serially or in parallel, in input order.

    Parameters
    ----------
    fn : function of one item. With a process pool (``jobs > 1``, or a process-based
        ``executor``) it and the items must be picklable: a function defined at the top level of
        an importable module, not a lambda or a closure.
    items : iterable of arguments; it is read to the end before any work starts.
    executor : an executor to submit to; it is used as is and not shut down. ``None`` means
        serial in this process for ``jobs == 1``, else a new process pool of ``jobs`` workers
        (started with the "spawn" method, the same on every platform) that is shut down at the
        end.
    jobs : number of worker processes when ``executor`` is None; must be 1 with an executor,
        which has its own number of workers.
    progress : draw a one-line progress bar on stderr,
        ``[#####...............] 12/40 label  3.1 s``, updated as items finish.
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
    jobs = check_int("jobs", jobs, lower=1)
    if executor is not None and jobs != 1:
        raise ParameterError(f"`jobs` must be 1 when an `executor` is given (the executor sets "
                             f"the number of workers), got {jobs}")
    if not callable(fn):
        raise ParameterError(f"`fn` must be callable, got {fn!r}")
    items = list(items)
    if not items:
        return []
    bar = _ProgressBar(len(items), label) if progress else None
    try:
        if executor is None and jobs == 1:
            results = []
            for item in items:
                results.append(fn(item))
                if bar is not None:
                    bar.advance()
            return results
        if executor is not None:
            return _submit_all(fn, items, executor, bar)
        context = multiprocessing.get_context("spawn")
        try:
            with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
                return _submit_all(fn, items, pool, bar)
        except BrokenProcessPool as exc:
            raise SolverError(
                f"a worker process of the pool of {jobs} died ({exc}). Worker processes start "
                "by importing the main module: in a script, put the call under "
                "`if __name__ == \"__main__\":`; a worker killed for memory also ends here; "
                "or run with jobs=1") from exc
    finally:
        if bar is not None:
            bar.close()


def _submit_all(fn, items: list, executor: Executor, bar: _ProgressBar | None) -> list:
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
                if bar is not None:
                    bar.advance()
        return [future.result() for future in futures]
    except BaseException:
        # also on KeyboardInterrupt: do not leave queued work behind on a shared executor
        for future in futures:
            future.cancel()
        raise


class _ProgressBar:
    """``\\r[#####.....] done/total label  seconds`` on stderr, ended with a newline."""

    def __init__(self, total: int, label: str):
        self.total = total
        self.label = f" {label}" if label else ""
        self.done = 0
        self.start = time.perf_counter()
        self.last_draw = -float("inf")
        self.draw()

    def advance(self) -> None:
        self.done += 1
        now = time.perf_counter()
        if self.done == self.total or now - self.last_draw >= REDRAW_INTERVAL:
            self.draw(now)

    def draw(self, now: float | None = None) -> None:
        now = time.perf_counter() if now is None else now
        self.last_draw = now
        filled = BAR_WIDTH * self.done // self.total
        bar = "#" * filled + "." * (BAR_WIDTH - filled)
        sys.stderr.write(f"\r[{bar}] {self.done}/{self.total}{self.label}  "
                         f"{now - self.start:.1f} s")
        sys.stderr.flush()

    def close(self) -> None:
        self.draw()
        sys.stderr.write("\n")
        sys.stderr.flush()
