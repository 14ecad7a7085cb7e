"""The project's error types and argument validation.

They live in the lowest numerical layer so that :mod:`spheroid` and :mod:`analysis` raise the same
types. Every message names the offending argument in backticks, as the command-line interface
prints it unchanged (its flags carry the same names).
"""

from __future__ import annotations

import math
from numbers import Integral, Real

__all__ = [
    "SizeControlError",
    "ParameterError",
    "NoEquilibriumError",
    "SolverError",
    "check_real",
    "check_int",
]


class SizeControlError(Exception):
    """Base class of every error raised on purpose by this package."""


class ParameterError(SizeControlError, ValueError):
    """An argument is out of its admissible range; the message names it."""


class NoEquilibriumError(ParameterError):
    """A load for which the body has no elastic equilibrium on its physical branch."""


class SolverError(SizeControlError, RuntimeError):
    """A numerical solve failed; the message says why and what to try."""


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
        raise ParameterError(f"`{name}` must be a real number, got {value!r}")
    value = float(value)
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
        raise ParameterError(f"`{name}` must be an integer, got {value!r}")
    value = int(value)
    if lower is not None and value < lower:
        raise ParameterError(f"`{name}` must be >= {lower}, got {value}")
    if upper is not None and value > upper:
        raise ParameterError(f"`{name}` must be <= {upper}, got {value}")
    return value
