"""Kinematic tasks (thesis 6.4) and the README's library example."""

import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import ROOT
from pijax.envs import kinematic

from pijax import dmp, envs
from pijax.task import noiseless_cost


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


@pytest.mark.parametrize("preset,dt_factor", [("lab2010", 0.01), ("pijax2026", 1.0)])
def test_reach_cost_terms_follow_eq_6_28(preset, dt_factor):
    task = kinematic.reach_1dof(kinematic.DMPTaskSettings(preset=preset))
    theta = task.theta_min_jerk
    traj = task.trajectory(theta)
    expected = (
        0.5 * jnp.sum(traj.f[:, 0] ** 2)
        + 5000.0 * dt_factor * task.spec.n_steps * jnp.sum(theta**2)
        + 1e4 * (traj.yd[-1, 0] ** 2 + 10 * (1 - traj.y[-1, 0]) ** 2)
    )
    np.testing.assert_allclose(noiseless_cost(task, theta), expected, rtol=1e-12)


@pytest.mark.parametrize(
    "preset,norm,dt_factor", [("lab2010", 3.0, 0.01), ("pijax2026", 6.0, 1.0)]
)
def test_viapoint_ndof_penalises_missing_the_via_point(preset, norm, dt_factor):
    task = kinematic.viapoint_ndof(kinematic.DMPTaskSettings(preset=preset), dof=3)
    r = task.rollout(jnp.broadcast_to(task.theta_min_jerk, (50, 3, 10)))
    traj = task.trajectory(task.theta_min_jerk)
    ee = kinematic.forward_kinematics(traj.y[30])[-1]
    via = 1e8 * jnp.sum((jnp.array([0.5, 0.5]) - ee) ** 2)
    w = jnp.array([3.0, 2.0, 1.0]) / norm
    np.testing.assert_allclose(
        r.q[30], 0.1 * jnp.sum(w * traj.f[30] ** 2) + via, rtol=1e-12
    )
    np.testing.assert_allclose(task.control_weight, w * dt_factor)
    assert float(r.phi) == 0.0


def test_lab_preset_constants_are_dcp_m():
    s = kinematic.DMPTaskSettings()
    assert s.preset == "lab2010"
    cfg = s.dmp_config(1)
    assert (cfg.alpha_z, cfg.beta_z, cfg.alpha_x) == (25.0, 25.0 / 4, 25.0 / 3)
    assert cfg.dt == 0.01 and cfg.tau == 1.0  # dcp.m: tau = 0.5 / duration
    # centres exp(-alpha_x t), t equally spaced over the 0.5 s movement
    c, h = dmp.kernel_centres(cfg)
    np.testing.assert_allclose(c, np.exp(-25.0 / 3 * np.linspace(0, 0.5, 10)))
    dc = np.abs(np.diff(c))
    np.testing.assert_allclose(h, 1 / (0.55 * np.append(dc, dc[-1])) ** 2)
    with pytest.raises(ValueError, match="preset"):
        kinematic.DMPTaskSettings(preset="bogus")


@pytest.mark.parametrize("preset,passes", [("lab2010", True), ("pijax2026", False)])
def test_viapoint_1dof_optimum_passes_through_g(preset, passes):
    """Thesis 6.4.2: the optimum passes through G = 0.25 at 300 ms.

    The noiseless cost is quadratic in theta (the roll-out is linear in it), so
    one Newton step from any point is the exact optimum; checked by the
    gradient vanishing there.
    """
    task = kinematic.viapoint_1dof(kinematic.DMPTaskSettings(preset=preset))
    f = lambda th: noiseless_cost(task, th)
    grad = jax.jit(jax.grad(f))  # compiled: op by op the roll-outs dominated
    th0 = task.theta_min_jerk
    H = jax.jit(jax.hessian(f))(th0).reshape(10, 10)
    g = grad(th0).reshape(-1)
    th = th0 - jnp.linalg.solve(H, g).reshape(th0.shape)
    grad_rel = jnp.linalg.norm(grad(th)) / jnp.linalg.norm(g)
    assert float(grad_rel) < 1e-8
    y300 = float(task.trajectory(th).y[30, 0])
    if passes:
        assert abs(y300 - 0.25) < 0.01, y300
    else:  # the well-conditioned scaling misses G (0.411)
        assert y300 > 0.35, y300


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
