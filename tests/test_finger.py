"""The tendon-driven index finger (thesis ch. 8): model, signs, providers, iLQG."""

import dataclasses
import json
import pathlib

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from helpers import run_python
from pijax.envs import finger
from pijax.envs.trajopt_tasks import load_model, pendulum
from pijax.runner import trajopt

from pijax import envs
from pijax.trajopt import (
    CONVERGED,
    Expansion,
    SolverConfig,
    derivatives,
    linearize,
    make_solver,
    solver_params,
    step,
)
from pijax.trajopt.problem import NativeModel


def _native_forward(model, q, act=None, qd=None):
    d = mujoco.MjData(model)
    d.qpos[:] = q
    if qd is not None:
        d.qvel[:] = qd
    if act is not None:
        d.act[:] = act
    mujoco.mj_forward(model, d)
    return d


def test_asset_is_the_generated_model_a():
    assert (finger.ASSETS / "finger.xml").read_text() == finger.finger_xml()
    m = mujoco.MjModel.from_xml_path(str(finger.ASSETS / "finger.xml"))
    assert (m.nq, m.nv, m.na, m.nu, m.ntendon) == (3, 3, 7, 7, 7)
    np.testing.assert_allclose(m.body_mass[2:], finger.MASSES)
    np.testing.assert_allclose(m.opt.gravity, 0.0)
    assert np.all(m.actuator_dyntype == mujoco.mjtDyn.mjDYN_FILTER)
    np.testing.assert_allclose(m.actuator_dynprm[:, 0], finger.TAU)
    np.testing.assert_allclose(m.actuator_ctrlrange, [[0.0, 1.0]] * 7)
    g = finger.load_finger(gravity=True)
    np.testing.assert_allclose(g.opt.gravity, [0, 0, -9.81])
    assert not g.actuator_ctrllimited.any()  # the solver enforces the box
    assert finger.load_finger(joint_limits=False).jnt_limited.sum() == 0


@pytest.mark.parametrize("spec", ["A", "B", "custom"])
def test_moment_arm_options_reach_the_tendons(spec):
    mm = np.arange(21, dtype=float).reshape(3, 7) - 10.0 if spec == "custom" else None
    mm = finger.MOMENT_ARMS_MM.get(spec, mm)
    task = finger.finger_flex(moment_arms=mm.tolist() if spec == "custom" else spec)
    M = np.asarray(mm) * 1e-3
    np.testing.assert_allclose(task.moment_arms, M)
    m = task.mj_model
    # the tendon Jacobian is the fixed tendons' coefficients: minus the moment arms
    d = _native_forward(m, [0.2, 0.3, 0.1])
    J = np.zeros((m.ntendon, m.nv))
    if d.ten_J.size == J.size:  # dense (MuJoCo 3)
        J[:] = d.ten_J.reshape(J.shape)
    else:  # sparse, structure in the model (MuJoCo 4)
        mujoco.mju_sparse2dense(
            J, d.ten_J, m.ten_J_rownnz, m.ten_J_rowadr, m.ten_J_colind
        )
    np.testing.assert_allclose(J, -M.T, atol=1e-12)
    if spec != "custom":
        np.testing.assert_allclose(-m.actuator_gainprm[:, 0], finger.MAX_FORCES[spec])


def test_bad_settings_are_rejected_before_compiling():
    with pytest.raises(ValueError, match="valid: A, B"):
        envs.make_task("finger_flex", moment_arms="C")
    with pytest.raises(ValueError, match="3x7"):
        finger.finger_tap(moment_arms=[[1.0] * 7] * 2)
    with pytest.raises(ValueError, match="at least one joint"):
        finger.finger_tap(moment_arms=[[0.0] + [1.0] * 6] * 3)
    with pytest.raises(ValueError, match="flex, tap"):
        finger.finger("wave")
    with pytest.raises(ValueError, match="bad settings"):
        envs.make_task("finger_flex", stiffness=1.0)


