"""Generate :mod:`symbolic._generated`, the numeric functions of the symbolic model.

Every numeric function the package evaluates on the model comes out of one
``sympy.lambdify(args, expr, modules="numpy", cse=True)`` call on an expression derived in
:mod:`symbolic.model`, :mod:`symbolic.reductions` or :mod:`symbolic.phase`. The generated source is
written to ``symbolic/_generated.py`` and committed, so that importing the package (and running the
command-line interface) never imports sympy. ``tests/test_codegen.py`` regenerates the source and
checks that the committed file is identical, so the file cannot drift from the derivation.

The cell kernels of the spheroid (and the growth penalty ``h``) are written a second time, to
``symbolic/_generated_scalar.py``, as scalar functions of :mod:`math` that return tuples: the form
the compiled kernels of :mod:`spheroid.kernels.compiled` hand to ``numba.njit``. Both files come from the
same expressions. The scalar module also holds the cell kernels rewritten in the two exponentials
``|A| = exp(q)`` and ``alpha_theta^2 = exp(2 b)`` (:func:`in_exponentials`): every other
exponential of ``eq:constitutive-law`` and of the growth rates is a product of integer powers of
these two, so a cell costs two exponentials instead of seven.

Regenerate with ``python -m symbolic.codegen``.
"""

from __future__ import annotations

import inspect
import math
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

from . import phase, reductions, spheroid_kernels
from .model import kappa

GENERATED_PATH = Path(__file__).with_name("_generated.py")
SCALAR_PATH = Path(__file__).with_name("_generated_scalar.py")
#: the functions that the compiled spheroid kernels evaluate per cell
SCALAR_NAMES = ("h_logistic", "log_slope_logistic", "cell_values", "cell_partials")
#: the cell kernels of :data:`SCALAR_NAMES` also written in ``exp(q)`` and ``exp(2 b)``
#: (:func:`in_exponentials`), under these names
EXPONENTIAL_NAMES = {"cell_values": "cell_values_exp", "cell_partials": "cell_partials_exp"}
#: ``|A| = exp(q)`` and ``alpha_theta^2 = exp(2 b)``, the arguments of those functions
DET_A = sp.Symbol("det_a", positive=True)
HOOP_SQ = sp.Symbol("hoop_sq", positive=True)


@dataclass(frozen=True)
class Spec:
    """One generated function: its name, arguments, expression and a one-line description."""

    name: str
    args: tuple[sp.Symbol, ...]
    expr: sp.Expr | list
    doc: str


@dataclass(frozen=True)
class Constant:
    """One generated constant: exact sympy value, written as a float with its exact form."""

    name: str
    value: sp.Expr
    doc: str


