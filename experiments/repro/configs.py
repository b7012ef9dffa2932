"""The older name of :mod:`pijax.experiments.kit.configs` (issue 32 moved the
studies' shared kit out of ``repro/``), for the test files and the benchmark
not yet moved to ``tests/helpers.py`` / the kit. Import the kit instead; this
alias goes once nothing names it (``grep -r experiments.repro.configs``)."""

from pijax.experiments.kit.configs import CONFIGS, SWEEPS, composed, grid, load

__all__ = ["CONFIGS", "SWEEPS", "composed", "grid", "load"]
