"""Test configuration.

The whole test process runs in float64 (``jax_enable_x64``): analytic checks
(Riccati, exact DMP fits) are asserted at 1e-8, and one process cannot mix
float32 and float64 JAX. ``import pijax`` first so that its XLA flag is set
before JAX's backend starts.

The runner turns on JAX's persistent compilation cache in the user's cache
folder (``compile_cache: auto``); the tests point ``XDG_CACHE_HOME`` at a
temporary folder of this process instead (inherited by the CLI subprocesses it
starts), so a test run never writes to, or reads stale programs from, the
user's own cache.
"""

import os
import tempfile

import jax  # noqa: E402
import pytest

import pijax  # noqa: F401

os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="pijax-test-cache-")
jax.config.update("jax_enable_x64", True)


@pytest.fixture(autouse=True)
def _float64_stays_on(request):
    """A test that switches float64 off (as the runner does for a float32 job)
    must restore it: later tests of the same worker would otherwise run in
    float32 and fail far from the cause. Restore it and name the culprit."""
    yield
    if not jax.config.jax_enable_x64:
        jax.config.update("jax_enable_x64", True)
        pytest.fail(f"{request.node.nodeid} left jax_enable_x64 off", pytrace=False)
