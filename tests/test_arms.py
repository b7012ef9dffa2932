"""Arm tasks with gain schedules (envs/arms.py, envs/physics.py, envs/brax_envs.py)."""

import dataclasses

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from helpers import ROOT, composed
from omegaconf import OmegaConf
from pijax.envs import arms, physics

from pijax import envs
from pijax.learner import make_run
from pijax.pi2 import PI2Config, make_pi2, pi2_params
from pijax.task import noiseless_cost


def short_arm3(backend="native", duration=0.3):
    s = dataclasses.replace(arms.ArmSettings(), duration=duration, physics=backend)
    vias = (duration / 3, 2 * duration / 3, 0.9 * duration)
    return arms.arm3_waypoints(s, via_times=vias)


def short_door(backend="native"):
    return arms.door(
        dataclasses.replace(arms.ArmSettings(), duration=0.3, physics=backend)
    )


def noisy_thetas(task, key, lead):
    th = task.initial_theta(key)
    N = task.spec.n_steps
    scale = jnp.concatenate(
        [jnp.full((task.n_joints, 1), 0.3), jnp.full((task.n_joints, 1), 3.0)]
    )
    eps = jax.random.normal(key, lead + (N,) + th.shape) * scale
    return th + eps


def test_mjx_and_native_give_the_same_trajectories():
    """Door model: gravity compensation, joint limits, hinge friction, contacts."""
    tasks = {b: short_door(b) for b in physics.BACKENDS}
    theta_t = noisy_thetas(tasks["mjx"], jax.random.PRNGKey(3), (2,))
    out = {}
    for b, task in tasks.items():
        out[b] = jax.jit(jax.vmap(lambda th, t=task: t.simulate(th)[0]))(theta_t)
    # Contacts and dry friction are solved iteratively (MJX and C differ in
    # their solver internals), so agreement is to solver tolerance.
    np.testing.assert_allclose(out["mjx"].qpos, out["native"].qpos, atol=5e-4)
    np.testing.assert_allclose(out["mjx"].ee, out["native"].ee, atol=5e-4)
    before_contact = slice(0, 40)
    np.testing.assert_allclose(
        out["mjx"].qpos[:, before_contact],
        out["native"].qpos[:, before_contact],
        atol=1e-9,
    )
    assert float(jnp.max(jnp.abs(out["native"].qpos[0] - out["native"].qpos[1]))) > 1e-3
    assert float(jnp.max(out["native"].qpos[:, -1, 7])) > 1e-3  # the door was pushed


def test_native_rollout_matches_learner_batching():
    """A rollout alone equals the same rollout in a (runs x rollouts) vmapped batch."""
    task = short_arm3("native")
    theta_t = noisy_thetas(task, jax.random.PRNGKey(0), (2, 3))
    batch = jax.jit(jax.vmap(jax.vmap(task.rollout)))(theta_t)
    single = jax.jit(task.rollout)(theta_t[1, 2])
    np.testing.assert_allclose(batch.q[1, 2], single.q, rtol=1e-12, atol=1e-12)
    assert not np.allclose(batch.q[0, 0], single.q)


def test_gains_are_clipped_to_their_bounds():
    task = short_arm3()
    N, D, B = task.spec.n_steps, task.spec.n_dof, task.spec.n_basis
    theta_t = jax.random.normal(jax.random.PRNGKey(1), (N, D, B)) * 100.0
    kp, kd = task.gains(theta_t)
    assert np.all(np.asarray(kp) >= task.k_min - 1e-12)
    assert np.all(np.asarray(kp) <= task.k_max + 1e-12)
    assert np.any(np.isclose(kp, task.k_min)) and np.any(np.isclose(kp, task.k_max))
    raw = np.einsum("nb,njb->nj", task.gain_phi, theta_t[:, task.n_joints :])
    inside = (raw > task.k_min) & (raw < task.k_max)
    np.testing.assert_allclose(np.asarray(kp)[inside], raw[inside], rtol=1e-12)
    np.testing.assert_allclose(kd, task.xi * np.sqrt(kp), rtol=1e-12)
    # a constant theta gives a constant gain (normalised basis, eq. 6.9)
    kp0, _ = task.gains(jnp.broadcast_to(task.initial_theta(None), (N, D, B)))
    np.testing.assert_allclose(kp0, 6.0, rtol=1e-12)


