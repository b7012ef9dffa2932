"""pijax.mjcf and task=mjcf / task=mjcf_dmp (issue 31, item 4): a user's own
MuJoCo model.

Checked against MuJoCo itself: MJX kinematics against ``mj_kinematics``, the
solved controls replayed with native ``mj_step``, which integrators
``mjd_transitionFD`` refuses (asked natively, not assumed), and the costs
against their formula evaluated with native kinematics. The end-to-end runs use
models this project did not write: gymnasium's MuJoCo assets (the ``test``
extra), with the integrator switched to Euler (``task.integrator=euler``: the
models are RK4, which MuJoCo's finite differences refuse and whose MJX
derivatives compile ~5x slower).
"""

from __future__ import annotations

import importlib.util
import json
import pathlib

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from helpers import ROOT, run_cli

from pijax import mjcf, trajopt

ARM = ROOT / "envs" / "assets" / "arm2.xml"


def _gym_assets() -> pathlib.Path:
    spec = importlib.util.find_spec("gymnasium")  # located, not imported
    if spec is None or not spec.submodule_search_locations:
        pytest.skip("gymnasium (the test extra) is not installed")
    return pathlib.Path(spec.submodule_search_locations[0]) / "envs/mujoco/assets"


BALL = """<mujoco><worldbody><body><joint name="b" type="ball"/>
<geom size="0.1"/></body></worldbody>
<actuator><motor joint="b" gear="1 0 0"/></actuator></mujoco>"""
NO_ACTUATOR = """<mujoco><worldbody><body><joint name="h"/><geom size="0.1"/>
</body></worldbody></mujoco>"""
MIXED = """<mujoco><worldbody><body><joint name="h1" axis="0 1 0"/>
<geom size="0.1"/><body><joint name="h2" axis="0 1 0"/><geom size="0.1"/>
</body></body></worldbody><actuator><motor joint="h1" ctrlrange="-1 1"/>
<motor joint="h2"/></actuator></mujoco>"""


def _xml(tmp_path, text, name="m.xml"):
    path = tmp_path / name
    path.write_text(text)
    return path


# ------------------------------------------------------------ load / check


def test_load_takes_path_spec_and_model_and_copies():
    from_path = mjcf.load(ARM)
    spec = mujoco.MjSpec.from_file(str(ARM))
    from_spec = mjcf.load(spec)
    given = mujoco.MjModel.from_xml_path(str(ARM))
    euler = int(mujoco.mjtIntegrator.mjINT_EULER)
    switched = mjcf.load(given, integrator="rk4")
    assert int(given.opt.integrator) == euler  # the caller's model is untouched
    assert mjcf.integrator_name(switched) == "rk4"
    for m in (from_path, from_spec):
        assert (m.nq, m.nv, m.nu) == (2, 2, 2)
        np.testing.assert_array_equal(m.body_mass, given.body_mass)
    assert mjcf.control_bounds(from_path) == ((-5.0, -5.0), (5.0, 5.0))


@pytest.mark.parametrize(
    "model,match",
    [
        ("relative/arm.xml", "absolute path"),
        ("/no/such/model.xml", "not an existing .xml"),
        (str(ARM.with_suffix(".txt")), "not an existing .xml"),
    ],
)
def test_load_refuses_bad_paths(model, match):
    with pytest.raises(ValueError, match=match):
        mjcf.load(model)


@pytest.mark.parametrize(
    "text,match",
    [
        (BALL, r"free or ball joints \(b \(ball\); nq = 4 != nv = 3\)"),
        (NO_ACTUATOR, "no actuators"),
        (MIXED, "actuators 1 have no ctrlrange"),
        ("<mujoco><bad/></mujoco>", "Schema violation|unrecognized|bad"),
    ],
)
def test_load_refuses_unsupported_models_in_one_line(tmp_path, text, match):
    with pytest.raises(ValueError, match=match) as e:
        mjcf.load(_xml(tmp_path, text))
    assert "\n" not in str(e.value)


def test_load_refuses_an_integrator_mjx_does_not_step(tmp_path):
    with pytest.raises(ValueError, match="integrator must be null or one of"):
        mjcf.load(ARM, integrator="discrete")
    m = mujoco.MjModel.from_xml_path(str(ARM))
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICIT
    with pytest.raises(ValueError, match="'implicit' is not implemented by MJX"):
        mjcf.load(m)


