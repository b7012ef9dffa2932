"""Kinematic tasks (thesis 6.4) and the README's library example."""

import pathlib
import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import envs
from envs import kinematic
from pijax.task import noiseless_cost

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("dof", [1, 2, 10, 50])
def test_semicircle_goal_puts_the_end_effector_on_the_y_axis(dof):
    a = kinematic.semicircle_angle(dof)
    pts = kinematic.forward_kinematics(jnp.full(dof, a))
    assert abs(float(pts[-1, 0])) < 1e-9
    assert float(pts[-1, 1]) > 0
    if dof == 2:
        np.testing.assert_allclose(a, np.pi / 3)


def test_forward_kinematics_of_a_straight_arm():
    pts = kinematic.forward_kinematics(jnp.zeros(4))
    np.testing.assert_allclose(pts[:, 0], [0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(pts[:, 1], 0)


def test_reach_cost_terms_follow_eq_6_28():
    task = kinematic.reach_1dof()
    theta = task.theta_min_jerk
    traj = task.trajectory(theta)
    expected = (
        0.5 * jnp.sum(traj.f[:, 0] ** 2)
        + 5000.0 * task.spec.n_steps * jnp.sum(theta**2)
        + 1e4 * (traj.yd[-1, 0] ** 2 + 10 * (1 - traj.y[-1, 0]) ** 2)
    )
    np.testing.assert_allclose(noiseless_cost(task, theta), expected, rtol=1e-12)


def test_viapoint_ndof_penalises_missing_the_via_point():
    task = kinematic.viapoint_ndof(dof=3)
    r = task.rollout(jnp.broadcast_to(task.theta_min_jerk, (50, 3, 10)))
    traj = task.trajectory(task.theta_min_jerk)
    ee = kinematic.forward_kinematics(traj.y[30])[-1]
    via = 1e8 * jnp.sum((jnp.array([0.5, 0.5]) - ee) ** 2)
    w = jnp.array([3.0, 2.0, 1.0]) / 6.0
    np.testing.assert_allclose(
        r.q[30], 0.1 * jnp.sum(w * traj.f[30] ** 2) + via, rtol=1e-12
    )
    np.testing.assert_allclose(task.control_weight, w)
    assert float(r.phi) == 0.0


def test_registry_builds_tasks_from_config_keys():
    t = envs.make_task("viapoint_ndof", name="viapoint_ndof", updates=5, dof=2, dt=0.02)
    assert t.spec.n_dof == 2 and t.spec.n_steps == 25
    with pytest.raises(ValueError, match="bad settings"):
        envs.make_task("reach_1dof", bogus=1)


def test_initial_parameters_are_perturbed_min_jerk_per_run():
    task = kinematic.reach_1dof()
    a = task.initial_theta(jax.random.PRNGKey(0))
    b = task.initial_theta(jax.random.PRNGKey(1))
    assert not np.allclose(a, b)
    np.testing.assert_allclose(
        np.std(np.asarray(a - task.theta_min_jerk)), 0.1, rtol=0.8
    )


def test_readme_library_example_runs_and_learns(capsys):
    text = (ROOT / "README.md").read_text()
    code = re.findall(r"```python\n(.*?)```", text, re.S)[0]
    assert len(code.strip().splitlines()) <= 20
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    final = float(namespace["info"].eval_cost)
    initial = float(noiseless_cost(namespace["task"], namespace["task"].theta_min_jerk))
    assert final < 0.1 * initial


def test_public_api_is_explicit_and_importable():
    import pijax

    assert len(pijax.__all__) == len(set(pijax.__all__))
    missing = [name for name in pijax.__all__ if not hasattr(pijax, name)]
    assert missing == []
    for name in ("make_pi2", "make_reinforce", "make_solver", "make_pi_control", "dmp"):
        assert name in pijax.__all__
