"""Banded LU factorisation and solve, compiled (the algorithm of LAPACK ``dgbtf2``/``dgbtrs``).

:func:`band_factor` / :func:`band_solve` take LAPACK's band storage and any bandwidths, with the
same pivots as LAPACK; :func:`band_factor_columns` / :func:`band_solve_columns` the same LU for
the iteration matrix of the BDF-DAE, bandwidths fixed to the layout's ``(LOWER, UPPER)``, in
column-major band storage (each column of the band contiguous) with reciprocal pivots. They let
a whole Newton iteration of the integrator run without returning to Python.
"""

from __future__ import annotations

from ..model.layout import LOWER, UPPER
from .closure import kernel

__all__ = ["band_factor", "band_solve", "band_factor_columns", "band_solve_columns",
           "BAND_ROWS"]


@kernel()
def band_factor(lu, piv, kl, ku):
    """LU factorisation with partial pivoting of a band matrix, in place (LAPACK ``dgbtf2``).

    ``lu`` has ``2 kl + ku + 1`` rows, the matrix in rows ``kl:`` as for ``dgbtrf``; returns 0 or
    the 1-based index of the first zero pivot."""
    n = lu.shape[1]
    kv = ku + kl
    ju = 0
    info = 0
    for j in range(n):
        km = min(kl, n - 1 - j)
        jp = 0
        big = abs(lu[kv, j])
        for i in range(1, km + 1):
            if abs(lu[kv + i, j]) > big:
                big, jp = abs(lu[kv + i, j]), i
        piv[j] = j + jp
        if lu[kv + jp, j] == 0.0:
            if info == 0:
                info = j + 1
            continue
        ju = max(ju, min(j + ku + jp, n - 1))
        if jp != 0:
            for c in range(j, ju + 1):
                a, b = kv + j - c, kv + j + jp - c
                lu[a, c], lu[b, c] = lu[b, c], lu[a, c]
        pivot = lu[kv, j]
        for i in range(1, km + 1):
            lu[kv + i, j] /= pivot
        for c in range(j + 1, ju + 1):
            top = lu[kv + j - c, c]
            if top != 0.0:
                for i in range(1, km + 1):
                    lu[kv + j + i - c, c] -= lu[kv + i, j] * top
    return info


@kernel()
def band_solve(lu, piv, kl, ku, b):
    """Solve ``A x = b`` in place with the factors of :func:`band_factor` (LAPACK ``dgbtrs``)."""
    n = lu.shape[1]
    kv = ku + kl
    for j in range(n - 1):
        lm = min(kl, n - 1 - j)
        p = piv[j]
        if p != j:
            b[p], b[j] = b[j], b[p]
        for i in range(1, lm + 1):
            b[j + i] -= lu[kv + i, j] * b[j]
    for j in range(n - 1, -1, -1):
        b[j] /= lu[kv, j]
        bj = b[j]
        for i in range(max(0, j - kv), j):
            b[i] -= lu[kv + i - j, j] * bj


# the banded LU of the BDF-DAE's iteration matrix, bandwidths (LOWER, UPPER) fixed so that the
# inner loops have constant length, in "column-major" band storage: row j of ``lut`` is column
# j of the LAPACK band array of band_factor (``lut[j, KV + r - j] = A[r, j]``, KV = LOWER +
# UPPER), so that every loop runs over contiguous memory
_KV = LOWER + UPPER
#: columns of the column-major band storage
BAND_ROWS = 2 * LOWER + UPPER + 1


@kernel()
def band_factor_columns(lut, piv):
    """:func:`band_factor` for ``(kl, ku) = (LOWER, UPPER)`` in column-major band storage
    (``lut`` of shape ``(n, BAND_ROWS)``, its first ``LOWER`` columns zero on entry); the same
    pivots, with the multipliers formed by the pivot's reciprocal, which is stored in place of
    the pivot (for :func:`band_solve_columns`). Returns 0 or the 1-based index of the first zero
    pivot."""
    n = lut.shape[0]
    ju = 0
    info = 0
    for j in range(n):
        km = min(LOWER, n - 1 - j)
        jp = 0
        big = abs(lut[j, _KV])
        if km == LOWER:  # the first largest entry by selects, without a branch per entry
            for i in range(1, LOWER + 1):
                a = abs(lut[j, _KV + i])
                larger = a > big
                jp = i if larger else jp
                big = a if larger else big
        else:
            for i in range(1, km + 1):
                if abs(lut[j, _KV + i]) > big:
                    big, jp = abs(lut[j, _KV + i]), i
        piv[j] = j + jp
        if lut[j, _KV + jp] == 0.0:
            if info == 0:
                info = j + 1
            continue
        ju = max(ju, min(j + UPPER + jp, n - 1))
        if jp != 0:
            for c in range(j, ju + 1):
                a, b = _KV + j - c, _KV + j + jp - c
                lut[c, a], lut[c, b] = lut[c, b], lut[c, a]
        inverse = 1.0 / lut[j, _KV]
        lut[j, _KV] = inverse
        if km == LOWER:  # the multipliers in local variables
            l1 = lut[j, _KV + 1] * inverse
            l2 = lut[j, _KV + 2] * inverse
            l3 = lut[j, _KV + 3] * inverse
            l4 = lut[j, _KV + 4] * inverse
            l5 = lut[j, _KV + 5] * inverse
            lut[j, _KV + 1], lut[j, _KV + 2], lut[j, _KV + 3] = l1, l2, l3
            lut[j, _KV + 4], lut[j, _KV + 5] = l4, l5
            for c in range(j + 1, ju + 1):
                base = _KV + j - c
                top = lut[c, base]
                if top != 0.0:
                    lut[c, base + 1] -= l1 * top
                    lut[c, base + 2] -= l2 * top
                    lut[c, base + 3] -= l3 * top
                    lut[c, base + 4] -= l4 * top
                    lut[c, base + 5] -= l5 * top
        else:
            for i in range(1, km + 1):
                lut[j, _KV + i] *= inverse
            for c in range(j + 1, ju + 1):
                top = lut[c, _KV + j - c]
                if top != 0.0:
                    base = _KV + j - c
                    for i in range(1, km + 1):
                        lut[c, base + i] -= lut[j, _KV + i] * top
    return info


