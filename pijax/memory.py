"""Memory estimate of a batch of episodic learning runs, from its tensor shapes.

A guard for callers (the ``pijax-run`` runner refuses a run above its memory
limit before building the task or compiling anything); the model-based
solvers' estimates are :mod:`pijax.trajopt.memory`. Shapes: ``R`` runs
(:func:`pijax.engine.run_batched` vmaps over them), ``K`` roll-outs per update
(the new ones plus the reused elites, :class:`pijax.learner.Samples`), and a
task's roll-out shape ``(N, D, B)``: time steps, degrees of freedom, basis
functions (the ``size`` of :class:`pijax.envs.TaskEntry`).

Per roll-out, the reference path of an update holds ``[N, D, B]`` arrays: the
parameters ``theta_t = theta + eps_t`` and the exploration ``eps_t``
(:class:`pijax.learner.Samples`), the basis vectors ``g_t``
(:class:`pijax.learner.Batch`) and the projected exploration ``M_t eps_t``
(thesis eq. 6.24) or a temporary of its size: :data:`TENSORS_PER_ROLLOUT`.

Measured against XLA's own count of one compiled update of PI2
(``memory_analysis().temp_size_in_bytes``, CPU, ``K + E = 6 + 2``): on the
reference path 1.09 times the estimate (``viapoint_ndof``, ``dof=3``,
``(N, D, B) = (50, 3, 10)``) and 1.00 times (``reach_1dof``, ``(30, 1, 10)``);
PI2's structured-noise fast path (the default where it applies) forms no
``[K, N, D, B]`` array and held 0.20 and 0.37 times it, so there the
estimate is conservative.
"""

from __future__ import annotations

# [N, D, B] arrays per roll-out of an update: theta_t, eps_t, g_t, M_t eps_t
TENSORS_PER_ROLLOUT = 4


def policy_search_bytes(
    size: tuple[int, int, int],
    *,
    runs: int,
    rollouts: int,
    reuse: int = 0,
    itemsize: int = 4,
) -> tuple[int, str]:
    """Bytes of the roll-out tensors of one update of all runs, and the formula.

    ``R x K x N x D x B x itemsize x TENSORS_PER_ROLLOUT`` with
    ``K = rollouts + reuse``.

    Args:
        size: the task's roll-out shape ``(N, D, B)``.
        runs: independent runs ``R`` (vmapped: all in memory at once).
        rollouts: new roll-outs per update; reuse: elites re-evaluated.
        itemsize: bytes of a number (8 in float64).
    """
    n, d, b = size
    k = rollouts + reuse
    need = runs * k * n * d * b * itemsize * TENSORS_PER_ROLLOUT
    formula = (
        f"runs x rollouts x N={n} x D={d} x B={b} x {TENSORS_PER_ROLLOUT} "
        "arrays x bytes"
    )
    return need, formula