def test_joint_range_barrier_is_zero_inside_and_quadratic_outside():
    """1/2 w_L |e(q)|^2 on the angles past the ranges, at every state: its value
    and gradient against the closed form, 0 inside the ranges and without
    joint limits; the metric reports the largest excess per joint."""
    task = finger.finger_flex(limit_weight=250.0)
    p, prob = task.params, task.problem
    lo, hi = finger.joint_ranges()
    u = jnp.full(7, 0.1)
    ctrl = 0.5 * float(u @ u)
    x_in = jnp.zeros(13).at[:3].set(0.5 * (lo + hi))
    assert float(prob.cost(x_in, u, 0, p)) == pytest.approx(ctrl, rel=1e-14)
    d = np.array([0.03, -0.02, 0.05])  # MCP above, PIP below, DIP above
    q = np.where(d > 0, hi + d, lo + d)
    x = x_in.at[:3].set(q)
    assert float(prob.cost(x, u, 0, p)) == pytest.approx(
        ctrl + 0.5 * 250.0 * d @ d, rel=1e-12
    )
    g = jax.grad(prob.cost)(x, u, 0, p)
    np.testing.assert_allclose(g[:3], 250.0 * d, rtol=1e-12)
    np.testing.assert_allclose(g[3:], 0.0)
    posture = jax.grad(prob.terminal_cost)(x, p)
    no_barrier = jax.grad(prob.terminal_cost)(x, p | {"w_L": 0.0})
    np.testing.assert_allclose(posture[:3] - no_barrier[:3], 250.0 * d, rtol=1e-12)
    free = finger.finger_flex(joint_limits=False)
    assert float(free.problem.cost(x, u, 0, free.params)) == pytest.approx(ctrl)
    X = np.stack([np.asarray(x_in), np.asarray(x)])
    np.testing.assert_allclose(task.limit_excess_deg(X), np.degrees(np.abs(d)))
    with pytest.raises(ValueError, match="limit_weight"):
        finger.finger_flex(limit_weight=-1.0)


@pytest.mark.parametrize("name", ["flex_A", "flex_B", "tap_A", "tap_B"])
def test_committed_best_finger_controls_keep_the_joint_ranges(name):
    """The committed best controls (results/finger), rolled out in native
    MuJoCo from the task's start, keep every joint within 0.5 deg of its range
    and reach the target posture within 0.01 rad (without the range barrier
    the best flexing took the MCP to 109.5 deg against its 90)."""
    movement, model = name.split("_")
    root = pathlib.Path(__file__).resolve().parents[1] / "results" / "finger"
    U = np.load(root / f"best_finger_{name}_float64.npz")["U"]
    task = finger.finger(movement, moment_arms=model)
    m = task.mj_model
    d = mujoco.MjData(m)
    d.qpos[:] = task.x0[:3]
    X = [np.concatenate([d.qpos, d.qvel, d.act])]
    for u in U:
        d.ctrl[:] = u
        mujoco.mj_step(m, d)
        X.append(np.concatenate([d.qpos, d.qvel, d.act]))
    X = np.array(X)
    assert task.limit_excess_deg(X).max() < 0.5
    assert task.terminal_error(X) < 0.01


