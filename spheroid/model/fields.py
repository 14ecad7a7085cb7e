"""Dataclass fields that carry their own help text and valid range.

:func:`parameter` declares a field of a frozen parameters or options class together with what a
user needs to set it: a one-line help text, its valid range or choices. :func:`validate` checks
every field of an instance against that metadata (one :class:`~symbolic.errors.ParameterError`
naming the field), and the command line builds its flags from the same metadata
(:mod:`analysis.cli.fields`), so a default, a range and a help text are each written once.
"""

from __future__ import annotations

from dataclasses import field, fields

from symbolic.errors import check_choice, check_int, check_real

__all__ = ["parameter", "validate", "spec"]


def parameter(default, help: str, *, lower=None, upper=None, lower_open: bool = False,
              upper_open: bool = False, choices: tuple | None = None, kind=float,
              unit: str | None = None):
    """A dataclass field with ``default`` and its metadata: ``help`` (one line, no default in
    it: the command line appends the default), the range ``[lower, upper]`` (open ends on
    request), or ``choices`` for a string field, and the scalar ``kind`` (float or int)."""
    meta = {"help": help, "lower": lower, "upper": upper, "lower_open": lower_open,
            "upper_open": upper_open, "choices": choices, "kind": str if choices else kind,
            "unit": unit}
    return field(default=default, metadata=meta)


def spec(cls, name: str) -> dict:
    """The metadata of field ``name`` of the dataclass ``cls``."""
    for f in fields(cls):
        if f.name == name:
            return dict(f.metadata)
    raise KeyError(name)


def validate(obj) -> None:
    """Check (and normalise: ints stay ints, numbers become floats) every field of the frozen
    dataclass instance ``obj`` that has :func:`parameter` metadata; ``None`` passes where it is
    the field's default (meaning "chosen elsewhere")."""
    for f in fields(obj):
        meta = f.metadata
        if "help" not in meta:
            continue
        value = getattr(obj, f.name)
        if value is None and f.default is None:
            continue
        if meta["choices"]:
            check_choice(f.name, value, meta["choices"])
            continue
        if meta["kind"] is int:
            value = check_int(f.name, value, lower=meta["lower"], upper=meta["upper"])
        else:
            value = check_real(f.name, value, lower=meta["lower"], upper=meta["upper"],
                               lower_open=meta["lower_open"], upper_open=meta["upper_open"])
        object.__setattr__(obj, f.name, value)
