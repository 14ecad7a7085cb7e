"""Radially symmetric growing spheroid: the full model of Erlich & Recho (numpy + scipy).

The solver's modules are imported on first use, so that ``import symbolic.errors`` (used by
every layer) stays cheap.
"""
