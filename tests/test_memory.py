"""pijax.trajopt.memory and pijax.memory: the memory estimates of a solve and of
a batch of learning runs, from their tensor shapes (issue 32: the estimates
live next to the shapes; the runner compares them with its limit)."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from pijax import envs
from pijax import memory as policy_memory
from pijax.learner import make_batch
from pijax.pi2 import PI2Config, make_pi2, pi2_params, projected_noise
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


def test_policy_search_bytes_counts_the_reference_paths_rollout_arrays():
    """The estimate's ``[K, N, D, B]`` arrays are the ones an update holds:
    PI2's reference path on ``reach_1dof`` (``K + E = 6 + 2`` roll-outs) forms
    ``theta_t``, ``eps``, ``g_t`` and ``M_t eps_t`` of that shape, with
    ``(N, D, B)`` the task entry's ``size`` computed from the config alone."""
    kw = {"duration": 0.3}
    size = envs.TASKS["reach_1dof"].size(kw)
    task = envs.make_task("reach_1dof", **kw)
    config = PI2Config(n_rollouts=6, n_reuse=2, structured=False)
    learner = make_pi2(config, task)
    params = pi2_params(noise=0.1, task=task)
    key = jax.random.PRNGKey(0)

    def arrays_of_an_update(key):
        state = learner.init(key, task.initial_theta(key), params)
        _, samples = learner.ask(state, params)
        batch = make_batch(task, samples)
        noise = projected_noise(batch.basis, batch.eps)
        return batch.theta_t, batch.eps, batch.basis, noise

    arrays = jax.eval_shape(arrays_of_an_update, key)  # shapes: nothing computed
    assert len(arrays) == policy_memory.TENSORS_PER_ROLLOUT
    assert all(a.shape == (8, *size) for a in arrays)
    itemsize = arrays[0].dtype.itemsize
    need, formula = policy_memory.policy_search_bytes(
        size, runs=3, rollouts=6, reuse=2, itemsize=itemsize
    )
    assert need == 3 * sum(np.prod(a.shape) * a.dtype.itemsize for a in arrays)
    assert f"N={size[0]} x D={size[1]} x B={size[2]}" in formula
