"""The project's error types and argument validation.

They live in the lowest numerical layer so that :mod:`spheroid` and :mod:`analysis` raise the same
types. Every message names the offending argument in backticks, as the command-line interface
prints it unchanged (its flags carry the same names).

Every parameter has a range inside which the code computes correctly; outside it the input is
refused with a :class:`ParameterError` before any work (the command line exits with status 2).
:data:`VALID_RANGES` holds the ranges; the table with the reason for each bound, and the
measurements behind the bounds that are not physical: docs/valid_ranges.md.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

__all__ = [
    "SizeControlError",
    "ParameterError",
    "NoEquilibriumError",
    "SolverError",
    "OutputError",
    "check_real",
    "check_int",
    "check_seed",
    "check_instance",
    "check_choice",
    "short_repr",
    "VALID_RANGES",
    "N_MAX",
    "KAPPA_MAX_FULL",
    "KAPPA_MAX_REDUCED",
    "MAGNITUDE_MAX",
    "ATOL_MIN",
    "TOL_RELATIVE_FLOOR",
    "SEED_MAX",
]

#: largest grid accepted (cells); checked before anything is allocated
N_MAX = 20_000
#: largest bulk/shear modulus of the full model (measured: docs/valid_ranges.md)
KAPPA_MAX_FULL = 1e4
#: largest bulk/shear modulus of the reduced models (measured: docs/valid_ranges.md)
KAPPA_MAX_REDUCED = 1e6
#: largest magnitude of mu*, sigma*, chi and the loads
MAGNITUDE_MAX = 1e6
#: smallest absolute integrator tolerance
ATOL_MIN = 1e-20
#: smallest bracket width of a boundary bisection (for larger ``|mu*|`` the bisection stops at two
#: neighbouring floats)
TOL_RELATIVE_FLOOR = 1e-12
#: seeds are non-negative integers below this bound
SEED_MAX = 2**63

#: argument name -> (lower, upper) of its valid range (None: unbounded); docs/valid_ranges.md
VALID_RANGES = {
    "n": (8, N_MAX),
    "kappa": (0.0, KAPPA_MAX_FULL),
    "kappa (reduced models)": (0.0, KAPPA_MAX_REDUCED),
    "mu": (-MAGNITUDE_MAX, MAGNITUDE_MAX),
    "sigma": (-MAGNITUDE_MAX, MAGNITUDE_MAX),
    "load": (-MAGNITUDE_MAX, MAGNITUDE_MAX),
    "chi": (0.0, MAGNITUDE_MAX),
    "g0": (0.0, MAGNITUDE_MAX),
    "seed": (0, SEED_MAX - 1),
    "rtol": (1e-13, 0.1),
    "atol": (ATOL_MIN, 1.0),
    "tol": (TOL_RELATIVE_FLOOR, None),
}


class SizeControlError(Exception):
    """Base class of every error raised on purpose by this package."""


class ParameterError(SizeControlError, ValueError):
    """An argument is out of its admissible range; the message names it."""


class NoEquilibriumError(ParameterError):
    """A load for which the body has no elastic equilibrium on its physical branch."""


class SolverError(SizeControlError, RuntimeError):
    """A numerical solve failed; the message says why and what to try."""


class OutputError(SizeControlError, OSError):
    """A file or stream could not be written; the message names it and says why (a file that
    was being replaced is unchanged: :mod:`symbolic.files`)."""


def check_real(name: str, value, *, lower: float | None = None, upper: float | None = None,
               lower_open: bool = False, upper_open: bool = False) -> float:
    """Return ``value`` as a float after checking that it is a finite real number in range.

    Raises
    ------
    ParameterError
        naming ``name``, if ``value`` is not a real number, is NaN or infinite, or is outside
        ``[lower, upper]`` (or the open interval, as requested).
    """
    if isinstance(value, bool) or not isinstance(value, Real):
        raise ParameterError(f"`{name}` must be a real number, got {_short(value)}")
    try:
        value = float(value)
    except OverflowError:  # an int beyond the float range
        raise ParameterError(f"`{name}` must be finite, got an integer of "
                             f"{len(str(abs(value)))} digits") from None
    if not math.isfinite(value):
        raise ParameterError(f"`{name}` must be finite, got {value!r}")
    if lower is not None and (value < lower or (lower_open and value == lower)):
        relation = ">" if lower_open else ">="
        raise ParameterError(f"`{name}` must be {relation} {lower:g}, got {value:g}")
    if upper is not None and (value > upper or (upper_open and value == upper)):
        relation = "<" if upper_open else "<="
        raise ParameterError(f"`{name}` must be {relation} {upper:g}, got {value:g}")
    return value


def check_int(name: str, value, *, lower: int | None = None, upper: int | None = None) -> int:
    """Return ``value`` as an int after checking that it is an integer in ``[lower, upper]``."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        raise ParameterError(f"`{name}` must be an integer, got {_short(value)}")
    value = int(value)
    if lower is not None and value < lower:
        raise ParameterError(f"`{name}` must be >= {lower}, got {_short(value)}")
    if upper is not None and value > upper:
        raise ParameterError(f"`{name}` must be <= {upper}, got {_short(value)}")
    return value


def check_seed(name: str, value) -> int | None:
    """A seed of :func:`numpy.random.default_rng`: ``None`` or an integer in ``[0, 2**63)``."""
    if value is None:
        return None
    return check_int(name, value, lower=0, upper=SEED_MAX - 1)


def check_instance(name: str, value, kind, *, allow_none: bool = False):
    """Return ``value`` after checking that it is an instance of ``kind`` (or None if allowed)."""
    if value is None and allow_none:
        return value
    if not isinstance(value, kind):
        names = " or ".join(k.__name__ for k in (kind if isinstance(kind, tuple) else (kind,)))
        raise ParameterError(f"`{name}` must be of type {names}{' or None' if allow_none else ''}, "
                             f"got {_short(value)}")
    return value


def check_choice(name: str, value, choices, *, allow_none: bool = False):
    """Return ``value`` after checking that it is one of the strings ``choices`` (or None if
    allowed); anything else, of any type, is refused naming ``name``."""
    if value is None and allow_none:
        return value
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(f"`{name}` must be one of {', '.join(choices)}, got "
                             f"{short_repr(value)}")
    return value


def short_repr(value) -> str:
    """``repr(value)`` on one line (runs of whitespace, such as an array's line breaks, become
    one space), cut to 60 characters: an error message stays one short line."""
    text = " ".join(repr(value).split())
    return text if len(text) <= 60 else text[:57] + "..."


_short = short_repr
