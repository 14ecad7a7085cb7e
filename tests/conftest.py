"""Shared test configuration: Agg backend, floating-point errors as exceptions, seeded rng,
a deterministic hypothesis profile. Tests marked ``slow`` are deselected by default (pyproject
``addopts``); run them with ``pytest -m slow``."""

import os

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile(
    "deterministic",
    derandomize=True,
    deadline=None,
    max_examples=60,
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
settings.register_profile("thorough", derandomize=False, deadline=None, max_examples=500)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "deterministic"))

# the default run uses numba's just-in-time kernels and never builds the ahead-of-time module of
# spheroid.kernels.aot (a build takes half a minute); tests/test_spheroid_aot.py turns it on where needed
os.environ.setdefault("SIZECONTROL_AOT", "0")


@pytest.fixture(autouse=True)
def _floating_point_errors_raise():
    """Overflow, division by zero and invalid operations are bugs unless a test says otherwise."""
    old = np.seterr(all="raise", under="ignore")
    yield
    np.seterr(**old)


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)



@pytest.fixture(scope="session")
def compiled_kernels():
    """The solver's compiled kernels, compiled (or loaded from numba's disk cache) before a test
    times its calls: the first run of a fresh checkout spends seconds compiling."""
    from spheroid.solver import simulate

    simulate(n=8, t_end=1e-3)