def test_native_fd_refusal_matches_what_mujoco_refuses():
    """Which integrators mjd_transitionFD refuses, asked of MuJoCo; those are
    refused at construction by mjcf.problem and by the solver config."""
    base = mujoco.MjModel.from_xml_path(str(ARM))
    refused = []
    for name, enum in mjcf.INTEGRATORS.items():
        base.opt.integrator = enum
        d = mujoco.MjData(base)
        A, B = np.zeros((4, 4)), np.zeros((4, 2))
        try:
            mujoco.mjd_transitionFD(base, d, 1e-6, True, A, B, None, None)
        except Exception:  # noqa: BLE001 - MuJoCo's FatalError
            refused.append(name)
    assert tuple(refused) == mjcf.NATIVE_FD_REFUSED == ("rk4",)
    rk4 = mjcf.load(ARM, integrator="rk4")
    cost = mjcf.cost(rk4, joint_targets={"shoulder": 1.0})
    for provider in mjcf.NATIVE_PROVIDERS:
        with pytest.raises(ValueError, match="does not support the model's rk4"):
            mjcf.problem(rk4, 10, cost=cost, derivatives=provider)
    problem = mjcf.problem(rk4, 10, cost=cost)  # auto: mjx_autodiff
    for variant, provider in (("ilqr", "native_fd"), ("ddp", "native_fd2")):
        config = trajopt.SolverConfig(variant, derivatives=provider)
        with pytest.raises(ValueError, match="does not support the model's RK4"):
            trajopt.make_solver(problem, config)
    auto = trajopt.SolverConfig("ilqr").for_problem(problem)
    assert auto.derivatives == "mjx_autodiff"
    euler = mjcf.problem(ARM, 10, cost=cost, derivatives="native_fd")
    assert euler.n_state == 4 and euler.dt == 0.01 and euler.bounded


# ------------------------------------------------------- kinematics / cost


@pytest.fixture(scope="module")
def arm():
    return mjcf.load(ARM)


def test_mjx_kinematics_helpers_match_native(arm):
    rng = np.random.default_rng(0)
    qs = rng.uniform(-np.pi, np.pi, (3, arm.nq))

    @jax.jit
    def frames(q):
        d = mjcf.kinematics(arm, q)
        return (
            mjcf.site_pos(arm, d, "tip"),
            mjcf.site_xmat(arm, d, "tip"),
            mjcf.body_pos(arm, d, "fore"),
            mjcf.body_xmat(arm, d, "fore"),
        )

    data = mujoco.MjData(arm)
    for q in qs:
        data.qpos[:] = q
        mujoco.mj_kinematics(arm, data)
        tip, fore = arm.site("tip").id, arm.body("fore").id
        want = (
            data.site_xpos[tip],
            data.site_xmat[tip].reshape(3, 3),
            data.xpos[fore],
            data.xmat[fore].reshape(3, 3),
        )
        for got, w in zip(frames(jnp.asarray(q)), want, strict=True):
            np.testing.assert_allclose(np.asarray(got), w, atol=1e-6)
    # the tip of two 0.25 m links hanging down at q = 0
    tip = frames(jnp.zeros(arm.nq))[0]
    np.testing.assert_allclose(np.asarray(tip), [0, 0, -0.5], atol=1e-7)


@pytest.mark.parametrize("name", ["reacher.xml", "inverted_double_pendulum.xml"])
def test_third_party_models_step_and_place_frames_as_native_mujoco(name):
    """Two models this project did not write (gymnasium's assets): one MJX
    step of mjcf.dynamics equals native mj_step, and the body frames of
    mjcf.kinematics equal native mj_kinematics, at random states and controls."""
    model = mjcf.load(_gym_assets() / name, integrator="euler")
    step = jax.jit(mjcf.dynamics(mjcf.unclamped(model)))
    rng = np.random.default_rng(1)
    x0 = mjcf.initial_state(model)
    X = x0 + rng.normal(0, 0.2, (3, x0.size))
    U = rng.uniform(-1, 1, (3, model.nu))
    for x, u in zip(X, U, strict=True):
        want = mjcf.native_rollout(model, x, u[None])[1]
        got = step(jnp.asarray(x), jnp.asarray(u), 0, None)
        np.testing.assert_allclose(np.asarray(got), want, atol=1e-8)
    frames = jax.jit(lambda q: mjcf.kinematics(model, q).xpos)
    data = mujoco.MjData(model)
    for x in X:
        data.qpos[:] = x[: model.nq]
        mujoco.mj_kinematics(model, data)
        np.testing.assert_allclose(
            np.asarray(frames(jnp.asarray(x[: model.nq]))), data.xpos, atol=1e-9
        )