def _reduced_specs() -> tuple[list[Constant], list[Spec]]:
    bar, sphere = reductions.bar(), reductions.sphere()
    bar_branch, sphere_branch = reductions.bar_branch(), reductions.sphere_branch()
    bar_lateral = reductions.bar_branch_lateral()
    lateral_sq = bar_lateral.parameter
    alpha, alpha_z = reductions.alpha, reductions.alpha_z
    a, J = reductions.sphere_stretch, reductions.detA
    force, pressure = reductions.force, reductions.pressure
    s, sc = phase.s, phase.sc
    constants = [
        Constant("ARGMAX_H", phase.argmax_h(), "g at the maximum of h (from h' = 0)"),
        Constant("H_MAX", phase.h_max(), "maximum of h, h(1/2)"),
        Constant("H_AT_ZERO", phase.h_at_zero(), "h(0) = h(inf), the infimum of h"),
    ]
    specs = [
        Spec("h_logistic", (s, sc), phase.h_logistic(),
             "h(|G|) (eq:h-definition) in s = g/(1+g), sc = 1/(1+g)"),
        Spec("log_slope_logistic", (s, sc), phase.log_slope_logistic(),
             "g h'(g) in s = g/(1+g), sc = 1/(1+g); chi times it is d f / d log g"),
        Spec("bar_alpha", (J, kappa), bar_branch.stretches[alpha],
             "lateral stretch of the loaded bar on its branch, as a function of J = |A|"),
        Spec("bar_alpha_z", (J, kappa), bar_branch.stretches[alpha_z],
             "axial stretch of the loaded bar on its branch, as a function of J = |A|"),
        Spec("bar_force", (J, kappa), bar_branch.load,
             "force F_ext that holds the bar at J = |A| (eq:implicit-alpha-alphaZ)"),
        Spec("bar_dforce", (J, kappa), bar_branch.dload, "d F_ext / dJ along the bar's branch"),
        Spec("bar_fold_polynomial", (kappa,), bar_branch.fold_polynomial,
             "coefficients in J (highest first) of the numerator of d F_ext / dJ; its roots are "
             "the only candidates for a limit load of the bar"),
        Spec("bar_detA_lateral", (lateral_sq, kappa), bar_lateral.stretches[J],
             "J = |A| of the bar in tension as a function of s = alpha^2 in (0, 1]"),
        Spec("bar_force_lateral", (lateral_sq, kappa), bar_lateral.load,
             "force F_ext that holds the bar at s = alpha^2 (tension side, no cancellation)"),
        Spec("bar_dforce_lateral", (lateral_sq, kappa), bar_lateral.dload,
             "d F_ext / ds on the tension side (negative)"),
        Spec("bar_c_hat", (alpha, alpha_z, kappa, force), bar.c_hat,
             "c_hat of the bar (eq:c-bar-definition)"),
        Spec("sphere_pressure", (a, kappa), sphere_branch.load,
             "pressure p_ext that holds the homogeneous sphere at a = |A|^(1/3) "
             "(eq:detA-positive-root)"),
        Spec("sphere_dpressure", (a, kappa), sphere_branch.dload,
             "d p_ext / da along the sphere's branch"),
        Spec("sphere_fold_polynomial", (kappa,), sphere_branch.fold_polynomial,
             "coefficients in a (highest first) of the numerator of d p_ext / da; its roots are "
             "the only candidates for a limit load of the sphere"),
        Spec("sphere_c_hat", (a, kappa, pressure), sphere.c_hat,
             "c_hat of the homogeneous sphere (eq:c-definition), a = |A|^(1/3)"),
    ]
    return constants, specs


def all_specs() -> tuple[list[Constant], list[Spec]]:
    """Every constant and function that goes into the generated module."""
    constants, specs = _reduced_specs()
    more_constants, more_specs = spheroid_kernels.specs()
    more_specs = [Spec(*spec) for spec in more_specs]
    return constants + list(more_constants), specs + more_specs


def in_exponentials(expr: sp.Expr) -> sp.Expr:
    """``expr`` with every ``exp(m q + n b)`` written as ``det_a**m * hoop_sq**(n/2)``
    (:data:`DET_A` ``= exp(q)``, :data:`HOOP_SQ` ``= exp(2 b)``); raises if an exponent is not
    of that form with integers ``m`` and ``n/2``."""
    q, b = spheroid_kernels.q, spheroid_kernels.b

    def power(arg):
        arg = sp.expand(arg)
        m, n = arg.coeff(q), arg.coeff(b)
        if sp.expand(arg - m * q - n * b) != 0 or not (m.is_integer and (n / 2).is_integer):
            raise ValueError(f"exp({arg}) is not a product of integer powers of exp(q), exp(2b)")
        return DET_A**m * HOOP_SQ**(n / 2)

    out = expr.replace(sp.exp, power)
    if out.has(sp.exp):
        raise ValueError(f"an exponential is left in {out}")
    return out


