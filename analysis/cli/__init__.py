"""The ``sizecontrol`` command line: one module per group of subcommands, flags beside handlers.

* :mod:`analysis.cli.reduced` -- ``regions``, ``fixed-points``, ``diagrams``;
* :mod:`analysis.cli.simulate` -- ``simulate``;
* :mod:`analysis.cli.phase` -- ``boundary``, ``stability-map``;
* :mod:`analysis.cli.figures` -- ``figures``;
* :mod:`analysis.cli.studies` -- ``bench``, ``tradeoff``;
* :mod:`analysis.cli._common` -- the parser class, output and the shared flags.

Every subcommand accepts ``--json`` and then prints exactly one JSON object on stdout. Parameter
flags are spelled the same everywhere (``--mu --chi --sigma --kappa --load --n --t-end --g0
--seed``); they carry the names of the Python arguments, so an error message that names an argument
in backticks names the flag. Bad input exits with status 2 and one line on stderr; a numerical
failure exits with status 1 and one line; neither prints a traceback (set ``SIZECONTROL_DEBUG=1``
to see one). Heavy modules are imported inside the handler that needs them, so that the analytic
commands start fast. The command line is the package's top: it may import every layer, including
:mod:`paper_figs` (for ``figures``).
"""

from __future__ import annotations

import os
import sys

from . import figures, phase, reduced, simulate, studies
from ._common import CommandLineError, Parser

__all__ = ["main", "build_parser"]

#: the command groups, in the order ``sizecontrol --help`` lists them
_GROUPS = (reduced, simulate, phase, figures, studies)


def build_parser() -> Parser:
    """The parser of ``sizecontrol`` with every subcommand."""
    parser = Parser(prog="sizecontrol", description="The ``sizecontrol`` command line.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for group in _GROUPS:
        group.register(sub)
    return parser


def main(argv=None) -> int:
    """Entry point of the ``sizecontrol`` console script; returns the exit status."""
    from symbolic.errors import ParameterError, SizeControlError

    debug = bool(os.environ.get("SIZECONTROL_DEBUG"))
    try:
        args = build_parser().parse_args(argv)
        args.handler(args)
    except CommandLineError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ParameterError as exc:
        if debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except SizeControlError as exc:
        if debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of stdout went away (``| head``): not an error of ours; silence the flush
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except Exception as exc:  # a bug: still one line, with the type, unless debugging
        if debug:
            raise
        print(f"error: internal error ({type(exc).__name__}: {exc}); "
              "rerun with SIZECONTROL_DEBUG=1 for a traceback", file=sys.stderr)
        return 1
    return 0
