"""The model of Erlich & Recho written once in sympy, and the numeric functions generated from it.

Importing this package does not import sympy: the derivations live in :mod:`symbolic.model`,
:mod:`symbolic.reductions`, :mod:`symbolic.phase` and :mod:`symbolic.spheroid_kernels`; their
numeric functions are in the generated module :mod:`symbolic._generated` (numpy only), written by
:mod:`symbolic.codegen`. Beside the model, the bottom layer holds what every layer shares: the
error types and argument checks (:mod:`symbolic.errors`) and the safe reading and atomic writing
of files (:mod:`symbolic.files`, standard library only).
"""