def test_affine_actuator_pd_equals_explicit_pd():
    """Three affine actuators == ``u = K_P (q_d - q) + K_D (qd_d - qd)`` per step."""
    task = short_arm3()
    N = task.spec.n_steps
    theta_t = noisy_thetas(task, jax.random.PRNGKey(2), ())
    ctrl, ref, kp, kd = task.controls(theta_t)
    qpos = np.asarray(task.physics.native_batch(np.asarray(ctrl))[0])
    m, d = task.model, mujoco.MjData(task.model)
    d.qpos[:] = task.physics.qpos0
    q_ref, qd_ref = np.asarray(ref.y), np.asarray(ref.yd)
    kp, kd = np.asarray(kp), np.asarray(kd)
    explicit = [d.qpos.copy()]
    for i in range(N):
        d.ctrl[:] = 0.0
        u = physics.explicit_pd_torque(
            kp[i], kd[i], q_ref[i], qd_ref[i], d.qpos, d.qvel
        )
        d.qfrc_applied[:] = u
        mujoco.mj_step(m, d)
        explicit.append(d.qpos.copy())
    explicit = np.asarray(explicit)
    np.testing.assert_allclose(qpos, explicit, atol=1e-12)
    assert np.max(np.abs(explicit[-1] - explicit[0])) > 1e-2  # it moved


def test_pi2_lowers_the_cost_of_a_short_arm_task():
    task = short_arm3("native", duration=0.5)
    learner = make_pi2(PI2Config(n_rollouts=4), task)
    params = pi2_params(jnp.asarray([0.1] * 3 + [1.0] * 3))
    theta0 = task.initial_theta(jax.random.PRNGKey(0))
    state = learner.init(jax.random.PRNGKey(1), theta0, params)
    state, info = jax.jit(make_run(learner, task, 12))(state, params)
    c0 = float(noiseless_cost(task, theta0))
    costs = np.asarray(info.eval_cost)
    assert np.all(np.isfinite(costs)) and int(np.sum(info.nan_rollouts)) == 0
    assert costs[-1] < 0.7 * c0, (c0, costs)


def test_unknown_backend_and_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="backend"):
        arms.arm3_waypoints(dataclasses.replace(arms.ArmSettings(), physics="gpu"))
    with pytest.raises(ValueError, match="q_start"):
        arms.arm3_waypoints(q_start=(0.0, 0.3))
    with pytest.raises(ValueError, match="way-point"):
        arms.arm3_waypoints(via_times=(0.4, 0.8, 2.5))


def test_registry_and_pi2_config_pick_the_thesis_settings():
    door_cfg = composed(["task=door", "algo=pi2"])
    kin_cfg = composed(["task=reach_1dof", "algo=pi2"])
    algo = door_cfg["algo"]
    assert (algo["rollouts"], algo["reuse"], algo["decay"]) == (5, 5, 0.99)
    assert len(algo["noise"]) == 14
    assert algo["anneal"] == "geometric"  # 6.7.1: sigma 0.99^n
    # the kinematic tasks: PI2 as the lab runs it (issue 29)
    kin = kin_cfg["algo"]
    assert (kin["rollouts"], kin["reuse"], kin["anneal"]) == (10, 5, "linear")
    tuned = OmegaConf.load(ROOT / "configs/tuned/pi2_reach_1dof.yaml").noise
    assert kin_cfg["algo"]["decay"] == 1.0 and kin_cfg["algo"]["noise"] == tuned
    task = envs.make_task("door", **door_cfg["task"])
    assert task.spec.n_dof == 14 and task.spec.n_steps == 1000
    np.testing.assert_allclose(task.init_gains, [30, 30, 15, 15, 5, 5, 5])


def test_brax_env_steps():
    import brax.envs
    import pijax.envs.brax_envs  # noqa: F401  (registers the environments)

    env = brax.envs.get_environment("pijax_arm3_waypoints")
    J = 3
    action = jnp.concatenate([jnp.full(J, 0.2), jnp.ones(J)])  # q_d = q0 + 0.2, K_max

    @jax.jit
    def episode(key):  # one compile: reset, then 50 steps
        state = env.reset(key)
        return jax.lax.fori_loop(0, 50, lambda _, s: env.step(s, action), state)

    state = episode(jax.random.PRNGKey(0))
    assert int(state.info["step"]) == 50
    assert env.action_size == 2 * J and state.obs.shape == (2 * J + 1,)
    moved = np.asarray(state.pipeline_state.qpos) - np.asarray(env.task.q_start)
    assert np.all(moved > 0.0)  # every joint moves toward its raised set point
    kp = env.task.k_max.sum() / env.task.spec.n_steps
    np.testing.assert_allclose(float(state.reward), -kp, rtol=1e-9)
