"""The robot-dog gap jump (thesis 6.4.4): model, backends, cost, bad input."""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from pijax.envs import gap_jump as gj
from pijax.envs import gap_jump_model as gm

from pijax.learner import update
from pijax.pi2 import PI2Config, make_pi2, pi2_params

SHORT = {"duration": 0.3}  # stance and crouch only: contacts, no jump; cheap


def test_model_numbers_and_mjx_contact_pairs():
    from mujoco.mjx._src.collision_driver import geom_pairs, has_collision_fn

    m = gm.build_model(gap=0.2)
    assert m.nu == 36 and m.nq == 19 and m.nv == 18
    assert m.body_subtreemass[m.body("torso").id] == pytest.approx(2.44, abs=1e-6)
    hinges = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    assert len(hinges) == 12 and all(m.jnt_limited[j] for j in hinges)
    assert np.allclose(m.jnt_actfrcrange[hinges], [-5.0, 5.0])
    far = m.geom("platform_far")
    assert far.pos[0] - far.size[0] == pytest.approx(0.2)  # gap width
    pairs = list(geom_pairs(m))
    assert pairs, "no contact pairs"
    for g1, g2, _ in pairs:  # every contact pair has an MJX collision function
        t1, t2 = sorted((int(m.geom_type[g1]), int(m.geom_type[g2])))
        assert has_collision_fn(mujoco.mjtGeom(t1), mujoco.mjtGeom(t2))


def test_leg_ik_inverts_forward_kinematics():
    for sign in (-1.0, 1.0):
        hip, knee = gj.leg_ik(np.array([0.03]), np.array([-0.12]), sign)
        assert gm.foot_offset(hip[0], knee[0]) == pytest.approx(0.03, abs=1e-12)
        h = gm.stance_height(hip[0], knee[0]) - gm.DOG.foot_radius
        assert h == pytest.approx(0.12, abs=1e-12)
        assert np.sign(knee[0]) == sign


@pytest.mark.slow
def test_native_and_mjx_give_the_same_initial_cost():
    """Same model, same controls: the whole 1.0 s demonstration (stance,
    push-off, flight, landing on the far platform) gives the same cost and
    final nose position on both backends, to 1e-9 relative and 1e-9 m in
    float64 (measured: ~1e-15; results/gap_jump/README.md)."""

    def cost_and_nose(task, theta):  # one traced roll-out per backend
        sim = task.simulate(theta)
        q, phi = task.cost_terms(sim)  # the parameter cost is backend-free
        return jnp.sum(q) + phi, gj.nose_x(sim.qpos[-1], task.geometry.body_size[0])

    out = {}
    for backend in ("native", "mjx"):
        task = gj.make_gap_jump(physics=backend)
        theta = task.initial_theta(jax.random.PRNGKey(0))
        fn = jax.jit(functools.partial(cost_and_nose, task))
        out[backend] = tuple(float(v) for v in fn(theta))
    (c_nat, x_nat), (c_mjx, x_mjx) = out["native"], out["mjx"]
    assert np.isfinite(c_nat) and x_nat > 0.3  # the jump lands on the far side
    assert c_mjx == pytest.approx(c_nat, rel=1e-9)
    assert x_mjx == pytest.approx(x_nat, abs=1e-9)


def test_servo_reference_interpolates_the_dmp_samples():
    a = jnp.asarray(np.random.default_rng(0).normal(size=(4, 2)))
    y = np.asarray(gj.servo_reference(a, 5))
    assert y.shape == (15, 2)
    np.testing.assert_allclose(y[::5], np.asarray(a[:-1]), rtol=1e-12)
    np.testing.assert_allclose(y[2], np.asarray(0.6 * a[0] + 0.4 * a[1]), rtol=1e-12)
    np.testing.assert_array_equal(np.asarray(gj.servo_reference(a, 1)), a[:-1])


def test_cost_matches_eqs_6_34_to_6_37():
    task = gj.make_gap_jump(**SHORT)
    s = task.settings
    theta = jnp.asarray(task.theta_demo)
    sim = task.simulate(theta)
    q, phi = task.cost_terms(sim)
    qpos = np.asarray(sim.qpos)
    d = mujoco.MjData(task.model)
    d.qpos[:] = qpos[-1]
    mujoco.mj_kinematics(task.model, d)
    x_nose = d.site("nose").xpos[0]  # the model's nose site, not the formula
    assert float(phi) == pytest.approx(s.w_goal * (task.goal - x_nose) ** 2, rel=1e-9)
    # roll and yaw of the body from its rotation matrix (ZYX Euler angles)
    R = np.array([np.asarray(d.xmat[task.model.body("torso").id]).reshape(3, 3)])
    roll, yaw = np.arctan2(R[:, 2, 1], R[:, 2, 2]), np.arctan2(R[:, 1, 0], R[:, 0, 0])
    r_roll, r_yaw = gj.quat_roll_yaw(jnp.asarray(qpos[-1:, 3:7]))
    assert np.allclose([r_roll[0], r_yaw[0]], [roll[0], yaw[0]], atol=1e-9)
    f = np.asarray(sim.ref.f)
    S = task.substeps  # roll and yaw at the DMP steps t_1 .. t_N
    assert S == 5 and qpos.shape[0] == S * f.shape[0] + 1
    roll_t, yaw_t = (np.asarray(a) for a in gj.quat_roll_yaw(sim.qpos[S::S, 3:7]))
    want = (
        100 * np.maximum(np.abs(roll_t) - 0.3, 0) ** 2
        + 100 * np.maximum(np.abs(yaw_t) - 0.1, 0) ** 2
        + 1e-6 * s.a1_unit * np.sum(f**2, axis=1)
    )
    assert np.allclose(np.asarray(q), want, rtol=1e-12)
    assert np.allclose(task.control_weight, 1e-8)  # 0.5 a2 theta^T theta via PI2