def test_cost_is_its_formula_with_native_kinematics(arm):
    target, q_target = np.array([0.3, 0.0, -0.1]), 0.4
    kw = dict(
        site_targets={"tip": target},
        joint_targets={"elbow": q_target},
        control_weight=[0.1, 0.2],
        velocity_weight=0.3,
        terminal_weight=50.0,
        terminal_velocity_weight=0.5,
    )
    c = mjcf.cost(arm, target_weight=2.0, **kw)
    x = np.array([0.7, -0.4, 1.5, -2.0])
    u = np.array([1.0, -3.0])
    data = mujoco.MjData(arm)
    data.qpos[:] = x[:2]
    mujoco.mj_kinematics(arm, data)
    e = np.sum((data.site_xpos[arm.site("tip").id] - target) ** 2)
    e += (x[1] - q_target) ** 2
    qd2 = x[2:] @ x[2:]
    running = 0.5 * (2.0 * e + 0.1 * u[0] ** 2 + 0.2 * u[1] ** 2 + 0.3 * qd2)
    terminal = 0.5 * 50.0 * (e + 0.5 * qd2)
    both = jax.jit(lambda x, u, p: (c.running(x, u, 0, p), c.terminal(x, p)))
    got_l, got_h = (float(v) for v in both(jnp.asarray(x), jnp.asarray(u), c.params))
    np.testing.assert_allclose([got_l, got_h], [running, terminal], rtol=1e-6)
    errors = mjcf.target_errors(
        arm, x, site_targets={"tip": target}, joint_targets={"elbow": q_target}
    )
    assert errors["site:tip"] == pytest.approx(np.sqrt(e - (x[1] - q_target) ** 2))
    assert errors["joint:elbow"] == pytest.approx(abs(x[1] - q_target))
    # target_weight 0 (the default: at the end only): the running term is the
    # effort alone, reads no kinematics (no site position in its program) and
    # has no weight along the way to sweep; the terminal term is unchanged
    c0 = mjcf.cost(arm, **kw)
    assert "w_e" not in c0.params
    got_l0, got_h0 = (float(v) for v in both(jnp.asarray(x), jnp.asarray(u), c0.params))
    np.testing.assert_allclose(got_l0, running - e, rtol=1e-6)
    np.testing.assert_allclose(got_h0, terminal, rtol=1e-6)
    n_eqns = [
        len(
            jax.make_jaxpr(lambda x, k=k: k.running(x, jnp.asarray(u), 0, k.params))(
                jnp.asarray(x)
            ).jaxpr.eqns
        )
        for k in (c0, c)
    ]
    assert n_eqns[0] * 5 < n_eqns[1]  # the kinematics tree is the bulk


@pytest.mark.parametrize(
    "kw,match",
    [
        (
            {"site_targets": {"hand": [0, 0, 0]}},
            "unknown site 'hand'; valid sites: tip",
        ),
        (
            {"body_targets": {"hand": [0, 0, 0]}},
            "unknown body 'hand'; valid bodies|unknown body 'hand'; valid bodys",
        ),
        (
            {"joint_targets": {"knee": 0.0}},
            "unknown joint 'knee'; valid joints: shoulder, elbow",
        ),
        ({"site_targets": {"tip": [0, 0]}}, "site_targets.tip must be a list of 3"),
        ({"site_targets": {"tip": [0, 0, float("nan")]}}, "must be finite"),
        ({"site_targets": ["tip"]}, "must be a mapping"),
        ({}, "cost needs a target"),
        (
            {"joint_targets": {"elbow": 0.0}, "control_weight": [1, 2, 3]},
            "control_weight must be a number or a list of 2",
        ),
        ({"joint_targets": {"elbow": 0.0}, "control_weight": 0.0}, "> 0"),
        ({"joint_targets": {"elbow": 0.0}, "terminal_weight": -1.0}, ">= 0"),
    ],
)
def test_cost_refuses_in_one_line(arm, kw, match):
    with pytest.raises(ValueError, match=match) as e:
        mjcf.cost(arm, **kw)
    assert "\n" not in str(e.value)


