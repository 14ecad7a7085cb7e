"""Compiled code: the numba kernels of the discrete spheroid and of the BDF step, and their
ahead-of-time build."""