@kernel()
def band_solve_columns(lut, piv, b):
    """Solve ``A x = b`` in place with the factors of :func:`band_factor_columns`.

    The same operations as :func:`band_solve`, in the same order; the entries that the next
    columns update are carried in local variables (the row exchange by selects), so that the
    recurrence does not wait on memory."""
    n = lut.shape[0]
    if n < 2 * _KV:
        _forward_columns(lut, piv, b, 0)
        _backward_columns(lut, b, n - 1)
        return
    # forward elimination, w0..w5 = b[j..j+5]
    w0, w1, w2, w3, w4, w5 = b[0], b[1], b[2], b[3], b[4], b[5]
    for j in range(n - LOWER - 1):
        jp = piv[j] - j
        t = w1 if jp == 1 else w0
        t = w2 if jp == 2 else t
        t = w3 if jp == 3 else t
        t = w4 if jp == 4 else t
        t = w5 if jp == 5 else t
        w1 = w0 if jp == 1 else w1
        w2 = w0 if jp == 2 else w2
        w3 = w0 if jp == 3 else w3
        w4 = w0 if jp == 4 else w4
        w5 = w0 if jp == 5 else w5
        b[j] = t
        w0 = w1 - lut[j, _KV + 1] * t
        w1 = w2 - lut[j, _KV + 2] * t
        w2 = w3 - lut[j, _KV + 3] * t
        w3 = w4 - lut[j, _KV + 4] * t
        w4 = w5 - lut[j, _KV + 5] * t
        w5 = b[j + LOWER + 1]
    j = n - LOWER - 1
    b[j], b[j + 1], b[j + 2], b[j + 3], b[j + 4], b[j + 5] = w0, w1, w2, w3, w4, w5
    _forward_columns(lut, piv, b, j)
    # back substitution, a0..a10 = b[j], b[j-1], .., b[j-10]
    a0, a1, a2, a3, a4 = b[n - 1], b[n - 2], b[n - 3], b[n - 4], b[n - 5]
    a5, a6, a7, a8, a9, a10 = b[n - 6], b[n - 7], b[n - 8], b[n - 9], b[n - 10], b[n - 11]
    for j in range(n - 1, _KV, -1):
        x = a0 * lut[j, _KV]
        b[j] = x
        a0 = a1 - lut[j, _KV - 1] * x
        a1 = a2 - lut[j, _KV - 2] * x
        a2 = a3 - lut[j, _KV - 3] * x
        a3 = a4 - lut[j, _KV - 4] * x
        a4 = a5 - lut[j, _KV - 5] * x
        a5 = a6 - lut[j, _KV - 6] * x
        a6 = a7 - lut[j, _KV - 7] * x
        a7 = a8 - lut[j, _KV - 8] * x
        a8 = a9 - lut[j, _KV - 9] * x
        a9 = a10 - lut[j, _KV - 10] * x
        a10 = b[j - _KV - 1]
    b[_KV], b[_KV - 1], b[_KV - 2], b[_KV - 3], b[_KV - 4] = a0, a1, a2, a3, a4
    b[_KV - 5], b[_KV - 6], b[_KV - 7], b[_KV - 8], b[_KV - 9] = a5, a6, a7, a8, a9
    b[_KV - 10] = a10
    _backward_columns(lut, b, _KV)


@kernel()
def _forward_columns(lut, piv, b, first):
    """Forward elimination of :func:`band_solve_columns` over the columns ``j >= first``."""
    n = lut.shape[0]
    for j in range(first, n - 1):
        p = piv[j]
        if p != j:
            b[p], b[j] = b[j], b[p]
        bj = b[j]
        for i in range(1, min(LOWER, n - 1 - j) + 1):
            b[j + i] -= lut[j, _KV + i] * bj


@kernel()
def _backward_columns(lut, b, last):
    """Back substitution of :func:`band_solve_columns` over the columns ``j <= last``."""
    for j in range(last, -1, -1):
        bj = b[j] * lut[j, _KV]
        b[j] = bj
        for i in range(1, min(_KV, j) + 1):
            b[j - i] -= lut[j, _KV - i] * bj
