"""A process that must not outlive its parent: one watcher for every kind of child.

:func:`watch_parent` calls ``on_death`` as soon as the process ``parent`` is gone, whatever
ended it (SIGKILL included): at once on Linux, where the kernel sends ``signum`` at the parent's
death (``PR_SET_PDEATHSIG``, handled by the caller), and everywhere by a daemon thread that
compares the parent's pid every ``poll`` seconds (an orphan is re-parented, so its ``getppid``
changes). The worker processes of :mod:`analysis.runtime.parallel` and the compile subprocess
of :mod:`spheroid.kernels.aot` use it.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time

__all__ = ["watch_parent"]


def watch_parent(parent: int, on_death, *, signum: int = signal.SIGKILL, poll: float = 0.5,
                 name: str = "sizecontrol-parent-watch") -> None:
    """Call ``on_death()`` when the process ``parent`` is gone (module docstring); ``signum``
    is the signal Linux sends this process at that moment."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(1, signum)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass  # the polling thread below still watches
    if os.getppid() != parent:  # gone before the request above took effect
        on_death()

    def watch():
        while os.getppid() == parent:
            time.sleep(poll)
        on_death()

    threading.Thread(target=watch, name=name, daemon=True).start()
