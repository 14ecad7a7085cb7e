"""The progress bar of every long computation: a run's time, a sweep's items.

One implementation, :func:`progress_bar`, on ``tqdm.auto``: rate and time left, redrawn at most
ten times a second, in a terminal (text on stderr) and in a Jupyter notebook (a widget where
ipywidgets is installed, else text). It is silent where no one watches: when stderr is neither a
terminal nor a notebook's (a log file or a pipe gets no ``\\r`` lines), and under pytest.
:func:`spheroid.solver.simulate` advances it in simulated time, and
:func:`analysis.runtime.parallel.parallel_map` in finished items.
"""

from __future__ import annotations

import os
import sys

__all__ = ["progress_bar", "ProgressBar", "watched"]


class ProgressBar:
    """A tqdm bar, or nothing: :meth:`update`, :meth:`update_to` and :meth:`close` either way.

    Parameters
    ----------
    total : the value at the end (items, or the end time).
    unit : what is counted (``"it"``, ``"t"``).
    label : text before the bar.
    enabled : draw at all; a bar is drawn only if this is true and someone watches
        (:func:`watched`).
    """

    def __init__(self, total: float, *, unit: str = "it", label: str = "",
                 enabled: bool = True):
        integral = float(total).is_integer() and unit == "it"
        self.value = 0 if integral else 0.0
        self._integral = integral
        self._bar = None
        if enabled and watched():
            self._bar = _tqdm()(total=int(total) if integral else float(total), unit=unit,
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
    """A :class:`ProgressBar` on stderr (nothing when ``enabled`` is false or no one watches,
    :func:`watched`)."""
    return ProgressBar(total, unit=unit, label=label, enabled=enabled)


def watched() -> bool:
    """Whether a bar is shown: stderr is a terminal or the process is a Jupyter kernel, and
    the process is not under pytest (``PYTEST_CURRENT_TEST``)."""
    return not _silenced() and (_stderr_is_terminal() or _in_notebook())


def _silenced() -> bool:
    return "PYTEST_CURRENT_TEST" in os.environ


def _in_notebook() -> bool:
    """Whether this process is a Jupyter (IPython) kernel, without importing IPython."""
    ipython = sys.modules.get("IPython")
    if ipython is None or "ipykernel" not in sys.modules:
        return False
    try:
        shell = ipython.get_ipython()
    except Exception:  # an IPython without a running shell
        return False
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def _tqdm():
    """``tqdm.auto.tqdm``: the notebook widget in Jupyter (where ipywidgets is installed; else
    text, without tqdm's warning about it), the text bar elsewhere."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from tqdm.auto import tqdm
    return tqdm


def _stderr_is_terminal() -> bool:
    try:
        return sys.stderr is not None and sys.stderr.isatty()
    except (AttributeError, ValueError):  # replaced or closed stream
        return False