def test_rule_2_lab2010_constants_and_step_scaling():
    """tau = duration / 0.5 and alpha_x = alpha_z / 3 (lab2010); a DMP step
    of 20 ms halves the steps and doubles each running term's weight, so a
    constant per-step term sums to the same cost."""
    s = gj.GapJumpSettings()
    assert s.time_constant == pytest.approx(2.0) and s.dmp_config().tau == 2.0
    assert s.alpha_x == pytest.approx(25.0 / 3.0)
    short = gj.GapJumpSettings(duration=0.4)
    assert short.time_constant == pytest.approx(0.8)
    coarse = gj.make_gap_jump(dmp_dt=0.02, **SHORT)
    assert coarse.settings.cost_scale == pytest.approx(2.0)
    np.testing.assert_allclose(coarse.control_weight, 2e-8)
    # the forcing term of one constant f sums to the same cost on both grids
    sims = {}
    for task in (gj.make_gap_jump(**SHORT), coarse):
        n = task.spec.n_steps
        ref = task.reference(jnp.zeros((n, 12, task.spec.n_basis)))
        f = jnp.ones_like(ref.f)
        sim = gj.JumpSim(
            jnp.zeros((n * task.substeps + 1, 19)).at[:, 3].set(1.0), ref._replace(f=f)
        )
        sims[n] = float(jnp.sum(task.running_terms(sim)["acceleration"]))
    a, b = sims.values()
    assert a == pytest.approx(b, rel=1e-12) and a > 0
    assert gj.GapJumpSettings(alpha_x=4.0, time_constant=1.0).alpha_x == 4.0


@pytest.fixture(scope="module")
def shares():
    """Rule 3's shares on the whole demonstration, per a1 unit factor 10^-k."""
    tasks = {k: gj.GapJumpTask(gj.GapJumpSettings(a1_unit=10.0**-k)) for k in (0, 3, 4)}
    out = {k: t.cost_breakdown(t.theta_demo) for k, t in tasks.items()}
    return out, tasks[4]


def test_rule_3_slightly_penalized_share(shares):
    """The committed a1_unit is the largest 10^-k that keeps forcing +
    parameter terms <= 20 % of the demonstration's cost; 10x larger breaks it."""
    shares, task = shares
    k = -round(np.log10(gj.A1_UNIT))
    assert gj.GapJumpSettings().a1_unit == gj.A1_UNIT
    assert shares[k]["slight_share"] <= gj.SLIGHT_SHARE < shares[k - 1]["slight_share"]
    assert shares[0]["slight_share"] > gj.SLIGHT_SHARE  # the printed a1 alone fails
    b = shares[k]
    assert b["total"] == pytest.approx(sum(b[t] for t in gj.COST_TERMS), rel=1e-12)
    assert b["slight_share"] == pytest.approx(
        (b["acceleration"] + b["parameter"]) / b["total"], rel=1e-12
    )
    # the forcing term scales with a1; the others do not
    assert shares[0]["acceleration"] == pytest.approx(1e4 * shares[4]["acceleration"])
    assert shares[0]["terminal"] == pytest.approx(shares[4]["terminal"], rel=1e-12)
    # the task's noiseless cost is the same sum
    from pijax.task import noiseless_cost

    assert float(noiseless_cost(task, jnp.asarray(task.theta_demo))) == pytest.approx(
        b["total"], rel=1e-9
    )


