"""Command-line flags made from dataclass fields (:func:`spheroid.model.fields.parameter`).

A flag ``--name-with-dashes`` per field: its type, choices, default and help text come from the
field, so the command line and the Python API share every default. Values are checked once, by
the dataclass (its :class:`~symbolic.errors.ParameterError` names the field, which is the flag).
"""

from __future__ import annotations

import argparse
import re
from dataclasses import MISSING, fields

from symbolic.errors import ParameterError, check_int, check_real

__all__ = ["add_fields", "field_values", "flag", "length_ratio", "LENGTH_UNITS"]


def flag(name: str) -> str:
    """The flag of field ``name``: ``--`` and the name with dashes."""
    return "--" + name.replace("_", "-")


#: length units a ratio ``LENGTH/RADIUS`` may carry (:func:`length_ratio`), in metres
LENGTH_UNITS = {"nm": 1e-9, "um": 1e-6, "\u00b5m": 1e-6, "mm": 1e-3, "cm": 1e-2, "m": 1.0}
_QUANTITY = re.compile(r"^\s*([-+0-9.eE]+)\s*([a-z\u00b5]*)\s*$")


def length_ratio(text: str) -> float:
    """``"LENGTH/RADIUS"`` as a number: a length over the initial radius, both with the same
    unit or both with units of :data:`LENGTH_UNITS` (``"20um/0.2mm"`` is 0.1)."""
    parts = text.split("/")
    if len(parts) != 2:
        raise ValueError(f"a ratio LENGTH/RADIUS has one '/', got {text!r}")
    values = []
    for part in parts:
        match = _QUANTITY.match(part)
        if match is None or (match.group(2) and match.group(2) not in LENGTH_UNITS):
            raise ValueError(f"{part.strip()!r} is not a length (a number with one of "
                             f"{', '.join(LENGTH_UNITS)}, or a bare number on both sides)")
        values.append((float(match.group(1)), match.group(2)))
    (length, unit), (radius, radius_unit) = values
    if bool(unit) != bool(radius_unit):
        raise ValueError(f"give both lengths of {text!r} with units, or neither")
    if radius <= 0:
        raise ValueError(f"the initial radius of {text!r} must be > 0")
    value = length * LENGTH_UNITS.get(unit, 1.0) / (radius * LENGTH_UNITS.get(radius_unit, 1.0))
    return float(f"{value:.12g}")  # 20um/0.2mm is 0.1, not the product's 0.09999999999999999


def _number(name: str, meta):
    """An argparse ``type``: a number of the field's kind in the field's range, checked as the
    dataclass checks it, at parse time (before any work). A length in units of the initial
    radius may also be given as ``LENGTH/RADIUS`` (:func:`length_ratio`)."""
    kind = meta["kind"]
    ratio = meta.get("unit") == "initial radius"

    def parse(text: str):
        try:
            value = length_ratio(text) if ratio and "/" in text else kind(text)
        except ValueError as exc:
            what = "an integer" if kind is int else "a number"
            if ratio and "/" in text:
                raise argparse.ArgumentTypeError(str(exc)) from None
            if ratio:
                what += " or a ratio LENGTH/RADIUS (for example 20um/200um)"
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
        try:
            if kind is int:
                return check_int(name, value, lower=meta["lower"], upper=meta["upper"])
            return check_real(name, value, lower=meta["lower"], upper=meta["upper"],
                              lower_open=meta["lower_open"], upper_open=meta["upper_open"])
        except ParameterError as exc:
            raise argparse.ArgumentTypeError(str(exc).replace(f"`{name}` ", "", 1)) from None

    parse.__name__ = "integer" if kind is int else "number"
    return parse


def _numbers(name: str, meta):
    """The ``type`` of a float field that takes several values: a number or an inclusive range
    ``START:STOP:STEP`` (:func:`analysis.cli._common.number_or_range`), every value checked as
    :func:`_number` checks one."""
    from ._common import number_or_range

    one = _number(name, meta)

    def parse(text: str) -> list:
        return [one(repr(value)) for value in number_or_range(text)]

    parse.__name__ = "number"
    return parse


def _default_text(value) -> str:
    if value is None:
        return ""
    return f" (default {value:g})" if isinstance(value, float) else f" (default {value})"


def add_fields(parser, cls, names, *, defaults: dict | None = None, help: dict | None = None,
               required: tuple = (), many: tuple = ()):
    """Add the flags of the fields ``names`` of the dataclass ``cls`` to ``parser``.

    ``defaults`` overrides a field's default for this command (for example a scenario's),
    ``help`` replaces a field's help text; the flags of ``required`` must be given, those of
    ``many`` take one or more values (a list; a float field's values may be ranges
    ``START:STOP:STEP``)."""
    defaults, help = defaults or {}, help or {}
    by_name = {f.name: f for f in fields(cls)}
    for name in names:
        f = by_name[name]
        meta = f.metadata
        default = defaults.get(name, None if f.default is MISSING else f.default)
        kwargs = {"dest": name, "help": help.get(name, meta["help"])}
        if name in required:
            kwargs["required"] = True
        else:
            kwargs["default"] = default
            kwargs["help"] += _default_text(default)
        if name in many:
            kwargs["nargs"] = "+"
        if meta["choices"]:
            kwargs["choices"] = meta["choices"]
        else:
            kwargs["type"] = _number(name, meta)
            kwargs["metavar"] = name.upper()
            if meta.get("unit") == "initial radius":
                kwargs["help"] += "; or a ratio LENGTH/RADIUS such as 20um/200um"
        if name in many and not meta["choices"] and meta["kind"] is float:
            from ._common import Concatenate

            kwargs["type"], kwargs["action"] = _numbers(name, meta), Concatenate
            kwargs["help"] += "; values or ranges START:STOP:STEP, the stop included"
        parser.add_argument(flag(name), **kwargs)


def field_values(cls, args, names=None) -> dict:
    """The values of the fields of ``cls`` (all, or ``names``) that ``args`` carries."""
    wanted = {f.name for f in fields(cls)} if names is None else set(names)
    return {name: getattr(args, name) for name in wanted if hasattr(args, name)}
