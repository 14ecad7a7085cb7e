"""What every subcommand of the command line shares: the parser class, output, shared flags.

Every subcommand accepts ``--json`` and then prints exactly one JSON object on stdout; its table
form is for a person. Parameter flags carry the names of the Python arguments, so an error that
names an argument in backticks names the flag.

Arguments are checked before any work: every token that reads as a number is a value, never a
flag (``--mu -1e-3``, ``--chi -inf``), counts have their range (:func:`count`), and output paths
(:func:`output_file`, :func:`output_folder`) must have a supported extension and a folder this
process can write in.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys

from spheroid.integrate.presets import PRESETS

__all__ = ["CommandLineError", "StdoutError", "flush_stdout", "Parser", "emit", "fmt", "stderr_line", "add_json", "add_accuracy",
           "add_cache", "add_workers", "workers", "save_figure", "count", "positive", "output_file", "output_folder", "FIGURE_EXTENSIONS",
           "error_argument"]

#: file extensions of ``--plot`` (formats of matplotlib's Agg, PDF, SVG and PS backends)
FIGURE_EXTENSIONS = (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff")


class CommandLineError(Exception):
    """Bad usage detected by the parser; carries one line."""


class _NumberMatcher:
    """Stands in for argparse's negative-number pattern: any token that ``float()`` reads
    (``-1e-3``, ``-inf``, ``-.5``) is a value. argparse's own pattern knows only ``-1`` and
    ``-1.5`` and takes ``-1e-3`` for an unknown flag."""

    @staticmethod
    def match(token: str) -> bool:
        try:
            float(token)
        except ValueError:
            return False
        return True


def _terminal_columns() -> int:
    """The width of the terminal as :func:`shutil.get_terminal_size` finds it (``$COLUMNS``,
    else the terminal of stdout, else 80), without importing :mod:`shutil` (and with it bz2,
    lzma and zlib) into every command."""
    try:
        columns = int(os.environ["COLUMNS"])
    except (KeyError, ValueError):
        columns = 0
    if columns <= 0:
        try:
            columns = os.get_terminal_size(sys.__stdout__.fileno()).columns
        except (AttributeError, ValueError, OSError):
            columns = 0
    return columns or 80


class _Formatter(argparse.HelpFormatter):
    """argparse's help formatter, as wide as the terminal (less 2 columns, as argparse has it)."""

    def __init__(self, prog, indent_increment=2, max_help_position=24, width=None):
        width = _terminal_columns() - 2 if width is None else width
        super().__init__(prog, indent_increment, max_help_position, width)


class Parser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors are one line (no usage block) and that
    reads every number, negative ones in any notation included, as a value."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Formatter)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NumberMatcher()

    def error(self, message):
        raise CommandLineError(f"{self.prog}: {message}")


def error_argument(message: str) -> str | None:
    """The argument an error line names: the first ```name``` in backticks, or the flag of an
    argparse message (``argument --mu: ...``), without dashes; None if it names none."""
    found = re.search(r"`([A-Za-z_][A-Za-z0-9_]*)`", message)
    if found:
        return found.group(1)
    found = re.search(r"argument (--?[A-Za-z][-A-Za-z0-9_]*)", message)
    if found:
        return found.group(1).lstrip("-").replace("-", "_")
    found = re.search(r"arguments are required: (--?[A-Za-z][-A-Za-z0-9_]*)", message)
    if found:
        return found.group(1).lstrip("-").replace("-", "_")
    return None


def count(lower: int, upper: int | None = None):
    """An argparse ``type``: an integer in ``[lower, upper]``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < lower or (upper is not None and value > upper):
            bound = f">= {lower}" if upper is None else f"in [{lower}, {upper}]"
            raise argparse.ArgumentTypeError(f"must be {bound}, got {text}")
        return value

    parse.__name__ = "integer"
    return parse


def positive(text: str) -> float:
    """An argparse ``type``: a finite number ``> 0``."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not (0 < value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def _probe_writable(folder: str) -> str | None:
    """None if a file can be created in ``folder``, else why not."""
    import tempfile

    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".sizecontrol-probe-"):
            pass
    except OSError as exc:
        return exc.strerror or str(exc)
    return None


