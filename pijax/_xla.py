"""The one place where pijax sets XLA flags.

jaxlib's default CPU fusion emitters make MJX pathologically slow on kinematic
chains (a 7-link chain ran ~60x slower here; see
``benchmarks/xla_fusion_flag.py``). XLA reads ``XLA_FLAGS`` when its backend
starts (at the first computation, not at ``import jax``), so setting it when
pijax is imported is enough as long as no JAX computation ran before. A user
who already set ``XLA_FLAGS`` keeps exactly what they set.
"""

from __future__ import annotations

import os

CPU_FUSION_FLAG = "--xla_cpu_use_fusion_emitters=false"


def configure_xla() -> bool:
    """Set ``XLA_FLAGS`` to disable CPU fusion emitters unless the user set it.

    Returns:
        True if pijax set the flag, False if ``XLA_FLAGS`` was already present.
    """
    if "XLA_FLAGS" in os.environ:
        return False
    os.environ["XLA_FLAGS"] = CPU_FUSION_FLAG
    return True


FLAG_SET_BY_PIJAX = configure_xla()
