"""What every subcommand of the command line shares: the parser class, output, shared flags.

Every subcommand accepts ``--json`` and then prints exactly one JSON object on stdout; its table
form is for a person. Parameter flags carry the names of the Python arguments, so an error that
names an argument in backticks names the flag.
"""

from __future__ import annotations

import argparse
import json
import sys

from spheroid.presets import PRESETS

__all__ = ["CommandLineError", "Parser", "emit", "fmt", "stderr_line", "add_json", "add_accuracy",
           "add_cache", "save_figure"]


class CommandLineError(Exception):
    """Bad usage detected by the parser; carries one line."""


class Parser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors are one line (no usage block)."""

    def error(self, message):
        raise CommandLineError(f"{self.prog}: {message}")


def emit(payload: dict, as_json: bool, table) -> None:
    """Print ``payload`` as one JSON object, or as ``table(payload)`` for a person."""
    if as_json:
        # allow_nan=False: a NaN or infinity must never reach the output silently
        print(json.dumps(payload, allow_nan=False))
    else:
        print(table(payload))


def fmt(value) -> str:
    """A number as the tables print it: 10 significant digits; ``None`` (no bound) is ``inf``."""
    if value is None:
        return "inf"
    if isinstance(value, float):
        return f"{value:.10g}"
    return str(value)


def stderr_line(line: str) -> None:
    """A progress line on stderr (stdout carries only the result)."""
    print(line, file=sys.stderr, flush=True)


def add_json(p: argparse.ArgumentParser) -> None:
    """``--json``."""
    p.add_argument("--json", action="store_true", help="print one JSON object")


def add_accuracy(p: argparse.ArgumentParser, help_text: str) -> None:
    """``--accuracy``, its choices the presets of :mod:`spheroid.presets`."""
    p.add_argument("--accuracy", choices=tuple(PRESETS), default=None, help=help_text)


def add_cache(p: argparse.ArgumentParser) -> None:
    """``--no-cache`` and ``--cache-dir`` of the commands that use the result cache."""
    p.add_argument("--no-cache", action="store_true", help="neither read nor write the cache")
    p.add_argument("--cache-dir", default=None, help="cache location (default $SIZECONTROL_CACHE "
                   "or ~/.cache/sizecontrol)")


def save_figure(figure, path: str, **savefig) -> None:
    """Write a matplotlib figure made by a ``plot()`` method to ``path`` and close it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure.savefig(path, dpi=150, **savefig)
    plt.close(figure)
