"""pijax: batched path-integral and DDP trajectory optimisation in JAX."""

from pijax import _xla  # noqa: F401  (sets XLA_FLAGS before JAX's backend starts)
