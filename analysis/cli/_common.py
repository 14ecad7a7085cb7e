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
import math
import os
import re
import sys

from spheroid.integrate.presets import PRESETS

__all__ = ["CommandLineError", "StdoutError", "flush_stdout", "Parser", "emit", "fmt",
           "stderr_line", "add_json", "add_accuracy", "add_cache", "add_workers", "workers",
           "save_figure", "count", "positive", "output_file", "output_folder",
           "FIGURE_EXTENSIONS", "error_argument", "add_version", "number_or_range", "Concatenate",
           "add_csv", "write_csv", "RANGE_MAX"]

#: file extensions of ``--plot`` (formats of matplotlib's Agg, PDF, SVG and PS backends)
FIGURE_EXTENSIONS = (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff")


class CommandLineError(Exception):
    """Bad usage detected by the parser; carries one line."""


#: a range ``START:STOP:STEP`` of :func:`number_or_range` (three numbers in any notation)
_RANGE = re.compile(r"^\s*([^:\s]+)\s*:\s*([^:\s]+)\s*:\s*([^:\s]+)\s*$")
#: the most values a range may give
RANGE_MAX = 10_000


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


class _NumberMatcher:
    """Stands in for argparse's negative-number pattern: any token that ``float()`` reads
    (``-1e-3``, ``-inf``, ``-.5``), or a range ``START:STOP:STEP`` of such numbers, is a value.
    argparse's own pattern knows only ``-1`` and ``-1.5`` and takes ``-1e-3`` for an unknown
    flag."""

    @staticmethod
    def match(token: str) -> bool:
        if _is_number(token):
            return True
        found = _RANGE.match(token)
        return bool(found) and all(_is_number(part) for part in found.groups())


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


def _suggestion(word: str, candidates) -> str:
    """`` (did you mean X?)`` for the closest of ``candidates`` to ``word`` (difflib), or ``""``."""
    import difflib

    close = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return f" (did you mean {close[0]}?)" if close else ""


class Parser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` for people: errors are one line (no usage block),
    every number (negative ones in any notation, ranges ``START:STOP:STEP``) is a value, flags
    are never abbreviated (``--sig`` is not ``--sigma``), a flag given twice is an error, and an
    unknown command, choice or flag is answered with the closest known one (``did you mean``)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", _Formatter)
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NumberMatcher()

    def error(self, message):
        raise CommandLineError(f"{self.prog}: {self._with_suggestion(message)}")

    def parse_known_args(self, args=None, namespace=None):
        args = sys.argv[1:] if args is None else list(args)
        self._refuse_repeated_flags(args)
        namespace, extras = super().parse_known_args(args, namespace)
        if extras and not any(isinstance(a, argparse._SubParsersAction) for a in self._actions):
            # a (sub)command's own leftovers: name them here, with this command's flags
            self.error(self._unrecognized(extras))
        return namespace, extras

    def _flag(self, token: str):
        """The action of ``token`` if it is one of this parser's flags (``--mu`` or
        ``--mu=1``), else None."""
        if not token.startswith("-") or self._negative_number_matcher.match(token):
            return None
        return self._option_string_actions.get(token.split("=", 1)[0])

    def _refuse_repeated_flags(self, args) -> None:
        """A flag given twice is an error (argparse would keep the last value silently)."""
        seen = {}
        commands = any(isinstance(a, argparse._SubParsersAction) for a in self._actions)
        for token in args:
            if token == "--" or (commands and not token.startswith("-")):
                break  # the rest is a positional's, or the (sub)command's to check
            action = self._flag(token)
            if action is None or isinstance(action, (argparse._AppendAction,
                                                     argparse._CountAction)):
                continue
            if id(action) in seen:
                self.error(f"argument {'/'.join(action.option_strings)}: given more than once")
            seen[id(action)] = token

    def _unrecognized(self, extras) -> str:
        """The error for leftover tokens: an unknown flag by name with the closest known one."""
        flags = [t for t in extras
                 if t.startswith("-") and not self._negative_number_matcher.match(t)]
        if not flags:
            return f"unrecognized arguments: {' '.join(extras)}"
        flag = flags[0].split("=", 1)[0]
        known = [s for s in self._option_string_actions if s.startswith("--")]
        return f"argument {flag}: unknown flag{_suggestion(flag, known)}"

    def _with_suggestion(self, message: str) -> str:
        """argparse's ``invalid choice: 'X'`` with the closest choice (commands included)."""
        found = re.search(r"argument (\S+): invalid choice: '([^']*)'", message)
        if not found or "did you mean" in message:
            return message
        name, word = found.groups()
        named = [a for a in self._actions if a.choices is not None
                 and (name in a.option_strings or name in (a.dest, a.metavar))]
        choices = {str(c) for a in named for c in a.choices}
        return f"{message}{_suggestion(word, choices)}"


class _Version(argparse.Action):
    """``--version``: the package version
    (:func:`spheroid.results.provenance.package_version`), looked up only when asked for."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="print the version of sizecontrol and exit"):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from spheroid.results.provenance import package_version

        print(f"sizecontrol {package_version()}")
        parser.exit()


def add_version(p: argparse.ArgumentParser) -> None:
    """``--version`` of the top-level parser."""
    p.add_argument("--version", action=_Version)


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


def emit(payload: dict, as_json: bool, table, *, params=None) -> None:
    """Print ``payload`` as one JSON object, or as ``table(payload)`` for a person.

    Either form says where it came from (:func:`spheroid.results.provenance.provenance` of
    ``params``, the model the command ran, or the version alone): the JSON object under
    ``"provenance"``, the table in a first line ``sizecontrol VERSION, MODEL``.
    """
    from spheroid.results.provenance import provenance

    payload.setdefault("provenance", provenance(params))
    if as_json:
        # allow_nan=False: a NaN or infinity must never reach the output silently
        _write_stdout(json.dumps(payload, allow_nan=False))
    else:
        info = payload["provenance"]
        first = f"sizecontrol {info['version']}" + (f", {info['model']}" if "model" in info
                                                    else "")
        _write_stdout(first + "\n" + table(payload))


def number_or_range(text: str) -> list[float]:
    """An argparse ``type``: a number (``[x]``) or an inclusive range ``START:STOP:STEP``
    (``1:8:0.5`` is ``1, 1.5, ..., 8``; the stop is included when the steps reach it to within
    round-off); ``STEP > 0``, ``STOP >= START``, at most :data:`RANGE_MAX` values. The values'
    own ranges are checked where they are used."""
    found = _RANGE.match(text)
    if found is None:
        try:
            return [float(text)]
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number or a range START:STOP:STEP, got "
                                             f"{text!r}") from None
    try:
        start, stop, step = (float(part) for part in found.groups())
    except ValueError:
        raise argparse.ArgumentTypeError(f"range {text!r}: START, STOP and STEP must be "
                                         "numbers") from None
    if not all(map(math.isfinite, (start, stop, step))):
        raise argparse.ArgumentTypeError(f"range {text!r}: START, STOP and STEP must be finite")
    if step <= 0:
        raise argparse.ArgumentTypeError(f"range {text!r}: STEP must be > 0, got {step:g}")
    if stop < start:
        raise argparse.ArgumentTypeError(f"range {text!r}: STOP must be >= START")
    steps = math.floor((stop - start) / step * (1 + 1e-12) + 1e-9)
    if steps + 1 > RANGE_MAX:
        raise argparse.ArgumentTypeError(f"range {text!r} has {steps + 1} values, more than "
                                         f"{RANGE_MAX}")
    # 12 significant digits: 0.1:0.3:0.1 is 0.1, 0.2, 0.3, not 0.30000000000000004
    return [float(f"{start + i * step:.12g}") for i in range(steps + 1)]


number_or_range.__name__ = "number"


class Concatenate(argparse.Action):
    """The action of a ``nargs="+"`` flag whose ``type`` gives lists (:func:`number_or_range`):
    the values are the lists joined, in the order given."""

    def __call__(self, parser, namespace, values, option_string=None):
        setattr(namespace, self.dest, [x for value in values for x in value])


def add_csv(p: argparse.ArgumentParser) -> None:
    """``--csv PATH``: also write the command's table (one row per record) as CSV."""
    p.add_argument("--csv", type=output_file(".csv"), default=None, metavar="PATH",
                   help="also write the table as CSV (one row per record, with the model and "
                   "the version in every row)")


def write_csv(path: str, records: list[dict], columns=None) -> str:
    """Write ``records`` (flat dicts) to the CSV file ``path`` atomically
    (:func:`symbolic.files.write_text`: a failed write keeps the old file and says why);
    returns ``path``. ``columns`` default to the keys of the first record; ``None`` is an
    empty cell."""
    import csv
    import io

    from symbolic.files import write_text

    columns = list(columns if columns is not None else (records[0] if records else ()))
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=columns, extrasaction="ignore")
    writer.writeheader()
    writer.writerows(records)
    return write_text(path, text.getvalue())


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


def save_figure(figure, path: str, *, title: str = "sizecontrol", params=None,
                **savefig) -> None:
    """Write a matplotlib figure made by a ``plot()`` method to ``path`` (atomically: a failed
    write keeps the previous file) and close it; the file's metadata name ``title``, the
    version and the model of ``params`` (:func:`spheroid.results.provenance.figure_metadata`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from spheroid.results.provenance import figure_metadata
    from symbolic.files import save_figure as save

    metadata = figure_metadata(title, params, os.path.splitext(path)[1])
    if metadata is not None:
        savefig.setdefault("metadata", metadata)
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