# -------------------------------------------------------------------- CLI


def _preflight(args, tmp_path, capsys):
    from pijax.runner import run as runner

    x64 = bool(jax.config.jax_enable_x64)
    try:
        code = runner.preflight([*args, f"hydra.run.dir={tmp_path / 'out'}"])
    finally:
        jax.config.update("jax_enable_x64", x64)
    err = capsys.readouterr().err.strip()
    return code, err


def test_cli_refusals_are_one_line_exit_2_and_write_nothing(tmp_path, capsys):
    assets = _gym_assets()
    reacher = assets / "reacher.xml"
    fingertip = "+task.body_targets.fingertip=[0.1,-0.1,0.01]"
    cases = [
        (["task.model=/no/such/model.xml"], "is not an existing .xml file"),
        (
            [f"task.model={assets / 'ant.xml'}", "+task.site_targets.torso=[0,0,1]"],
            "free or ball joints (root (free); nq = 15 != nv = 14)",
        ),
        (
            [f"task.model={reacher}", "+task.site_targets.fingertip=[0.1,0,0]"],
            "unknown site 'fingertip'; valid sites: the model has no named site",
        ),
        (
            [f"task.model={reacher}", "+task.body_targets.finger=[0.1,0,0]"],
            "unknown body 'finger'; valid bodys: world, body0, body1, fingertip",
        ),
        ([f"task.model={reacher}", fingertip, "algo.derivatives=native_fd"], "RK4"),
        ([f"task.model={reacher}"], "task.model needs a target"),
    ]
    for extra, message in cases:
        code, err = _preflight(["task=mjcf", "algo=ilqr", *extra], tmp_path, capsys)
        assert code == 2, (extra, err)
        assert len(err.splitlines()) == 1 and message in err, err
        assert not (tmp_path / "out").exists()
    code, err = _preflight(
        ["task=mjcf_dmp", "algo=pi2", f"task.model={reacher}", fingertip,
         "+task.joint_targets.joint9=0.5"], tmp_path, capsys,
    )  # fmt: skip
    assert code == 2 and "unknown joint 'joint9'" in err and "joint0" in err


def _cli(args, out: pathlib.Path):
    r = run_cli(
        *args, "progress=false", f"hydra.run.dir={out}", cwd=out.parent, timeout=1200
    )
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads((out / "metrics.json").read_text())


@pytest.mark.heavy
def test_cli_trajopt_converges_on_gymnasium_models_and_replays_natively(tmp_path):
    """task=mjcf on two models this project did not write, from the CLI:
    iLQR converges and native mj_step of the solution's controls reproduces
    its states; on the inverted double pendulum also from a tilt."""
    assets = _gym_assets()
    runs = {
        "reacher": [
            f"task.model={assets / 'reacher.xml'}",
            "+task.joint_targets.joint0=1.0",
            "+task.joint_targets.joint1=-1.5",
            "task.horizon=50",
        ],
        "inverted_double_pendulum": [
            f"task.model={assets / 'inverted_double_pendulum.xml'}",
            "task.qpos0=[0.0,0.3,-0.2]",
            "+task.joint_targets.slider=0.0",
            "+task.joint_targets.hinge=0.0",
            "+task.joint_targets.hinge2=0.0",
            "task.horizon=50",
        ],
    }
    for name, args in runs.items():
        out = tmp_path / name
        metrics = _cli(["task=mjcf", "algo=ilqr", "task.integrator=euler", *args], out)
        assert metrics["status"] == "converged", (name, metrics["status"])
        assert metrics["derivatives"] == "native_fd"
        assert metrics["final_cost"] < metrics["cost_history"][0]
        result = np.load(out / "result.npz")
        model = mjcf.load(pathlib.Path(args[0].split("=", 1)[1]), integrator="euler")
        replay = mjcf.native_rollout(model, result["X"][0], result["U"])
        np.testing.assert_allclose(replay, result["X"], atol=1e-9)
        lo, hi = mjcf.control_bounds(model)
        assert np.all(result["U"] >= np.asarray(lo) - 1e-9)
        assert np.all(result["U"] <= np.asarray(hi) + 1e-9)
    errors = metrics["task_metrics"]["mean"]["terminal_target_errors"]
    assert set(errors) == {"joint:slider", "joint:hinge", "joint:hinge2"}