def test_rule_4_goal_line_from_the_resting_body():
    """The goal: gap + nose-to-rear length of the standing robot (the torso
    box's length, its rear is behind the hind feet), from the model's geoms."""
    task = gj.make_gap_jump(**SHORT)
    g = task.geometry
    assert task.rest_length == pytest.approx(2 * g.body_size[0], abs=1e-12)
    assert task.goal == pytest.approx(task.settings.gap + 0.30, abs=1e-12)
    # a body whose nose is on the goal has its rear on the far edge
    q = np.asarray(task.physics.qpos0).copy()
    q[0] += task.goal - (q[0] + g.body_size[0])
    m = mujoco.MjData(task.model)
    m.qpos[:] = q
    mujoco.mj_kinematics(task.model, m)
    assert m.site("tail").xpos[0] == pytest.approx(task.settings.gap, abs=1e-12)
    hind = min(m.site(f"{leg}_foot").xpos[0] for leg in ("HL", "HR"))
    assert hind - g.foot_radius > task.settings.gap  # the feet are not the rear
    # pitched nose-up by 0.3 rad, the body box's upper rear corner is the rear
    p = q.copy()
    p[3:7] = [np.cos(0.15), 0.0, -np.sin(0.15), 0.0]
    hx, hz = g.body_size[0], g.body_size[2]
    want = hx * np.cos(0.3) + hx * np.cos(0.3) + hz * np.sin(0.3)  # nose x - rear x
    nose_to_rear = gj.rest_length(task.model, p)
    assert nose_to_rear == pytest.approx(want, abs=1e-9)
    assert gj.make_gap_jump(goal_beyond=0.2, **SHORT).goal == pytest.approx(0.34)


def test_huge_noise_rollouts_are_counted_not_learned_from():
    task = gj.make_gap_jump(**SHORT)
    pi2 = make_pi2(PI2Config(n_rollouts=3, n_reuse=2), task)
    params = pi2_params(noise=1e200)  # f^2 overflows: every cost is +inf
    theta = task.initial_theta(jax.random.PRNGKey(0))
    state = pi2.init(jax.random.PRNGKey(1), theta, params)
    new, info = jax.jit(lambda s: update(pi2, task, s, params))(state)
    assert int(info.nan_rollouts) == 5
    np.testing.assert_array_equal(np.asarray(new.theta), np.asarray(theta))
    assert np.isfinite(float(info.eval_cost))


def test_bad_settings_name_the_key():
    with pytest.raises(ValueError, match="task.gap"):
        gj.make_gap_jump(gap=-0.1)
    with pytest.raises(ValueError, match="task.physics"):
        gj.make_gap_jump(physics="gpu")
    with pytest.raises(ValueError, match="task.dmp_dt"):
        gj.make_gap_jump(dmp_dt=0.005)
    with pytest.raises(ValueError, match="task.a1_unit"):
        gj.make_gap_jump(a1_unit=0.0)
    with pytest.raises(ValueError, match="task.time_constant"):
        gj.make_gap_jump(time_constant=-1.0)
    with pytest.raises(ValueError, match="unknown gap_jump setting"):
        gj.make_gap_jump(gapp=0.1)


def test_whole_body_beyond_needs_the_dog_on_its_feet():
    task = gj.make_gap_jump(**SHORT)
    q0 = np.asarray(task.physics.qpos0)
    level = q0.copy()
    level[0] = task.settings.gap + 0.35  # tail 20 cm, hind feet 25 cm past the edge
    rearing = level.copy()
    rearing[3:7] = [np.cos(0.5), 0.0, -np.sin(0.5), 0.0]  # pitched 1 rad, nose up
    assert task.pose_metrics(np.stack([q0, level]))["whole_body_beyond"]
    m = task.pose_metrics(np.stack([q0, rearing]))
    assert not m["fell"] and not m["whole_body_beyond"]
    assert not task.pose_metrics(np.stack([q0, q0]))["whole_body_beyond"]


def test_hold_extends_the_jump_and_the_dog_comes_to_rest():
    task = gj.make_gap_jump()  # the whole 1.0 s jump
    th = jnp.asarray(task.theta_demo)
    q = np.asarray(task.simulate(th).qpos)
    held = np.asarray(task.simulate(th, hold=gj.REST_HOLD).qpos)
    assert held.shape[0] == q.shape[0] + 250  # 0.5 s of 2 ms servo steps
    np.testing.assert_array_equal(held[: len(q)], q)  # same jump, then the hold
    assert np.abs(q[-1, :3] - q[-11, :3]).max() > 1e-3  # moving at 1.0 s
    # holding the pose, the landed dog stops: last 20 ms move < 0.1 mm
    assert np.abs(held[-1, :3] - held[-11, :3]).max() < 1e-4
    m = task.metrics(task.theta_demo)
    np.testing.assert_allclose(
        m["nose_settle"], m["nose_progress_at_rest"] - m["nose_progress"], atol=1e-9
    )
    # task_metrics carries every cost term at the start and the end (issue 30)
    terms = m["cost_terms"]
    assert set(gj.COST_TERMS) <= set(terms["start"]) == set(terms["end"])
    assert terms["end"]["total"] == pytest.approx(m["cost"], rel=1e-9)
    assert terms["start"] == terms["end"]  # the demonstration is the start
    moved = task.metrics(task.theta_demo * 1.01)["cost_terms"]
    assert moved["start"] == terms["start"]
    assert moved["end"]["parameter"] == pytest.approx(
        1.01**2 * terms["start"]["parameter"], rel=1e-9
    )
