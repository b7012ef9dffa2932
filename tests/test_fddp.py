"""Feasibility-driven DDP (pijax.trajopt.fddp) and the cart-double-pendulum task.

Checkable math: on a linear-quadratic problem the Gauss-Newton model with gaps
is exact, so one full FDDP step from any state guess lands on the LQ optimum
(the single-shooting iLQR solution) with every gap closed; from a feasible
start (no state guess) FDDP is iLQR step for step; batched solves equal single
ones. The cart-double-pendulum twin equals ``mj_step``; its FDDP solution
holds the pendulum when replayed in native MuJoCo, where iLQR's falls.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pijax.trajopt import (
    CONVERGED,
    Problem,
    SolverConfig,
    make_batch_solver,
    make_solver,
    rollout,
    solver_params,
)
from pijax.trajopt.fddp import defects


@pytest.fixture(autouse=True, scope="module")
def _x64():
    x64 = bool(jax.config.jax_enable_x64)
    jax.config.update("jax_enable_x64", True)
    yield
    jax.config.update("jax_enable_x64", x64)


def _lq(bounded=False, T=12):
    """A random stable-ish linear system with quadratic costs (n = 3, m = 2)."""
    rng = np.random.default_rng(3)
    A = np.eye(3) + 0.1 * rng.normal(size=(3, 3))
    B = 0.1 * rng.normal(size=(3, 2))
    Q, R = np.diag([1.0, 2.0, 0.5]), np.diag([0.3, 0.1])
    A, B, Q, R = map(jnp.asarray, (A, B, Q, R))

    problem = Problem(
        dynamics=lambda x, u, t, p: A @ x + B @ u,
        cost=lambda x, u, t, p: 0.5 * (x @ Q @ x + u @ R @ u),
        terminal_cost=lambda x, p: 5.0 * x @ x,
        n_state=3,
        n_control=2,
        horizon=T,
        dt=1.0,
        discrete=True,
        lower=(-0.5, -0.5) if bounded else None,
        upper=(0.5, 0.5) if bounded else None,
    )
    x0 = jnp.array([1.0, -2.0, 0.5])
    guess = jnp.asarray(rng.normal(size=(T + 1, 3)))  # far from any trajectory
    return problem, x0, jnp.zeros((T, 2)), guess


@pytest.fixture(scope="module")
def lq():
    """The LQ problem, its iLQR optimum and the compiled FDDP solver."""
    problem, x0, U0, guess = _lq()
    sp = solver_params()
    lqr = make_solver(problem, SolverConfig(variant="ilqr"))(x0, U0, None, sp)
    fddp = make_solver(problem, SolverConfig(variant="fddp"))
    return problem, x0, U0, guess, sp, lqr, fddp


def test_one_full_step_closes_the_gaps_at_the_lq_optimum(lq):
    problem, x0, U0, guess, sp, lqr, fddp = lq
    assert int(lqr.status) == CONVERGED
    res = fddp(x0, U0, None, sp, guess)
    assert float(jnp.max(jnp.abs(defects(problem, guess, U0, None)))) > 0.5
    # one step, then the certificate: the full step was accepted, feasible (X
    # is the roll-out of U) and optimal
    assert int(res.status) == CONVERGED and int(res.iterations) == 1
    np.testing.assert_allclose(res.X, rollout(problem, x0, res.U, None), atol=1e-12)
    np.testing.assert_allclose(res.U, lqr.U, atol=1e-9)
    np.testing.assert_allclose(float(res.cost), float(lqr.cost), rtol=1e-12)


def test_batched_fddp_equals_single_solves(lq):
    problem, x0, U0, guess, sp, lqr, fddp = lq
    starts = jnp.stack([x0, -0.5 * x0])
    guesses = jnp.stack([guess, 2.0 * guess])
    res = make_batch_solver(problem, SolverConfig(variant="fddp"))(
        starts, U0, None, sp, guesses
    )
    for i in range(2):
        one = fddp(starts[i], U0, None, sp, guesses[i])
        assert int(one.status) == int(res.status[i]) == CONVERGED
        np.testing.assert_allclose(float(res.cost[i]), float(one.cost), rtol=1e-9)
        np.testing.assert_allclose(res.U[i], one.U, atol=1e-9)


def test_box_fddp_reaches_the_box_ilqr_optimum_from_a_guess():
    problem, x0, U0, guess = _lq(bounded=True)
    sp = solver_params()
    box = make_solver(problem, SolverConfig(variant="ilqr"))(x0, U0, None, sp)
    fddp = make_solver(problem, SolverConfig(variant="fddp"))
    res = fddp(x0, U0, None, sp, guess)
    assert int(box.status) == CONVERGED and int(res.status) == CONVERGED
    assert np.any(np.abs(np.asarray(box.U)) >= 0.5 - 1e-12)  # a bound is active
    assert np.all(np.abs(np.asarray(res.U)) <= 0.5)
    np.testing.assert_allclose(res.X, rollout(problem, x0, res.U, None), atol=1e-12)
    np.testing.assert_allclose(float(res.cost), float(box.cost), rtol=1e-9)


def test_without_a_guess_fddp_is_ilqr():
    from pijax.envs.trajopt_tasks import unicycle

    task = unicycle(horizon=40)
    p, sp = task.problem, solver_params()
    U0, x0 = task.initial_controls(jnp.float64), jnp.asarray(task.x0)
    ilqr = make_solver(p, SolverConfig(variant="ilqr"))(x0, U0, task.params, sp)
    same = make_solver(p, SolverConfig(variant="fddp"))(x0, U0, task.params, sp)
    assert int(same.status) == CONVERGED and int(same.iterations) > 3
    np.testing.assert_array_equal(same.cost_history, ilqr.cost_history)


def test_initial_states_are_validated():
    problem, x0, U0, guess = _lq()
    sp = solver_params()
    with pytest.raises(ValueError, match="variant='fddp'"):
        make_solver(problem, SolverConfig(variant="ilqr"))(x0, U0, None, sp, guess)
    with pytest.raises(ValueError, match="shape"):
        make_solver(problem, SolverConfig(variant="fddp"))(x0, U0, None, sp, guess[1:])
    with pytest.raises(ValueError, match="clamp_step"):
        SolverConfig(variant="fddp", box="clamp_step")


def test_cart_double_pendulum_twin_equals_mujoco():
    import mujoco
    from pijax.envs.trajopt_tasks import cart_double_pendulum, load_model

    step = jax.jit(cart_double_pendulum().problem.dynamics)
    model = load_model("cart_double_pendulum")
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    for _ in range(10):
        x, u = rng.normal(size=6), 10 * rng.normal(size=1)
        data.qpos[:], data.qvel[:], data.ctrl[:] = x[:3], x[3:], u
        mujoco.mj_step(model, data)
        got = np.asarray(step(jnp.asarray(x), jnp.asarray(u), 0, None))
        np.testing.assert_allclose(got, np.r_[data.qpos, data.qvel], atol=1e-12)


def _replay(X, U, K):
    """The policy ``u = U + K (x - X)`` in native MuJoCo: states ``[T+1, n]``."""
    import mujoco
    from pijax.envs.trajopt_tasks import load_model

    model = load_model("cart_double_pendulum")
    lo, hi = model.actuator_ctrlrange.T
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = X[0, :3], X[0, 3:]
    out = [X[0]]
    for t in range(U.shape[0]):
        x = np.r_[data.qpos, data.qvel]
        data.ctrl[:] = np.clip(U[t] + K[t] @ (x - X[t]), lo, hi)
        mujoco.mj_step(model, data)
        out.append(np.r_[data.qpos, data.qvel])
    return np.array(out)


@pytest.mark.slow
def test_cart_double_pendulum_fddp_holds_it_where_ilqr_falls():
    from pijax.envs.trajopt_tasks import cart_double_pendulum

    task = cart_double_pendulum()  # T = 100, tilt 0.1 rad, zero controls
    p, sp = task.problem, solver_params()
    x0, U0 = jnp.asarray(task.x0), task.initial_controls(jnp.float64)
    guess = jnp.asarray(task.state_guess)
    fddp = make_solver(p, SolverConfig(variant="fddp", max_iterations=300))
    res = fddp(x0, U0, task.params, sp, guess)
    assert int(res.status) == CONVERGED
    X = _replay(*(np.asarray(a) for a in (res.X, res.U, res.K)))
    links = np.stack([X[:, 1], X[:, 1] + X[:, 2]], axis=1)  # absolute link angles
    assert np.max(np.abs(links[-1])) <= 0.05  # upright at the end
    assert np.max(np.abs(links)) <= 0.15  # never far from it
    np.testing.assert_allclose(X, np.asarray(res.X), atol=0.05)

    # iLQR's single-shooting start falls, and so does its solution
    ilqr = make_solver(p, SolverConfig(variant="ilqr", max_iterations=300))
    bad = ilqr(x0, U0, task.params, sp)
    Xb = _replay(*(np.asarray(a) for a in (bad.X, bad.U, bad.K)))
    links_b = np.stack([Xb[:, 1], Xb[:, 1] + Xb[:, 2]], axis=1)
    assert np.max(np.abs(links_b)) > np.pi / 2  # fallen
    assert np.max(np.abs(links_b[-1])) > 0.05
    assert float(bad.cost) > 100 * float(res.cost)
