"""MJX tasks: derivative providers agree, swing-up, and the runner end to end."""

import json

import jax
import jax.numpy as jnp
import numpy as np
from omegaconf import OmegaConf
from pijax.envs.trajopt_tasks import cartpole, pendulum
from pijax.runner import trajopt

from pijax.trajopt import (
    CONVERGED,
    Expansion,
    SolverConfig,
    linearize,
    make_solver,
    solver_params,
    step,
)


def _random_trajectory(task, T, seed):
    rng = np.random.default_rng(seed)
    n, m = task.problem.n_state, task.problem.n_control
    X = jnp.asarray(rng.normal(size=(T + 1, n)))
    U = jnp.asarray(rng.uniform(-1.5, 1.5, size=(T, m)))
    return X, U


def _jit_linearize(problem, expansion, provider):
    return jax.jit(
        lambda X, U, params: linearize(problem, X, U, params, expansion, provider, 2)
    )


def test_mjx_autodiff_matches_native_fd_and_the_pure_jax_twin():
    T = 4
    e = Expansion(1, 0)
    for task, seed in [(pendulum(horizon=T), 0), (cartpole(horizon=T), 1)]:
        X, U = _random_trajectory(task, T, seed)
        problem, params = task.problem, task.params
        a = _jit_linearize(problem, e, "mjx_autodiff")(X, U, params)
        b = _jit_linearize(problem, e, "native_fd")(X, U, params)
        np.testing.assert_allclose(a.fx, b.fx, atol=1e-6, err_msg=task.name)
        np.testing.assert_allclose(a.fu, b.fu, atol=1e-6, err_msg=task.name)
        assert np.max(np.abs(np.asarray(a.fx) - np.eye(a.fx.shape[-1]))) > 1e-3
    # the pure-JAX pendulum is the same step, so plain autodiff agrees too
    mjx_task, jax_task = pendulum(horizon=T), pendulum(horizon=T, dynamics="jax")
    X, U = _random_trajectory(mjx_task, T, 2)
    ref = _jit_linearize(jax_task.problem, e, "autodiff")(X, U, jax_task.params)
    fd = _jit_linearize(mjx_task.problem, e, "native_fd")(X, U, mjx_task.params)
    np.testing.assert_allclose(ref.fx, fd.fx, atol=1e-6)
    np.testing.assert_allclose(ref.fu, fd.fu, atol=1e-6)
    # compiled: an MJX step op by op dispatches (and compiles) each op alone
    x_mjx, x_jax = (
        jax.jit(lambda x, u, t=t: step(t.problem, x, u, 0, t.params))(X[0], U[0])
        for t in (mjx_task, jax_task)
    )
    np.testing.assert_allclose(x_mjx, x_jax, atol=1e-12)


def test_ddp_and_ilqr_swing_up_the_pendulum():
    task = pendulum(horizon=200, dynamics="jax")
    x0, U0 = jnp.asarray(task.x0), task.initial_controls()
    out = {}
    for variant in ("ilqr", "ddp"):
        config = SolverConfig(variant=variant, box="boxqp", max_iterations=300)
        out[variant] = make_solver(task.problem, config)(
            x0, U0, task.params, solver_params()
        )
    for variant, res in out.items():
        assert task.terminal_error(res.X) < 0.05, variant
        assert np.max(np.abs(np.asarray(res.U))) <= 2.0 + 1e-12
    ddp, ilqr = out["ddp"], out["ilqr"]
    assert int(ddp.status) == CONVERGED
    # Gauss-Newton converges linearly here: 756 iterations to the certificate
    # with step sizes capped at 1, 166 with the line search's extrapolation
    # (pijax.trajopt.solver._extrapolate); certified at DDP's optimum, from
    # above (the certificate stops a linearly converging solve early)
    assert int(ilqr.status) == CONVERGED
    assert float(ddp.cost) < float(ilqr.cost) < (1 + 1e-6) * float(ddp.cost)


def test_runner_writes_metrics_and_plots(tmp_path):
    cfg = OmegaConf.create(
        {
            "task": {"name": "pendulum", "updates": 1, "horizon": 40},
            "algo": {"name": "ilqr", "derivatives": "native_fd", "max_iterations": 30},
            "seed": 0,
            "x64": True,
        }
    )
    metrics = trajopt.run(cfg, tmp_path)
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("final_cost", "iterations", "converged", "wall_time_s", "task_metrics"):
        assert key in on_disk
    assert on_disk["final_cost"] == metrics["final_cost"]
    assert on_disk["config"]["task"]["horizon"] == 40
    assert metrics["final_cost"] < metrics["cost_history"][0]
    assert metrics["task_metrics"]["mean"]["terminal_state_error"] >= 0.0
    assert (tmp_path / "trajectories.png").stat().st_size > 0
    assert (tmp_path / "cost.png").stat().st_size > 0
