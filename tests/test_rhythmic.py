"""Rhythmic DMPs end to end: the imitation fit reproduces a periodic
demonstration, returns to the limit cycle from a perturbed start, and the
rhythmic task runs from the CLI."""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import run_cli

from pijax import dmp, envs, rhythmic
from pijax.task import control_cost, noiseless_cost

_fit = jax.jit(rhythmic.fit, static_argnums=0)
_rollout = jax.jit(dmp.rhythmic_rollout, static_argnums=0)


def _demo(dt):
    t = np.arange(round(1.0 / dt)) * dt  # one period of 1 s
    return np.stack(
        [
            np.sin(2 * np.pi * t) + 0.3 * np.sin(6 * np.pi * t),
            0.5 * np.cos(2 * np.pi * t) - 0.2 * np.sin(4 * np.pi * t),
        ],
        axis=1,
    )


def _rmse_per_period(cfg, y0, demo):
    theta, anchor = _fit(cfg, demo)
    y = np.asarray(_rollout(cfg, y0, anchor, theta).y)
    P = demo.shape[0]
    return np.array(
        [rhythmic.periodic_rmse(y[: (k + 1) * P + 1], demo) for k in range(3)]
    )  # [period, DOF]


@pytest.mark.parametrize(
    "n_basis, width, tol",
    [(20, 5.0, 1e-6), (10, 2.5, 1e-3)],  # measured: ~1e-9 and 3.9e-4
)
def test_fit_reproduces_a_two_dof_periodic_demonstration(n_basis, width, tol):
    cfg = dmp.RhythmicDMPConfig(
        n_dof=2, n_basis=n_basis, width=width, dt=0.01, period=1.0, duration=3.0
    )
    demo = _demo(cfg.dt)
    err = _rmse_per_period(cfg, demo[0], demo)
    assert np.all(err[2] < tol), err
    # the first period carries the transient from rest (the demo is not at rest)
    assert np.all(err[0] > err[2])


def test_returns_to_the_limit_cycle_from_a_perturbed_start():
    cfg = dmp.RhythmicDMPConfig(
        n_dof=2, n_basis=20, width=5.0, dt=0.01, period=1.0, duration=3.0
    )
    demo = _demo(cfg.dt)
    err = _rmse_per_period(cfg, demo[0] + np.array([0.5, -0.4]), demo)
    assert np.all(err[0] > 0.03), err  # far from the cycle at first ...
    assert np.all(err[2] < 1e-6), err  # ... and back on it two periods later
    assert np.all(err[1] < err[0])


def test_fit_refuses_bad_input():
    cfg = dmp.RhythmicDMPConfig(n_dof=2, dt=0.003, period=1.0)
    with pytest.raises(ValueError, match="multiple of dt"):
        rhythmic.fit(cfg, np.zeros((333, 2)))
    cfg = dmp.RhythmicDMPConfig(n_dof=2, dt=0.01, period=1.0)
    with pytest.raises(ValueError, match="one period"):
        rhythmic.fit(cfg, np.zeros((150, 2)))


def test_task_cost_is_acceleration_via_point_and_control():
    task = envs.make_task("rhythmic_viapoint")
    s = task.settings
    theta = task.theta_demo
    traj = jax.jit(task.trajectory)(theta)
    y, ydd = np.asarray(traj.y), np.asarray(traj.ydd[:-1])
    miss = np.linalg.norm(y[task.via_states] - np.asarray(s.via), axis=1)
    theta_t = jnp.broadcast_to(theta, (task.spec.n_steps,) + theta.shape)
    expected = (
        0.5 * s.w_acc * np.sum(ydd**2)
        + s.w_via * np.sum(miss**2)
        + float(jnp.sum(control_cost(theta_t, task.control_weight)))
    )
    cost = float(jax.jit(lambda th: noiseless_cost(task, th))(theta))
    np.testing.assert_allclose(cost, expected, rtol=1e-10)
    # via-point states at t_via + c T: steps 25, 125, 225 of dt = 0.01
    np.testing.assert_array_equal(task.via_states, [25, 125, 225])
    # the demonstration (a circle of radius 0.5) misses G = (0, 0.8) by 0.3
    np.testing.assert_allclose(miss[1:], 0.3, atol=1e-3)


@pytest.mark.slow
def test_runner_learns_the_rhythmic_task(tmp_path):
    out = tmp_path / "run"
    r = run_cli(
        "task=rhythmic_viapoint",
        "algo=pi2",
        "runs=2",
        "updates=10",
        "checkpoint_every=10",
        "progress=false",
        f"hydra.run.dir={out}",
        cwd=tmp_path,
        timeout=300,
    )
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    curve = np.asarray(m["learning_curve"])
    assert m["task"] == "rhythmic_viapoint" and m["nan_rollouts"] == 0
    assert np.all(np.isfinite(curve)) and curve[-1] < curve[0]
    assert (out / "trajectory.png").exists() and (out / "learning_curve.png").exists()