@pytest.mark.parametrize("spec", ["A", "B"])
def test_sign_conventions_torques_and_excursions(spec):
    task = finger.finger_flex(moment_arms=spec, joint_limits=False)
    m, M = task.mj_model, task.moment_arms
    idx = {t: i for i, t in enumerate(finger.TENDONS)}
    q = np.array([0.3, 0.4, 0.2])
    for name in finger.FLEXORS + finger.EXTENSORS:
        act = np.zeros(7)
        act[idx[name]] = 0.5
        d = _native_forward(m, q, act)
        crossed = M[:, idx[name]] != 0
        torque = d.qfrc_actuator[crossed]
        assert np.all(torque > 0 if name in finger.FLEXORS else torque < 0), name
        # pulled alone from rest it does positive work: its tendon shortens
        # (the joints themselves may counter-rotate through inertial coupling)
        d.ctrl[:] = act
        L_start = d.ten_length[idx[name]]
        for _ in range(20):
            mujoco.mj_step(m, d)
        assert d.ten_length[idx[name]] < L_start - 1e-6, name
    # torques equal M F for the tensions MuJoCo reports (F = -actuator_force >= 0)
    rng = np.random.default_rng(0)
    for _ in range(3):
        act = rng.uniform(0.0, 1.0, 7)
        d = _native_forward(m, rng.uniform(0.0, 1.0, 3), act)
        F = -d.actuator_force
        assert np.all(F >= 0)
        np.testing.assert_allclose(F, task.tensions(np.r_[np.zeros(6), act]))
        np.testing.assert_allclose(d.qfrc_actuator, M @ F, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(task.torques(np.r_[np.zeros(6), act]), M @ F)
    # tendon length changes equal the moment arms times the joint-angle changes
    q0, q1 = rng.uniform(0.0, 1.0, 3), rng.uniform(0.0, 1.0, 3)
    dL = _native_forward(m, q1).ten_length - _native_forward(m, q0).ten_length
    np.testing.assert_allclose(dL, -M.T @ (q1 - q0), atol=1e-12)
    X = np.zeros((2, 13))
    X[0, :3], X[1, :3] = q0, q1
    np.testing.assert_allclose(task.excursions(X)[-1], dL, atol=1e-12)
    # flexing a joint shortens the flexors that cross it and lengthens EI / EC
    flexed = task.excursions(np.array([[0.0] * 13, [0.0, 0.5] + [0.0] * 11]))[-1]
    assert np.all(flexed[:2] < 0) and np.all(flexed[2:4] > 0)


def _finger_states(rng, n: int) -> np.ndarray:
    """``n`` finger states inside the joint ranges (MCP, PIP, DIP) and off the
    limits: angles, velocities, tendon activations in [0, 1], ``[n, 13]``."""
    return np.concatenate(
        [
            rng.uniform(0.2, 1.0, (n, 3)),
            rng.normal(size=(n, 3)),
            rng.uniform(0, 1, (n, 7)),
        ],
        axis=1,
    )


@pytest.mark.heavy
def test_mjx_step_and_providers_with_tendon_activations():
    task = finger.finger_flex(moment_arms="B", duration=0.01)  # T = 2
    problem, params, m = task.problem, task.params, task.mj_model
    rng = np.random.default_rng(1)
    X = _finger_states(rng, 3)
    U = rng.uniform(0.0, 1.0, (2, 7))
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = X[0, :3], X[0, 3:6], X[0, 6:], U[0]
    mujoco.mj_step(m, d)
    x_next = jax.jit(lambda x, u: step(problem, x, u, 0, params))(X[0], U[0])
    np.testing.assert_allclose(x_next, np.r_[d.qpos, d.qvel, d.act], atol=1e-12)
    # the derivatives: without joint limits (MJX's constraint solver triples the
    # jacfwd compile time; the states above are inside the ranges anyway)
    task = finger.finger_flex(moment_arms="B", duration=0.01, joint_limits=False)
    problem, params = task.problem, task.params
    e = Expansion(1, 1)
    X, U = jnp.asarray(X), jnp.asarray(U)
    a = jax.jit(lambda X, U: linearize(problem, X, U, params, e, "mjx_autodiff", 2))(
        X, U
    )
    b = linearize(problem, X, U, params, e, "native_fd")
    np.testing.assert_allclose(a.fx, b.fx, atol=1e-5)
    np.testing.assert_allclose(a.fu, b.fu, atol=1e-5)
    # eq. 8.10 by Euler: act_next = act + dt / tau (u - act)
    r = problem.dt / finger.TAU
    np.testing.assert_allclose(
        a.fu[:, 6:], r * np.eye(7)[None].repeat(2, 0), atol=1e-12
    )
    np.testing.assert_allclose(a.fx[:, 6:, 6:], (1 - r) * np.eye(7)[None].repeat(2, 0))
    # motor-noise columns sit on the activations only and scale with u
    assert a.c.shape == (2, 13, 7) and np.all(np.asarray(a.c)[:, :6] == 0)
    np.testing.assert_allclose(
        np.diagonal(a.c[:, 6:], axis1=1, axis2=2), r * params["s"] * U, rtol=1e-12
    )


@pytest.mark.heavy
def test_runner_flexes_with_nonnegative_controls_and_feedback_helps(tmp_path):
    cfg = {
        "task": {"name": "finger_flex", "updates": 1, "moment_arms": "A"},
        "algo": {"name": "ilqg", "derivatives": "native_fd", "box": "boxqp"},
        "x64": True,
    }
    cfg["task"]["duration"] = 0.15
    cfg["algo"]["max_iterations"] = 40
    metrics = trajopt.run(cfg, tmp_path)
    tm = metrics["task_metrics"]["mean"]
    assert tm["terminal_state_error"] < 0.02, tm["joint_errors_rad"]
    assert tm["min_control"] >= 0.0
    assert metrics["cost_history"][-1] < 1e-2 * metrics["cost_history"][0]
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved["task_metrics"]["mean"]["moment_arms"] == "A"
    # flexors shorten, extensors lengthen while flexing (thesis Figs 8.2 / 8.7)
    exc = tm["final_excursion_mm"]
    assert exc["FDP"] < 0 and exc["FDS"] < 0 and exc["EI"] > 0 and exc["EC"] > 0

    task = envs.make_task("finger_flex", name="finger_flex", duration=0.15)
    res = np.load(tmp_path / "result.npz")
    sol = type("Sol", (), {k: jnp.asarray(res[k]) for k in ("X", "U", "K")})
    study = finger.closed_loop_study(task, sol, jax.random.PRNGKey(0), n=16)
    closed, open_ = study["closed_loop"], study["open_loop"]
    assert closed["errors"].shape == (16,)
    assert closed["min_control"] >= 0.0 and open_["min_control"] >= 0.0
    assert closed["mean"] < open_["mean"]


def test_thesis_step_size_reduction_keeps_controls_nonnegative():
    task = finger.finger_tap(moment_arms="B", duration=0.05, joint_limits=False)
    cfg = SolverConfig(
        variant="ilqg", derivatives="native_fd", box="clamp_step", max_iterations=8
    )
    solver = make_solver(task.problem, cfg)
    x0 = jnp.asarray(task.x0)
    U0 = jnp.full((task.problem.horizon, 7), 0.05)
    res = solver(x0, U0, task.params, solver_params())
    hist = np.asarray(res.cost_history)[: int(res.iterations) + 1]
    assert float(res.U.min()) >= 0.0 and float(res.U.max()) <= 1.0
    assert int(res.iterations) >= 1 and hist[-1] < hist[0]


def test_stick_figure_is_mujocos_kinematics_in_the_thesis_frame():
    from pijax.experiments.finger.figures import _points

    task = finger.finger_tap()
    m = task.mj_model
    q = np.array([0.4, 0.9, 0.3])
    d = _native_forward(m, q)
    P = _points(task, np.r_[q, np.zeros(10)][None])[0]
    joints = [d.xpos[m.body(b).id] for b in ("proximal", "middle", "distal")]
    # thesis frame: extended finger along -x, flexion counter-clockwise
    np.testing.assert_allclose(P[:3], [[-p[0], p[2]] for p in joints], atol=1e-12)
    assert np.linalg.norm(P[3] - P[2]) == pytest.approx(finger.LENGTHS[2])
    # the tapping start's proximal link points at the printed first angle 5 pi / 6
    P0 = _points(task, task.x0[None])[0]
    assert np.arctan2(P0[1, 1], P0[1, 0]) == pytest.approx(5 * np.pi / 6)


def _mj_step(model, x, u):
    d = mujoco.MjData(model)
    nq, nv = model.nq, model.nv
    d.qpos[:], d.qvel[:], d.act[:], d.ctrl[:] = x[:nq], x[nq : nq + nv], x[nq + nv :], u
    mujoco.mj_step(model, d)
    return np.r_[d.qpos, d.qvel, d.act]


def _second_differences_agree(model, X, U, rtol, seed=0):
    """``native_fd2``'s ``v' fxx v + 2 v' fxu w + w' fuu w`` at ``(X [N, n],
    U [N, m])`` against the central second difference of ``mj_step`` along
    ``(v, 0)``, ``(v, w)`` and ``(0, w)``, to ``rtol`` times the largest term.
    The reference's own error at ``s = 1e-3`` is ~1e-10 (rounding, 1e-16 / s^2)
    plus ~1e-7 (truncation, s^2 / 12 times the fourth derivative) relative.
    Returns the largest mixed term ``|2 v' fxu w|`` relative to the largest."""
    host = derivatives._native_fd2_host(
        model, derivatives.FD2_EPS, derivatives.FD2_OUTER_EPS
    )
    _, _, fxx, fxu, fuu = host(X, U)
    rng = np.random.default_rng(seed)
    s, got, want, mixed = 1e-3, [], [], []
    for k in range(U.shape[0]):
        v, w = rng.normal(size=X.shape[1]), rng.normal(size=U.shape[1])
        for dv, dw in ((v, 0 * w), (v, w), (0 * v, w)):
            f = [_mj_step(model, X[k] + z * dv, U[k] + z * dw) for z in (s, 0, -s)]
            want.append((f[0] - 2 * f[1] + f[2]) / s**2)
            mixed.append(2 * np.einsum("iac,a,c->i", fxu[k], dv, dw))
            got.append(
                np.einsum("iab,a,b->i", fxx[k], dv, dv)
                + mixed[-1]
                + np.einsum("icd,c,d->i", fuu[k], dw, dw)
            )
    scale = np.abs(want).max()
    np.testing.assert_allclose(got, want, atol=rtol * scale)
    return np.abs(mixed).max() / scale


def test_native_fd2_second_derivatives():
    """``native_fd2`` (differences of mjd_transitionFD's Jacobians, step h = 1e-3)
    against exact references. Its error is ~ delta / h + h^2 / 6 times the fourth
    derivative, delta ~ 1e-10 |A| the inner Jacobians' error (8e-11 measured on
    the pendulum's A): ~1e-7, measured 7e-8 on the pendulum; tolerance 1e-6 (the
    Hessian entries are ~0.4: a wrong index or factor fails)."""
    T, e = 4, Expansion(2, 0)
    rng = np.random.default_rng(0)
    X = jnp.asarray(rng.normal(size=(T + 1, 2)))
    U = jnp.asarray(rng.uniform(-1.5, 1.5, (T, 1)))
    # 1. the MJX pendulum against autodiff of its pure-JAX twin (the same step;
    # mjx_autodiff of the MJX step equals it to 1e-16 but compiles for ~15 s)
    mj, twin = pendulum(horizon=T), pendulum(horizon=T, dynamics="jax")

    def lin(task, e, provider):  # jit: eager jacfwd-of-jacfwd is slower
        def f(X, U):
            return linearize(task.problem, X, U, task.params, e, provider)

        return jax.jit(f)(X, U)

    ref = lin(twin, e, "autodiff")
    fd2 = lin(mj, e, "native_fd2")
    fd1 = lin(mj, Expansion(1, 0), "native_fd")
    np.testing.assert_allclose(fd2.fx, fd1.fx, atol=1e-12)
    np.testing.assert_allclose(fd2.fu, fd1.fu, atol=1e-12)
    assert np.abs(np.asarray(ref.fxx)).max() > 0.1
    for k in ("fxx", "fxu", "fuu"):
        np.testing.assert_allclose(getattr(fd2, k), getattr(ref, k), atol=1e-6)
    # 2. the cart-pole's mass matrix depends on the pole angle (fxu != 0; an
    # Euler step is linear in u, so fuu = 0): second differences of mj_step,
    # measured error 1e-6 of the largest term
    model = load_model("cartpole")
    Xc, Uc = rng.normal(size=(T, 4)), rng.uniform(-1.0, 1.0, (T, 1))
    assert _second_differences_agree(model, Xc, Uc, rtol=1e-5) > 1e-2
    # 3. the finger (13 states, tendon activations, joint limits) inside its
    # ranges: Jacobians ~80, measured error 5e-7 of the largest term
    Xf = _finger_states(rng, 3)
    Uf = rng.uniform(0.0, 1.0, (3, 7))
    _second_differences_agree(finger.load_finger(moment_arms="B"), Xf, Uf, 1e-5)
    # 4. 0.5 mrad inside the PIP's limit (the flexing start is on it): the limit
    # is not in this step, so the Hessian is the model's without limits; a
    # central difference straddling the limit is ~1e3x off, the one-sided one
    # that keeps the constraint rows is O(h) (measured 6e-4 of the largest)
    x = np.r_[0.3, 5e-4, 0.4, 0.2, -0.1, 0.3, np.linspace(0.1, 0.7, 7)][None]
    u = np.linspace(0.6, 0.0, 7)[None]
    steps = derivatives.FD2_EPS, derivatives.FD2_OUTER_EPS
    fd2 = [
        derivatives._native_fd2_host(finger.load_finger(joint_limits=lim), *steps)
        for lim in (True, False)
    ]
    near, free = fd2[0](x, u)[2], fd2[1](x, u)[2]
    np.testing.assert_allclose(near, free, atol=2e-3 * np.abs(free).max())


def test_native_fd2_runs_ddp_as_autodiff_does():
    """DDP with ``native_fd2`` takes the steps DDP with exact Hessians takes: on
    the pure-JAX pendulum (cheap to compile) with MuJoCo's pendulum, the same
    Euler step to 1e-12, as its native model (same iterations, cost to 1e-9)."""
    twin = pendulum(horizon=40, dynamics="jax")
    native = NativeModel(load_model("pendulum"))
    problems = (twin.problem, dataclasses.replace(twin.problem, native=native))
    out = []
    for problem, provider in zip(problems, ("autodiff", "native_fd2"), strict=True):
        cfg = SolverConfig(
            variant="ddp", derivatives=provider, box="boxqp", max_iterations=60
        )
        x0, U0 = jnp.asarray(twin.x0), twin.initial_controls()
        out.append(make_solver(problem, cfg)(x0, U0, twin.params, solver_params()))
    a, b = out
    assert int(a.status) == int(b.status) == CONVERGED
    assert int(a.iterations) == int(b.iterations) > 2
    assert float(b.cost) == pytest.approx(float(a.cost), rel=1e-9)
    with pytest.raises(ValueError, match="native model"):
        make_solver(twin.problem, SolverConfig(variant="ddp", derivatives="native_fd2"))


def test_study_merges_records_and_keeps_the_lowest_J(tmp_path):
    from pijax.experiments.finger.report import multistart_markdown
    from pijax.experiments.finger.study import _merge_record, _start_order

    def rec(algo, start, cost, J, model="A"):
        peaks = dict.fromkeys(finger.TENDONS, 1.0) | {"FDS": 2.0 + start}
        return {
            "task": "finger_flex", "model": model, "dtype": "float64",
            "algo": algo, "start": start, "cost": cost, "J": J,
            "iterations": 1, "status": "converged", "wall_s": 0.0,
            "peak_tension_N": peaks, "joint_errors_rad": {},
        }  # fmt: skip

    best = tmp_path / "best_finger_flex_A_float64.npz"
    _merge_record(tmp_path, "float64", rec("ilqg", 0, 3.0, 2.0), np.zeros((2, 7)))
    _merge_record(tmp_path, "float64", rec("ilqg", 2, 2.5, 1.5), np.ones((2, 7)))
    # a lower objective but a higher J: not the best controls
    _merge_record(tmp_path, "float64", rec("ddp", 1, 1.8, 1.8), np.full((2, 7), 2))
    np.testing.assert_array_equal(np.load(best)["U"], 1.0)
    # a rerun replaces its record
    _merge_record(tmp_path, "float64", rec("ddp", 1, 1.2, 1.2), np.full((2, 7), 3))
    records = json.loads((tmp_path / "multistart_float64.json").read_text())
    assert [(r["algo"], r["start"], r["J"]) for r in records] == [
        ("ilqg", 0, 2.0), ("ilqg", 2, 1.5), ("ddp", 1, 1.2)
    ]  # fmt: skip
    np.testing.assert_array_equal(np.load(best)["U"], 3.0)
    # start 0 first, then the best earlier iLQG start, then the rest
    assert _start_order(records, "finger_flex", "A", "float64", [1, 2, 0, 3]) == [
        0, 2, 1, 3
    ]  # fmt: skip
    md = multistart_markdown(tmp_path)
    assert "| finger_flex | A | float64 | ddp | 1 | 1.2 (1) | 1.2 |" in md
    assert "A: ddp start 1, J 1.2" in md


@pytest.mark.heavy
def test_runner_ilqg_native_fd_solves_the_full_finger_tap():
    """The runner's iLQG (native_fd, box-QP, the library's 1000-iteration cap)
    on the full-length finger_tap, model A, from zero commands. With the
    joint-range barrier (the default, w_L = 1000) it converges (certified)
    near zero cost inside the ranges: 652 iterations, J 0.004579, measured with
    MuJoCo / MJX 4.2.0. Without the barrier (w_L = 0) MuJoCo's own soft joint
    limits alone shape the problem; under the older MuJoCo / MJX pair of the
    earlier stops it converged at 0.00458, under 4.2.0 the iterates cycle
    between J 0.004512 and 0.004541 (4000 iterations measured, max |Q_u|
    1.7e-3 at the end, never the certificate; at the old 200-iteration cap
    0.00452), so that case is no longer run here. Two earlier versions of the
    noisy variants' overshoot test failed here: as a lax.cond around the
    host-callback expansion it deadlocked XLA:CPU, and alone (no fallback to
    the largest decreasing step) it rejected every step and stalled at a cost
    of 20.3 after 75 iterations. So it runs in a subprocess with a timeout: a
    hang fails."""
    import textwrap

    code = textwrap.dedent(
        """
        import jax, jax.numpy as jnp
        jax.config.update("jax_enable_x64", True)
        from pijax import envs
        from pijax.runner import trajopt
        from pijax.experiments.finger.study import compose
        from pijax.trajopt import STATUS_NAMES
        cfg = compose("finger_tap", ["task.moment_arms=A",
                      "algo.derivatives=native_fd"])
        task = envs.make_task("finger_tap", **cfg["task"])
        solver, sp = trajopt.build(cfg["algo"], task)
        r = solver(jnp.asarray(task.x0), task.initial_controls(jnp.float64),
                   task.params, sp)
        print(STATUS_NAMES[int(r.status)], int(r.iterations), float(r.cost),
              task.limit_excess_deg(r.X).max())
        """
    )
    out = run_python(code, timeout=240)
    assert out.returncode == 0, out.stderr[-2000:]
    (barrier,) = (line.split() for line in out.stdout.strip().splitlines())
    assert barrier[0] == "converged", out.stdout
    assert float(barrier[2]) < 0.01, out.stdout  # 0.004579 measured
    assert float(barrier[3]) < 0.5, out.stdout  # deg past a range (0.0 measured)
