"""pijax.trajopt.memory: the solve's memory estimate from its tensor shapes
(issue 32: the estimate lives next to the shapes; the runner forwards)."""

from __future__ import annotations

import numpy as np
import pytest

from pijax.trajopt import memory, solver_params


def _per_step(n: int, m: int) -> int:
    """Numbers per step, counted from the arrays' shapes."""
    f = np.zeros((n, n + m))  # f_x | f_u
    l2 = np.zeros((n + m, n + m))  # l_xx, l_xu, l_uu
    gains = np.zeros((m, n + 1))  # K | k
    traj = np.zeros(n + m)  # x, u
    return f.size + l2.size + gains.size + traj.size


@pytest.mark.parametrize("n, m, T", [(3, 2, 100), (4, 1, 200), (12, 7, 80)])
def test_solver_bytes_counts_the_arrays_of_every_step(n, m, T):
    need, formula = memory.solver_bytes(n, m, T, variant="ilqr", itemsize=8)
    assert need == memory.TEMPORARIES * 8 * T * _per_step(n, m)
    assert f"T={T}" in formula and f"n={n}, m={m}" in formula
    # DDP / SDDP hold the second-order dynamics terms f_xx, f_xu, f_uu too
    fxx = np.zeros((n, n + m, n + m)).size
    for variant in ("ddp", "sddp"):
        second, _ = memory.solver_bytes(n, m, T, variant=variant, itemsize=8)
        assert second - need == memory.TEMPORARIES * 8 * T * fxx
    # a parallel line search holds every step size's copy at once: the
    # library's default alphas unless given
    default = len(solver_params().alphas)
    par, _ = memory.solver_bytes(n, m, T, variant="ilqr", line_search="parallel")
    assert par == need * default
    three, _ = memory.solver_bytes(
        n, m, T, variant="ilqr", line_search="parallel", n_alphas=3, itemsize=4
    )
    assert three == need * 3 // 2


def test_pi_control_bytes_counts_the_sampled_trajectories():
    need, formula = memory.pi_control_bytes(4, 1, 200, samples=512, itemsize=4)
    assert need == memory.TEMPORARIES * 4 * np.zeros((512, 200, 5)).size
    assert "samples" in formula
