"""Observers of finished runs: an explicit hook for statistics over many calls of ``simulate``.

A study that needs to know how many runs a bisection or a continuation made, and what they cost,
registers a callback for the duration of a ``with`` block; :func:`spheroid.solver.simulate`
calls every registered callback with the finished run and the arguments of its call::

    with observe_runs(lambda run, call: counts.append(run.stats.nfev)):
        find_boundary(problem, ...)

Nothing is wrapped or replaced, so the hook sees every run however the caller imported
``simulate``. Callbacks must be cheap and must not raise.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

__all__ = ["observe_runs", "notify_run"]

_OBSERVERS: list[Callable] = []


@contextlib.contextmanager
def observe_runs(callback: Callable) -> Iterator[Callable]:
    """Call ``callback(run, call)`` after every ``simulate`` inside the block (``call``: the
    keyword arguments of that call, ``params`` included)."""
    _OBSERVERS.append(callback)
    try:
        yield callback
    finally:
        _OBSERVERS.remove(callback)


def notify_run(run, call: dict) -> None:
    """Tell every registered observer about a finished run (called by ``simulate``)."""
    for callback in tuple(_OBSERVERS):
        callback(run, call)
