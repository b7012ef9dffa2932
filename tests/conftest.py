"""Test configuration.

The whole test process runs in float64 (``jax_enable_x64``): analytic checks
(Riccati, exact DMP fits) are asserted at 1e-8, and one process cannot mix
float32 and float64 JAX. ``import pijax`` first so that its XLA flag is set
before JAX's backend starts.
"""

import jax  # noqa: E402

import pijax  # noqa: F401

jax.config.update("jax_enable_x64", True)