def output_file(*extensions: str):
    """An argparse ``type``: a file to write, with one of ``extensions``, in an existing folder
    that this process can write in (checked by creating and removing a probe file there)."""

    def parse(text: str) -> str:
        if not text:
            raise argparse.ArgumentTypeError("must be a file name, got ''")
        if os.path.isdir(text):
            raise argparse.ArgumentTypeError(f"{text} is a folder; give a file name")
        if extensions and os.path.splitext(text)[1].lower() not in extensions:
            raise argparse.ArgumentTypeError(f"{text}: the extension must be one of "
                                             f"{', '.join(extensions)}")
        folder = os.path.dirname(os.path.abspath(text))
        if not os.path.isdir(folder):
            raise argparse.ArgumentTypeError(f"{text}: the folder {folder} does not exist")
        why = _probe_writable(folder)
        if why is not None or (os.path.exists(text) and not os.access(text, os.W_OK)):
            raise argparse.ArgumentTypeError(f"cannot write {text} ({why or 'read-only file'})")
        return text

    parse.__name__ = "file"
    return parse


def output_folder(text: str) -> str:
    """An argparse ``type``: a folder to write files into; it may not exist yet, but its nearest
    existing ancestor must be a folder this process can write in."""
    if not text:
        raise argparse.ArgumentTypeError("must be a folder, got ''")
    path = os.path.abspath(text)
    if os.path.exists(path) and not os.path.isdir(path):
        raise argparse.ArgumentTypeError(f"{text} is a file, not a folder")
    existing = path
    while not os.path.exists(existing):
        existing = os.path.dirname(existing)
    if not os.path.isdir(existing):
        raise argparse.ArgumentTypeError(f"{text}: {existing} is a file, not a folder")
    why = _probe_writable(existing)
    if why is not None:
        raise argparse.ArgumentTypeError(f"cannot write in {existing} ({why})")
    return text


class StdoutError(Exception):
    """stdout cannot take the output (a full disk, a closed descriptor); carries one line."""


def _write_stdout(text: str) -> None:
    try:
        print(text)
    except BrokenPipeError:
        raise
    except OSError as exc:
        raise StdoutError(f"cannot write the output to stdout ({exc.strerror or exc})") from None


def flush_stdout() -> None:
    """Flush stdout, turning a failure into :class:`StdoutError` (a broken pipe excepted)."""
    if sys.stdout is None:
        return
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except (OSError, ValueError) as exc:
        why = getattr(exc, "strerror", None) or exc
        raise StdoutError(f"cannot write the output to stdout ({why})") from None


def emit(payload: dict, as_json: bool, table) -> None:
    """Print ``payload`` as one JSON object, or as ``table(payload)`` for a person."""
    if as_json:
        # allow_nan=False: a NaN or infinity must never reach the output silently
        _write_stdout(json.dumps(payload, allow_nan=False))
    else:
        _write_stdout(table(payload))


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
    """``--accuracy``, its choices the presets of :mod:`spheroid.integrate.presets`."""
    p.add_argument("--accuracy", choices=tuple(PRESETS), default=None, help=help_text)


def add_workers(p: argparse.ArgumentParser) -> None:
    """``--jobs N`` and ``--scheduler ADDRESS`` of the sweeps (one or the other)."""
    p.add_argument("--jobs", type=count(1), default=1, help="worker processes (default 1)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on the dask.distributed scheduler at ADDRESS "
                   "(tcp://host:8786; needs the dask extra) instead of local processes")


class workers:
    """``with workers(args) as (jobs, executor):`` what ``--jobs``/``--scheduler`` ask for; a
    ``--scheduler`` client is closed at the end."""

    def __init__(self, args):
        self.args = args
        self.client = None

    def __enter__(self):
        if self.args.scheduler is None:
            return self.args.jobs, None
        if self.args.jobs != 1:
            raise CommandLineError("argument --scheduler: not allowed with --jobs (the "
                                   "scheduler's workers do the work)")
        from analysis.runtime.parallel import connect_scheduler

        self.client = connect_scheduler(self.args.scheduler)
        return 1, self.client

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        return False


def add_cache(p: argparse.ArgumentParser) -> None:
    """``--no-cache`` and ``--cache-dir`` of the commands that use the result cache."""
    p.add_argument("--no-cache", action="store_true", help="neither read nor write the cache")
    p.add_argument("--cache-dir", default=None, help="cache location (default $SIZECONTROL_CACHE "
                   "or the platform cache folder, e.g. ~/.cache/sizecontrol)")


def save_figure(figure, path: str, **savefig) -> None:
    """Write a matplotlib figure made by a ``plot()`` method to ``path`` (atomically: a failed
    write keeps the previous file) and close it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from symbolic.files import save_figure as save

    try:
        save(figure, path, dpi=150, **savefig)
    finally:
        plt.close(figure)


def flag_lines(flags: dict) -> list[str]:
    """The table form of a ``not_grid_converged`` mapping ``{name: reason}``: one line
    ``not grid-converged: names: reason`` per reason."""
    reasons: dict[str, list[str]] = {}
    for name, why in flags.items():
        reasons.setdefault(why, []).append(name)
    return [f"not grid-converged: {', '.join(names)}: {why}" for why, names in reasons.items()]
