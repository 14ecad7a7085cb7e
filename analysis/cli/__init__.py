"""The ``sizecontrol`` command line: one module per group of subcommands, flags beside handlers.

* :mod:`analysis.cli.reduced` -- ``regions``, ``fixed-points``, ``diagrams``;
* :mod:`analysis.cli.simulate` -- ``simulate``;
* :mod:`analysis.cli.phase` -- ``boundary``, ``fold-curve``, ``stability-map``;
* :mod:`analysis.cli.figures` -- ``figures``;
* :mod:`analysis.cli.studies` -- ``bench``, ``tradeoff``;
* :mod:`analysis.cli._common` -- the parser class, output and the shared flags.

Every subcommand accepts ``--json`` and then prints exactly one JSON object on stdout. Parameter
flags are spelled the same everywhere and carry the names of the Python arguments. Bad input
exits with status 2 and one line on stderr, a numerical failure with status 1 and one line,
SIGINT, SIGTERM and SIGHUP with status 128 + the signal (workers gone, cache valid); none prints a
traceback (``SIZECONTROL_DEBUG=1`` shows one). :func:`main`
imports only the module of the command's group, and handlers import heavy modules themselves.
The command line is the package's top: it may import every layer, including :mod:`paper_figs`.
Output that cannot be written (closed stdout, a full disk) is one line and status 1; files are
written atomically (:mod:`symbolic.files`). The whole contract (JSON errors, warnings, signals,
import closure): docs/design.md, "Command-line contract".
"""

from __future__ import annotations

import importlib
import json
import os
import signal
import sys
import warnings

# multiprocessing is looked up, not imported: a process that has not imported it has no workers,
# and a worker (which imports the console script, hence this module) has it already. This comes
# before the imports below, which take a while in a worker of a loaded machine. Workers that do
# not import this module (``python -m analysis.cli``) ignore SIGINT from their first call
# (analysis.runtime.parallel.ignore_interrupt_if_asked, asked for by main below).
#: analysis.runtime.parallel.IGNORE_INTERRUPT_VARIABLE (not imported here, for start-up time)
_IGNORE_INTERRUPT_VARIABLE = "SIZECONTROL_WORKERS_IGNORE_SIGINT"
_multiprocessing = sys.modules.get("multiprocessing")
if (_multiprocessing is not None and _multiprocessing.parent_process() is not None
        and os.environ.get(_IGNORE_INTERRUPT_VARIABLE) == "1"):
    # a worker process started by a command: Ctrl-C is the parent's to handle, which then ends
    # the workers
    signal.signal(signal.SIGINT, signal.SIG_IGN)

from ._common import (  # noqa: E402
    CommandLineError,
    Parser,
    StdoutError,
    add_version,
    error_argument,
    flush_stdout,
)

__all__ = ["main", "build_parser", "GROUPS"]

#: the command groups (modules of this package) and the subcommands each registers, in the order
#: ``sizecontrol --help`` lists them
GROUPS = {"reduced": ("regions", "fixed-points", "diagrams"), "simulate": ("simulate",),
          "phase": ("boundary", "fold-curve", "stability-map"), "figures": ("figures",),
          "studies": ("bench", "tradeoff"), "convergence": ("convergence",)}
_COMMANDS = frozenset(command for commands in GROUPS.values() for command in commands)


def build_parser(command: str | None = None) -> Parser:
    """The parser of ``sizecontrol``: with every subcommand, or, when ``command`` is one of
    :data:`GROUPS`, with the subcommands of its group only (the other groups' modules are not
    imported)."""
    parser = Parser(prog="sizecontrol", description="Collapse, size control or unbounded growth "
                    "of a growing tissue with an energetic cost of growth (Erlich & Recho): "
                    "the reduced models, the full spheroid, its phase boundaries and the "
                    "paper's figures. Every command takes --json.")
    add_version(parser)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser,
                                metavar="COMMAND")
    groups = [name for name, commands in GROUPS.items() if command in commands] or list(GROUPS)
    for name in groups:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    return parser


def _fail(message: str, status: int, as_json: bool, prog: str | None = None) -> int:
    """Print the error line on stderr (and its JSON object on stdout with ``--json``).

    One style for every error, whoever found it (the parser, a handler, the library):
    ``error: sizecontrol COMMAND: what is wrong``, naming the flag (``argument --mu: ...``) or
    the argument in backticks (```mu` must be ...``); ``prog=None`` (an interruption) prints
    the message alone."""
    message = " ".join(str(message).split())  # one line, whatever the exception carried
    if prog is not None and not message.startswith("sizecontrol"):
        message = f"{prog}: {message}"
    try:
        if as_json:
            print(json.dumps({"error": message, "argument": error_argument(message)}),
                  flush=True)
        print(f"error: {message}", file=sys.stderr, flush=True)
    except OSError:  # a hung-up terminal, a closed pipe: the exit status still says it
        _silence_stdout()
    return status


