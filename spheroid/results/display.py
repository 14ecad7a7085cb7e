"""How results show themselves in a console and in Jupyter: a ``repr`` of a few lines and a small
HTML table (``_repr_html_``), never the arrays.

:func:`run_text` and :func:`run_html` are the views of :class:`spheroid.results.run.SpheroidRun`;
:func:`records_text` and :func:`records_html` those of the tables of sweeps (a title line and
the first rows of ``to_records()``), used by :mod:`analysis.phase`.
"""

from __future__ import annotations

import html

from .provenance import model_label, package_version

__all__ = ["run_summary", "run_text", "run_html", "records_text", "records_html", "RecordsDisplay"]

#: rows of a table shown in a repr (the rest is counted)
MAX_ROWS = 8


def _number(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return "" if value is None else str(value)


def run_summary(run) -> dict:
    """``{label: text}`` of a run: what its repr and HTML view show."""
    p = run.params
    return {
        "parameters": (f"mu={p.mu:g} chi={p.chi:g} sigma={p.sigma:g} kappa={p.kappa:g} "
                       f"p_ext={p.load:g}"),
        "model": model_label(p),
        "grid": f"N = {run.n}, {run.method}, rtol {run.rtol:g}",
        "outcome": f"{run.outcome} at t = {run.t_final:.6g} ({run.status.name})",
        "reason": run.reason,
        "V/V0": f"{float(run.volume_ratio[-1]):.6g}",
        "records": f"{len(run.t)} states, t = {float(run.t[0]):.3g} ... {float(run.t[-1]):.6g}",
        "version": f"sizecontrol {package_version()}",
    }


def run_text(run) -> str:
    """The repr of a run: one line per entry of :func:`run_summary`."""
    lines = [f"{key}: {value}" for key, value in run_summary(run).items()
             if key not in ("parameters", "version")]
    return "SpheroidRun(" + run_summary(run)["parameters"] + ")\n  " + "\n  ".join(lines)


def run_html(run) -> str:
    """:func:`run_summary` as an HTML table."""
    rows = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th>"
                   f"<td style='text-align:left'>{html.escape(v)}</td></tr>"
                   for k, v in run_summary(run).items())
    return f"<table><caption>SpheroidRun</caption>{rows}</table>"


def records_text(title: str, records: list[dict], columns) -> str:
    """A title line and at most :data:`MAX_ROWS` rows of ``columns`` of ``records``."""
    columns = list(columns)
    shown = [[_number(r.get(c)) for c in columns] for r in records[:MAX_ROWS]]
    widths = [max([len(c)] + [len(row[i]) for row in shown]) for i, c in enumerate(columns)]
    lines = [title, "  " + " ".join(c.rjust(w) for c, w in zip(columns, widths))]
    lines += ["  " + " ".join(v.rjust(w) for v, w in zip(row, widths)) for row in shown]
    if len(records) > MAX_ROWS:
        lines.append(f"  ... {len(records) - MAX_ROWS} more rows (to_records())")
    return "\n".join(lines)


def records_html(title: str, records: list[dict], columns) -> str:
    """:func:`records_text` as an HTML table."""
    columns = list(columns)
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(_number(r.get(c)))}</td>"
                                    for c in columns) + "</tr>" for r in records[:MAX_ROWS])
    more = (f"<p>... {len(records) - MAX_ROWS} more rows (<code>to_records()</code>)</p>"
            if len(records) > MAX_ROWS else "")
    return (f"<table><caption>{html.escape(title)}</caption><tr>{head}</tr>{body}</table>"
            + more)


class RecordsDisplay:
    """A short ``repr`` (:func:`records_text`) and a notebook table (:func:`records_html`) of
    a result that has ``_title()``, ``to_records()`` and the columns ``SHOWN``. A dataclass
    that uses it says ``repr=False``, or its generated ``__repr__`` wins."""

    SHOWN: tuple = ()

    def __repr__(self) -> str:
        return records_text(self._title(), self.to_records(), self.SHOWN)

    def _repr_html_(self) -> str:
        return records_html(self._title(), self.to_records(), self.SHOWN)
