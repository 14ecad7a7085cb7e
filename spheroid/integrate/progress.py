"""The progress bar of every long computation: a run's time, a sweep's items.

One implementation, :func:`progress_bar`, on tqdm: rate and time left, redrawn at most ten times
a second, and silent when stderr is not a terminal (a log file or a pipe gets no ``\\r``
lines). :func:`spheroid.solver.simulate` advances it in simulated time, and
:func:`analysis.runtime.parallel.parallel_map` in finished items.
"""

from __future__ import annotations

import sys

__all__ = ["progress_bar", "ProgressBar"]


class ProgressBar:
    """A tqdm bar, or nothing: :meth:`update`, :meth:`update_to` and :meth:`close` either way.

    Parameters
    ----------
    total : the value at the end (items, or the end time).
    unit : what is counted (``"it"``, ``"t"``).
    label : text before the bar.
    enabled : draw at all; a bar is drawn only if this is true and stderr is a terminal.
    """

    def __init__(self, total: float, *, unit: str = "it", label: str = "",
                 enabled: bool = True):
        integral = float(total).is_integer() and unit == "it"
        self.value = 0 if integral else 0.0
        self._integral = integral
        self._bar = None
        if enabled and _stderr_is_terminal():
            from tqdm import tqdm

            self._bar = tqdm(total=int(total) if integral else float(total), unit=unit,
                             desc=label or None, file=sys.stderr, mininterval=0.1,
                             dynamic_ncols=True, leave=True,
                             bar_format=None if integral else
                             "{desc}{percentage:3.0f}%|{bar}| {n:.4g}/{total:.4g} "
                             "[{elapsed}<{remaining}, {rate_fmt}]")

    @property
    def drawn(self) -> bool:
        """Whether a bar is shown."""
        return self._bar is not None

    def update(self, amount: float = 1) -> None:
        """Advance by ``amount``."""
        self.update_to(self.value + amount)

    def update_to(self, value: float) -> None:
        """Advance to ``value`` (a bar never goes back)."""
        if value > self.value:
            if self._bar is not None:
                step = value - self.value
                self._bar.update(int(step) if self._integral else step)
            self.value = value

    def close(self) -> None:
        """End the line; idempotent."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None


def progress_bar(total: float, *, unit: str = "it", label: str = "",
                 enabled: bool = True) -> ProgressBar:
    """A :class:`ProgressBar` on stderr (nothing when ``enabled`` is false or stderr is not a
    terminal)."""
    return ProgressBar(total, unit=unit, label=label, enabled=enabled)


def _stderr_is_terminal() -> bool:
    try:
        return sys.stderr is not None and sys.stderr.isatty()
    except (AttributeError, ValueError):  # replaced or closed stream
        return False