def _silence_stdout() -> None:
    """Point stdout's descriptor at the null device, so that the interpreter's last flush of
    what is still buffered cannot fail a second time."""
    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real descriptor behind sys.stdout
        pass


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings as one line on stderr, without the source line."""
    text = " ".join(str(message).split())
    print(f"warning: {text}", file=sys.stderr, flush=True)


#: the signals that stop a command as Ctrl-C does (exit status 128 + the signal's number)
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                     if hasattr(signal, name))


class _Stopped(BaseException):
    """A stop signal other than SIGINT (not an ``Exception``: nothing on the way catches it)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _interrupt(signum, frame):
    """A stop signal in the command's process: end its worker processes now (a process pool
    would otherwise wait for the running tasks), then stop the command (KeyboardInterrupt for
    SIGINT, :class:`_Stopped` for SIGTERM and SIGHUP)."""
    import threading

    # the pool's manager thread may trip over futures cancelled under it: nothing to report
    threading.excepthook = lambda hook_args: None
    multiprocessing = sys.modules.get("multiprocessing")
    for child in multiprocessing.active_children() if multiprocessing is not None else ():
        try:
            os.kill(child.pid, signal.SIGKILL)
        except OSError:
            pass
    if signum == signal.SIGINT:
        raise KeyboardInterrupt
    raise _Stopped(signum)


def _install_stop_handlers() -> dict:
    """Handle the stop signals whose handler is still Python's default (a caller's own is left
    alone); returns the previous handlers of those installed."""
    previous = {}
    for signum in STOP_SIGNALS:
        default = signal.default_int_handler if signum == signal.SIGINT else signal.SIG_DFL
        if signal.getsignal(signum) is default:
            try:
                signal.signal(signum, _interrupt)
            except ValueError:  # not the main thread: only the main thread may set handlers
                return previous
            previous[signum] = default
    return previous


def main(argv=None) -> int:
    """Entry point of the ``sizecontrol`` console script; returns the exit status."""
    from symbolic.errors import ParameterError, SizeControlError

    debug = bool(os.environ.get("SIZECONTROL_DEBUG"))
    argv = sys.argv[1:] if argv is None else list(argv)
    as_json = "--json" in argv
    prog = "sizecontrol" + (f" {argv[0]}" if argv and argv[0] in _COMMANDS else "")
    if sys.stdout is None:  # started with stdout closed: the results would be lost
        return _fail("stdout is closed, so the results could not be printed; redirect it to "
                     "a file or /dev/null instead", 1, False)
    previous_variable = os.environ.get(_IGNORE_INTERRUPT_VARIABLE)
    previous = _install_stop_handlers()
    if signal.SIGINT in previous:
        os.environ[_IGNORE_INTERRUPT_VARIABLE] = "1"  # _interrupt kills the workers
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_warning
            # the command is the first token (the top level has no option but --help)
            args = build_parser(argv[0] if argv else None).parse_args(argv)
            args.handler(args)
            flush_stdout()
    except StdoutError as exc:
        # stdout cannot take the output (a full disk, a closed descriptor): say so once on
        # stderr, and drop what is buffered so that the exit does not fail again
        _silence_stdout()
        return _fail(str(exc), 1, False)
    except CommandLineError as exc:
        return _fail(str(exc), 2, as_json, prog)
    except ParameterError as exc:
        if debug:
            raise
        return _fail(str(exc), 2, as_json, prog)
    except SizeControlError as exc:
        if debug:
            raise
        return _fail(str(exc), 1, as_json, prog)
    except KeyboardInterrupt:
        return _fail("interrupted", 130, as_json)
    except _Stopped as exc:
        return _fail(f"stopped by {signal.Signals(exc.signum).name}", 128 + exc.signum,
                     as_json)
    except BrokenPipeError:
        # the reader of stdout went away (``| head``): not an error of ours; silence the flush
        _silence_stdout()
        return 1
    except Exception as exc:  # a bug: still one line, with the type, unless debugging
        if debug:
            raise
        return _fail(f"internal error ({type(exc).__name__}: {exc}); rerun with "
                     "SIZECONTROL_DEBUG=1 for a traceback", 1, as_json, prog)
    finally:
        for signum, handler in previous.items():
            if signal.getsignal(signum) is _interrupt:
                signal.signal(signum, handler)
        if signal.SIGINT in previous:
            if previous_variable is None:
                os.environ.pop(_IGNORE_INTERRUPT_VARIABLE, None)
            else:
                os.environ[_IGNORE_INTERRUPT_VARIABLE] = previous_variable
    return 0