@pytest.mark.heavy
def test_pi2_on_a_dmp_over_the_actuators_learns():
    """PI2 on task=mjcf_dmp's task (a DMP per actuator) on gymnasium's reacher:
    the noiseless cost falls; the task's cost is trajectory_cost of the DMP's
    controls, and native mj_step replays them."""
    from pijax import engine, envs
    from pijax.pi2 import PI2Config, make_pi2, pi2_params

    assets = _gym_assets()
    targets = {"joint0": 1.0, "joint1": -1.5}
    T = 30
    task = envs.make_task(
        "mjcf_dmp",
        model=str(assets / "reacher.xml"),
        integrator="euler",
        horizon=T,
        joint_targets=targets,
    )
    assert task.spec.theta_shape == (2, 10) and task.spec.n_steps == T
    model = mjcf.load(assets / "reacher.xml", integrator="euler")
    cost = mjcf.cost(model, joint_targets=targets)
    problem = mjcf.problem(model, T, cost=cost)
    x0 = jnp.asarray(mjcf.initial_state(model))

    @jax.jit
    def both(theta):
        traj = task.trajectory(theta)
        q, phi = task.cost_fn(traj)
        U = mjcf.controls_of(model, traj.y[1:])
        X = trajopt.rollout(problem, x0, U, cost.params)
        return (
            jnp.sum(q) + phi,
            trajopt.trajectory_cost(problem, X, U, cost.params),
            X,
            U,
        )

    theta = 0.3 * jax.random.normal(jax.random.PRNGKey(1), task.spec.theta_shape)
    episodic, direct, X, U = both(theta)
    np.testing.assert_allclose(float(episodic), float(direct), rtol=1e-9)
    np.testing.assert_allclose(mjcf.native_rollout(model, x0, U), X, atol=1e-9)
    assert float(jnp.max(jnp.abs(U))) <= 1.0  # clipped to ctrlrange

    pi2 = make_pi2(PI2Config(), task)
    res = engine.run_batched(
        pi2, task, pi2_params(0.1, updates=20), seed=0, runs=1, updates=20
    )
    curve = res.curve[0]  # noiseless cost of the initial and each update's theta
    assert np.all(np.isfinite(curve)) and curve[-1] < 0.99 * curve[0], curve


def test_dmp_outputs_map_onto_the_control_range(arm):
    y = jnp.array([[-1.0, 1.0], [0.0, 0.5], [-3.0, 2.0]])
    np.testing.assert_allclose(
        mjcf.controls_of(arm, y), [[-5.0, 5.0], [0.0, 2.5], [-5.0, 5.0]]
    )
    free = mujoco.MjModel.from_xml_path(str(ARM))
    free.actuator_ctrllimited[:] = 0
    assert mjcf.control_bounds(free) is None
    np.testing.assert_array_equal(mjcf.controls_of(free, y), y)
    with pytest.raises(ValueError, match="qpos0 must be 2 finite numbers"):
        mjcf.initial_state(arm, qpos=[0.0])
    np.testing.assert_array_equal(
        mjcf.initial_state(arm, qvel=[1.0, 2.0]), [0, 0, 1, 2]
    )


def test_a_solver_traces_the_mjx_step_once(monkeypatch):
    """The initial roll-out and the line search's trials share one traced
    ``mjx.step`` (:func:`pijax.mjcf.dynamics` jits its step): traced once,
    not once per place that calls it."""
    from pijax import envs
    from pijax._mujoco import import_mjx

    mjx = import_mjx()
    traced = []
    step = mjx.step

    def counting(m, d):
        traced.append(jax.typeof(d.qpos))
        return step(m, d)

    monkeypatch.setattr(mjx, "step", counting)
    task = envs.make_task("pendulum", horizon=5)
    config = trajopt.SolverConfig("ilqr").for_problem(task.problem)
    solver = trajopt.make_solver(task.problem, config)
    x0, U0 = jnp.asarray(task.x0), task.initial_controls(jnp.float64)
    params = trajopt.solver_params()
    solver.trace(x0, U0, task.params, params)
    assert traced == [jax.typeof(jnp.zeros(1))]  # qpos [1], float64: once