def _exponential_spec(spec: Spec) -> Spec:
    """``spec`` rewritten by :func:`in_exponentials`, with arguments ``(q, det_a, hoop_sq)`` in
    place of ``(q, b)``."""
    b = spheroid_kernels.b
    if spec.args[1] != b:
        raise ValueError(f"{spec.name}: expected arguments (q, b, ...)")
    args = (spec.args[0], DET_A, HOOP_SQ) + spec.args[2:]
    expr = [in_exponentials(e) for e in spec.expr]
    doc = (f"{spec.doc}; in q, det_a = exp(q) and hoop_sq = exp(2 b), same values as "
           f"{spec.name}")
    return Spec(EXPONENTIAL_NAMES[spec.name], args, expr, doc)


def _function_source(spec: Spec, module: str = "numpy") -> tuple[str, set[str]]:
    """Lambdify one spec and return its source, renamed, and the names it uses from ``module``
    (``"numpy"``: list-valued functions of arrays; ``"math"``: tuple-valued scalar functions)."""
    expr = tuple(spec.expr) if module == "math" and isinstance(spec.expr, list) else spec.expr
    func = sp.lambdify(spec.args, expr, modules=module, cse=True)
    source = inspect.getsource(func)
    header, body = source.split("\n", 1)
    header = header.replace("_lambdifygenerated", spec.name)
    doc = textwrap.indent(f'"""{spec.doc}."""\n', "    ")
    namespace = np if module == "numpy" else math
    used = {name for name in func.__code__.co_names if hasattr(namespace, name)}
    return f"{header}\n{doc}{body}", used


def build_source() -> str:
    """The full text of ``_generated.py``."""
    constants, specs = all_specs()
    functions, numpy_names = [], set()
    for spec in specs:
        text, used = _function_source(spec)
        functions.append(text)
        numpy_names |= used
    lines = [
        '"""Numeric functions generated from the symbolic model. DO NOT EDIT.',
        "",
        "Written by ``python -m symbolic.codegen`` from the sympy derivations in :mod:`symbolic`;",
        "``tests/test_codegen.py`` checks that this file matches a fresh generation.",
        '"""',
        "",
        "# ruff: noqa",
    ]
    if numpy_names:
        lines.append(f"from numpy import {', '.join(sorted(numpy_names))}")
    lines.append("")
    for constant in constants:
        exact = sp.nsimplify(constant.value)
        lines.append(f"#: {constant.doc}; exactly {exact}")
        lines.append(f"{constant.name} = {float(exact)!r}")
    lines.append("")
    lines.append(f"__all__ = {[c.name for c in constants] + [s.name for s in specs]!r}")
    lines.append("")
    body = "\n\n".join(functions)
    return "\n".join(lines) + "\n\n" + body


def build_scalar_source() -> str:
    """The full text of ``_generated_scalar.py``: the per-cell functions of
    :data:`SCALAR_NAMES` as scalar :mod:`math` code."""
    _, specs = all_specs()
    by_name = {spec.name: spec for spec in specs}
    chosen = [by_name[name] for name in SCALAR_NAMES]
    chosen += [_exponential_spec(by_name[name]) for name in EXPONENTIAL_NAMES]
    functions, names = [], set()
    for spec in chosen:
        text, used = _function_source(spec, module="math")
        functions.append(text)
        names |= used
    lines = [
        '"""Scalar cell kernels generated from the symbolic model. DO NOT EDIT.',
        "",
        "Written by ``python -m symbolic.codegen`` from the same expressions as",
        ":mod:`symbolic._generated`, as scalar :mod:`math` functions returning tuples, for the",
        "compiled kernels of :mod:`spheroid.kernels.compiled`; ``tests/test_codegen.py`` checks that this",
        "file matches a fresh generation.",
        '"""',
        "",
        "# ruff: noqa",
        f"from math import {', '.join(sorted(names))}",
        "",
        f"__all__ = {[spec.name for spec in chosen]!r}",
        "",
    ]
    return "\n".join(lines) + "\n\n" + "\n\n".join(functions)


def main() -> None:
    from .files import write_text

    write_text(GENERATED_PATH, build_source())
    print(f"wrote {GENERATED_PATH}")
    write_text(SCALAR_PATH, build_scalar_source())
    print(f"wrote {SCALAR_PATH}")


if __name__ == "__main__":
    main()
