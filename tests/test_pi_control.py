"""Path-integral control for general systems (thesis ch. 4) against Riccati."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pijax import pi_control as pc
from pijax.trajopt.problem import Problem

DT, T = 0.02, 50


def lq_problem(A, G, Q, R, Qf, noise=None):
    A, G, Q, R, Qf = (jnp.asarray(v, float) for v in (A, G, Q, R, Qf))
    return Problem(
        dynamics=lambda x, u, t, p: A @ x + G @ u,
        cost=lambda x, u, t, p: 0.5 * x @ Q @ x + 0.5 * u @ R @ u,
        terminal_cost=lambda x, p: 0.5 * x @ Qf @ x,
        n_state=A.shape[0],
        n_control=G.shape[1],
        horizon=T,
        dt=DT,
        noise=noise,
    )


def riccati_first_control(A, G, Q, R, Qf, x0, M=None):
    """u*(x0, t0) = -R^-1 G^T P(0) x0 with -P' = Q + A^T P + P A - P M P,
    M = G R^-1 G^T (risk neutral) integrated backwards with RK4 on a fine grid."""
    A, G, Q, R, Qf = (np.asarray(v, float) for v in (A, G, Q, R, Qf))
    M = G @ np.linalg.inv(R) @ G.T if M is None else M
    rhs = lambda P: Q + A.T @ P + P @ A - P @ M @ P
    P, h = Qf.copy(), DT / 50
    for _ in range(T * 50):
        k1 = rhs(P)
        k2 = rhs(P + 0.5 * h * k1)
        k3 = rhs(P + 0.5 * h * k2)
        k4 = rhs(P + h * k3)
        P = P + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
    return -np.linalg.inv(R) @ G.T @ P @ np.asarray(x0)


@functools.cache
def _solver(problem, K, mode, risk, iterations):
    cfg = pc.PIControlConfig(
        n_samples=K, mode=mode, state_dependent_G=False, risk_sensitive=risk
    )
    ctl = pc.make_pi_control(cfg, problem, None, jnp.ones(problem.n_state))
    zeros = jnp.zeros((T, problem.n_control))

    @jax.jit
    def first_controls(keys, x0, params):
        return jax.vmap(lambda k: ctl.solve(k, x0, zeros, params, iterations)[0].U[0])(
            keys
        )

    return ctl, first_controls


def rms_error(problem, K, x0, u_star, lam, mode="passive", gamma=np.inf, risk=False):
    _, f = _solver(problem, K, mode, risk, 1 if mode == "passive" else 4)
    keys = jax.random.split(jax.random.PRNGKey(K), 8)
    u0 = np.asarray(f(keys, jnp.asarray(x0, float), pc.pi_control_params(lam, gamma)))
    return float(np.sqrt(np.mean(np.sum((u0 - u_star) ** 2, axis=-1))))


ONE_D = dict(A=[[0.5]], G=[[1.0]], Q=[[1.0]], R=[[1.0]], Qf=[[1.0]])


@pytest.mark.parametrize("mode", ["passive", "iterative"])
def test_1d_controls_converge_to_riccati_as_samples_grow(mode):
    prob = lq_problem(**ONE_D)
    u_star = riccati_first_control(**ONE_D, x0=[1.0])
    errs = [rms_error(prob, K, [1.0], u_star, 0.1, mode) for K in (64, 1024, 16384)]
    assert errs[2] < 0.5 * errs[0]  # shrinks with K
    assert errs[2] < 0.15 * np.linalg.norm(u_star)
    assert (
        len(pc.make_pi_control(pc.PIControlConfig(), prob, None, jnp.ones(1)).rows) == 1
    )


# 2-D, partitioned state: x = (position, velocity); two controls act on the
# velocity only (G^(c) = [1, 1] is not square), R = diag(1, 2).
TWO_D = dict(
    A=[[0.0, 1.0], [0.0, -0.2]],
    G=[[0.0, 0.0], [1.0, 1.0]],
    Q=np.diag([1.0, 0.1]),
    R=np.diag([1.0, 2.0]),
    Qf=np.diag([5.0, 1.0]),
)


def test_2d_partitioned_system_with_nonsquare_G_converges_to_riccati():
    prob = lq_problem(**TWO_D)
    x0 = [1.0, 0.0]
    u_star = riccati_first_control(**TWO_D, x0=x0)
    ctl = pc.make_pi_control(pc.PIControlConfig(), prob, None, jnp.asarray(x0))
    assert ctl.rows == (1,)  # only the velocity is directly actuated
    errs = [
        rms_error(prob, K, x0, u_star, 0.05, "iterative") for K in (64, 1024, 16384)
    ]
    assert errs[2] < 0.5 * errs[0]
    assert errs[2] < 0.15 * np.linalg.norm(u_star)
    # the local controls keep the R-optimal split between the two inputs:
    # u* is proportional to R^-1 G^T, i.e. u_1 = 2 u_2
    _, f = _solver(prob, 16384, "iterative", False, 4)
    u0 = np.asarray(
        f(
            jax.random.split(jax.random.PRNGKey(0), 2),
            jnp.asarray(x0),
            pc.pi_control_params(0.05),
        )
    )
    np.testing.assert_allclose(u0[:, 0], 2 * u0[:, 1], rtol=1e-8)


def test_square_and_state_independent_special_cases_match_the_general_path():
    prob = lq_problem(**ONE_D)
    x0 = jnp.array([1.0])
    params = pc.pi_control_params(0.1)
    outs = []
    for dep in (False, True):
        cfg = pc.PIControlConfig(n_samples=128, state_dependent_G=dep)
        ctl = pc.make_pi_control(cfg, prob, None, x0)
        st, _ = ctl.solve(jax.random.PRNGKey(1), x0, jnp.zeros((T, 1)), params, 2)
        outs.append(np.asarray(st.U))
    np.testing.assert_allclose(outs[0], outs[1], rtol=1e-10, atol=1e-12)


def test_risk_sensitive_control_follows_the_modified_riccati_and_is_more_aggressive():
    c = 0.6
    noise = lambda x, u, t, p: jnp.array([[c]])
    prob = lq_problem(**ONE_D, noise=noise)
    gamma = 1.0
    M = np.array([[1.0 - c**2 / gamma]])  # eq. 2.118
    u_rs = riccati_first_control(**ONE_D, x0=[1.0], M=M)
    u_rn = riccati_first_control(**ONE_D, x0=[1.0])
    assert abs(u_rs[0]) > abs(u_rn[0])  # risk aversion: stronger control
    err = rms_error(prob, 16384, [1.0], u_rs, 0.1, "iterative", gamma=gamma, risk=True)
    assert err < 0.05 * abs(u_rs[0])
    # gamma -> inf recovers the risk-neutral answer
    err_rn = rms_error(
        prob, 16384, [1.0], u_rn, 0.1, "iterative", gamma=1e12, risk=True
    )
    assert err_rn < 0.05 * abs(u_rn[0])


def test_risk_condition_violation_is_refused_before_any_work():
    prob = lq_problem(**ONE_D, noise=lambda x, u, t, p: jnp.array([[2.0]]))
    cfg = pc.PIControlConfig(n_samples=16, risk_sensitive=True)
    ctl = pc.make_pi_control(cfg, prob, None, jnp.ones(1))
    with pytest.raises(ValueError, match="4.58"):
        ctl.check(pc.pi_control_params(0.1, gamma=2.0))  # 1 - 4/2 < 0
    ctl.check(pc.pi_control_params(0.1, gamma=8.0))  # 1 - 4/8 > 0: fine


def test_non_affine_dynamics_and_bad_numbers_are_refused():
    prob = Problem(
        dynamics=lambda x, u, t, p: x + u**3,
        cost=lambda x, u, t, p: x @ x + u @ u,
        terminal_cost=lambda x, p: x @ x,
        n_state=1,
        n_control=1,
        horizon=T,
        dt=DT,
    )
    with pytest.raises(ValueError, match="control-affine"):
        pc.make_pi_control(pc.PIControlConfig(), prob, None, jnp.ones(1))
    with pytest.raises(ValueError, match="lambda"):
        pc.pi_control_params(-1.0)
    with pytest.raises(ValueError, match="n_samples"):
        pc.PIControlConfig(n_samples=1)


def test_nan_samples_get_zero_weight_and_are_counted():
    prob = Problem(
        dynamics=lambda x, u, t, p: u,
        cost=lambda x, u, t, p: jnp.where(x[0] > 1.0, jnp.nan, x @ x) + 0.5 * u @ u,
        terminal_cost=lambda x, p: x @ x,
        n_state=1,
        n_control=1,
        horizon=T,
        dt=DT,
    )
    ctl = pc.make_pi_control(pc.PIControlConfig(n_samples=64), prob, None, jnp.zeros(1))
    st, info = ctl.solve(
        jax.random.PRNGKey(0),
        jnp.zeros(1),
        jnp.zeros((T, 1)),
        pc.pi_control_params(0.5),
        1,
    )
    assert 0 < int(info.nan_samples[0]) < 64
    assert bool(jnp.all(jnp.isfinite(st.U)))


def test_runner_solves_a_pendulum_with_pi_control(tmp_path):
    import pathlib

    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from experiments import pi_control as runner

    root = pathlib.Path(__file__).resolve().parents[1]
    with initialize_config_dir(version_base=None, config_dir=str(root / "configs")):
        cfg = compose(
            "config",
            overrides=[
                "task=pendulum",
                "task.horizon=30",
                "algo=pi_control",
                "algo.samples=32",
                "algo.iterations=3",
            ],
        )
    cfg = OmegaConf.to_container(cfg, resolve=True)
    assert cfg["algo"]["lam"] == 0.001  # the tuned value for this task
    m = runner.run(cfg, tmp_path)
    assert m["rollouts"] == 96 and np.isfinite(m["final_cost"])
    assert m["cost_history"][-1] <= m["cost_history"][0] * 1.5
    assert (tmp_path / "metrics.json").exists() and (
        tmp_path / "trajectories.png"
    ).exists()
    bad = dict(cfg["algo"], lam=-1.0)
    with pytest.raises(ValueError, match="lambda"):
        runner.settings(bad)
