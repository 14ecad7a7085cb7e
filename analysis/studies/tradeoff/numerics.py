"""The numerics of the study: Richardson extrapolation in ``N`` with its observed order, and the
Pareto front of cost against error.

Both are pure functions of numbers, with no knowledge of the solver, so they are tested on
synthetic sequences and point sets.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, fields

from symbolic.errors import ParameterError

__all__ = ["Extrapolation", "observed_order", "pareto_front", "richardson"]


@dataclass(frozen=True)
class Extrapolation:
    """The result of :func:`richardson`.

    Attributes
    ----------
    n, values : the grid sizes (sorted) and their values.
    differences : between successive grids.
    value : the extrapolate ``R``.
    finest : the value on the finest grid.
    order_assumed : the order given, or None.
    order_observed : on the last three grids; None without three grids or without a monotone,
        shrinking sequence there.
    order_observed_before : on the three grids before, if there are four.
    order_used : the order of the extrapolation.
    monotone : every difference of the same sign; None with two grids.
    difference_of_extrapolations : ``|R - R_before|``, ``R_before`` the extrapolation one grid
        coarser (with the order used, or with ``order_observed_before`` when the order is
        observed: the extrapolation through the three grids the order came from is exact
        there, so that difference would be 0 by construction); None where it cannot be formed.
    finest_minus_extrapolate : ``|v_finest - R|``.
    trusted : three grids or more, monotone, an observed order within 50 % of the order used,
        and, for an observed order, confirmed by the grids before (four grids).
    """

    n: tuple[int, ...]
    values: tuple[float, ...]
    differences: tuple[float, ...]
    value: float
    finest: float
    order_assumed: float | None
    order_observed: float | None
    order_observed_before: float | None
    order_used: float
    monotone: bool | None
    difference_of_extrapolations: float | None
    finest_minus_extrapolate: float
    trusted: bool

    @property
    def error_estimate(self) -> float:
        """The larger of :attr:`finest_minus_extrapolate` and
        :attr:`difference_of_extrapolations`."""
        return max(self.finest_minus_extrapolate, self.difference_of_extrapolations or 0.0)

    @classmethod
    def _names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))

    def to_dict(self) -> dict:
        """Plain data in the order of the JSON payload (``error_estimate`` before
        ``trusted``)."""
        out = {name: getattr(self, name) for name in self._names() if name != "trusted"}
        for name in ("n", "values", "differences"):
            out[name] = list(out[name])
        out["error_estimate"] = self.error_estimate
        out["trusted"] = self.trusted
        return out

    @classmethod
    def from_dict(cls, data: dict) -> Extrapolation:
        """Inverse of :meth:`to_dict` (other keys are ignored)."""
        kwargs = {name: data[name] for name in cls._names()}
        for name in ("n", "values", "differences"):
            kwargs[name] = tuple(kwargs[name])
        return cls(**kwargs)


def observed_order(n, v) -> float | None:
    """Order ``p`` with ``v(N) = v_inf + C N^-p`` through three points (None if there is none:
    differences of opposite sign, or not shrinking)."""
    d1, d2 = v[1] - v[0], v[2] - v[1]
    if d1 == 0.0 or d2 == 0.0 or d1 * d2 < 0.0 or abs(d2) >= abs(d1):
        return None
    ratio = d1 / d2
    h = [1.0 / float(k) for k in n]

    def f(p):
        return (h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p) - ratio

    lo, hi = 1e-3, 30.0
    if f(lo) > 0.0 or f(hi) < 0.0:
        return None
    for _ in range(200):  # bisection: f increases with p for h0 > h1 > h2
        mid = 0.5 * (lo + hi)
        if f(mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _extrapolate(n0, v0, n1, v1, p) -> float:
    return v1 + (v1 - v0) / ((float(n1) / float(n0)) ** p - 1.0)


def richardson(n, values, order: float | None = None) -> Extrapolation:
    """Richardson extrapolation to ``N -> infinity`` of ``values`` on grids ``n``.

    With ``v(N) = v_inf + C N^{-p}``, the last two grids give

    .. math:: v_\\infty = v_2 + \\frac{v_2 - v_1}{(N_2/N_1)^p - 1}.

    Parameters
    ----------
    n, values : grid sizes and values (at least two; sorted by ``n`` here).
    order : the assumed order ``p``; None uses the order observed on the last three grids
        (1 if there is none).

    Returns
    -------
    Extrapolation
        the extrapolate, the orders assumed, observed and used, whether the sequence is
        monotone, and the extrapolation's own error estimate.

    Raises
    ------
    ParameterError
        with fewer than two distinct grid sizes, or a value that is not finite.
    """
    pairs = sorted(zip((int(k) for k in n), (float(v) for v in values)))
    if len(pairs) < 2 or len({k for k, _ in pairs}) != len(pairs):
        raise ParameterError("`n` must hold at least two distinct grid sizes")
    if not all(math.isfinite(v) for _, v in pairs):
        raise ParameterError("`values` must be finite")
    ns, vs = [k for k, _ in pairs], [v for _, v in pairs]
    diffs = [b - a for a, b in itertools.pairwise(vs)]
    observed = observed_order(ns[-3:], vs[-3:]) if len(ns) >= 3 else None
    before = observed_order(ns[-4:-1], vs[-4:-1]) if len(ns) >= 4 else None
    monotone = None
    if len(ns) >= 3:
        monotone = bool(all(d > 0.0 for d in diffs) or all(d < 0.0 for d in diffs)
                        or all(d == 0.0 for d in diffs))
    used = order if order is not None else (observed if observed is not None else 1.0)
    value = _extrapolate(ns[-2], vs[-2], ns[-1], vs[-1], used)
    previous = None
    if order is not None and len(ns) >= 3:
        previous = _extrapolate(ns[-3], vs[-3], ns[-2], vs[-2], used)
    elif order is None and before is not None:
        previous = _extrapolate(ns[-3], vs[-3], ns[-2], vs[-2], before)
    two = None if previous is None else abs(value - previous)
    trusted = bool(len(ns) >= 3 and monotone and observed is not None
                   and abs(observed - used) <= 0.5 * used
                   and (order is not None or (before is not None
                                              and abs(before - observed) <= 0.5 * observed)))
    return Extrapolation(n=tuple(ns), values=tuple(vs), differences=tuple(diffs), value=value,
                         finest=vs[-1], order_assumed=order, order_observed=observed,
                         order_observed_before=before, order_used=used, monotone=monotone,
                         difference_of_extrapolations=two,
                         finest_minus_extrapolate=abs(vs[-1] - value), trusted=trusted)


def pareto_front(points) -> list[int]:
    """Indices of the non-dominated points of ``[(cost, error), ...]`` (both minimised),
    sorted by cost.

    A point is dominated if another is no worse in both and better in one; equal points do not
    dominate each other. Points with a non-finite coordinate are ignored.
    """
    pts = [(float(x), float(y), i) for i, (x, y) in enumerate(points)
           if math.isfinite(float(x)) and math.isfinite(float(y))]
    pts.sort()
    front, best_before = [], math.inf  # smallest error among strictly cheaper points
    k = 0
    while k < len(pts):
        j = k
        while j < len(pts) and pts[j][0] == pts[k][0]:
            j += 1
        group_best = pts[k][1]  # sorted by (cost, error): the first of a cost group is its best
        if group_best < best_before:
            front += [i for x, y, i in pts[k:j] if y == group_best]
        best_before = min(best_before, group_best)
        k = j
    return front
