"""Path-integral control for general systems (thesis ch. 4) against Riccati.

The reference is the discrete Riccati recursion of the Euler-discretised
problem the sampler sees, ``x_{t+1} = (I + A dt) x_t + G dt u_t`` with step cost
``dt (x^T Q x + u^T R u) / 2``: with ``Sigma_eps = lambda R^-1 / dt`` it is
exactly linearly solvable, so the path-integral plan must equal the Riccati
plan ``u*_t = -K_t x*_t`` at every step as ``K`` grows.
"""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import LQ_DT, LQ_T, ONE_D, lq_problem, riccati

from pijax import pi_control as pc
from pijax.trajopt.problem import Problem

DT, T = LQ_DT, LQ_T
T_SHORT, DT_SHORT = 10, 0.1  # the plan tests' horizon (1 s)
LAM1, LAM2, ITS = 0.02, 0.05, 5  # lambda (1-D, 2-D), iterations (of at most 20)


@functools.cache
def _plan(problem, K, mode, iterations, plan_weights="path", risk=False, cov="fixed"):
    cfg = pc.PIControlConfig(
        n_samples=K,
        mode=mode,
        state_dependent_G=False,
        risk_sensitive=risk,
        plan_weights=plan_weights,
        covariance=cov,
    )
    ctl = pc.make_pi_control(cfg, problem, None, jnp.ones(problem.n_state))
    zeros = jnp.zeros((problem.horizon, problem.n_control))
    return jax.jit(lambda k, x0, p: ctl.solve(k, x0, zeros, p, iterations))


# 2-D, partitioned state: x = (position, velocity); two controls act on the
# velocity only (G^(c) = [1, 1] is not square), R = diag(1, 2).
TWO_D = dict(
    A=[[0.0, 1.0], [0.0, -0.2]],
    G=[[0.0, 0.0], [1.0, 1.0]],
    Q=np.diag([1.0, 0.1]),
    R=np.diag([1.0, 2.0]),
    Qf=np.diag([5.0, 1.0]),
)
CASES = {"1d": (ONE_D, [1.0], LAM1), "2d": (TWO_D, [1.0, 0.0], LAM2)}
SHORT = dict(horizon=T_SHORT, dt=DT_SHORT)  # K = 65536 on a short horizon: fast


def plan_error(case, K, iterations, **kw):
    sysd, x0, lam = CASES[case]
    U_star = riccati(**sysd, x0=x0, **SHORT)[0]
    solve = _plan(lq_problem(**sysd, **SHORT), K, "iterative", iterations, **kw)
    st, info = solve(jax.random.PRNGKey(K), jnp.asarray(x0), pc.pi_control_params(lam))
    err = np.max(np.abs(np.asarray(st.U) - U_star)) / np.max(np.abs(U_star))
    return err, info


@pytest.mark.slow
@pytest.mark.parametrize("case", ["1d", "2d"])
def test_whole_plan_matches_discrete_riccati(case):
    err, info = plan_error(case, 65536, ITS)
    assert err < 0.02  # max_t |u_t - u*_t| / max |u*|, every step of the plan
    assert float(info.ess[-1]) > 1000
    small, _ = plan_error(case, 1024, ITS)
    assert err < 0.5 * small  # the error is variance: it falls with K


def test_cost_to_go_weights_shrink_the_plan_as_the_desirability_tilt_predicts():
    """The cause of the old decaying plan: weighting step t by S(tau_t) alone
    averages u*(x_t) = -K_t x_t over the sampling law N(m_t, Sigma_t) tilted by
    psi_t(x) ~ exp(-x^T P_t x / 2 lambda) only, i.e. at the mean
    (I + Sigma_t P_t / lambda)^-1 m_t; iterated, m_t is the plan's own rollout."""
    sysd, x0, lam = ONE_D, [1.0], 0.1
    A, G, R = (np.asarray(sysd[k], float) for k in "AGR")
    _, _, Ks, Ps = riccati(**sysd, x0=x0, **SHORT)
    F, B = np.eye(1) + A * DT_SHORT, G * DT_SHORT
    m, Sig, pred = np.asarray(x0), np.zeros((1, 1)), []
    for t in range(T_SHORT):
        pred.append(-Ks[t] @ np.linalg.solve(np.eye(1) + Sig @ Ps[t] / lam, m))
        m = F @ m + B @ pred[-1]
        Sig = F @ Sig @ F.T + lam * G @ np.linalg.inv(R) @ G.T * DT_SHORT
    pred = np.array(pred)
    U_star = riccati(**sysd, x0=x0, **SHORT)[0]
    solve = _plan(lq_problem(**sysd, **SHORT), 16384, "iterative", 8, "cost_to_go")
    st, _ = solve(jax.random.PRNGKey(3), jnp.asarray(x0), pc.pi_control_params(lam))
    U = np.asarray(st.U)
    scale = np.max(np.abs(U_star))
    assert np.max(np.abs(U - pred)) < 0.03 * scale  # the prediction holds
    assert np.max(np.abs(U - U_star)) > 0.15 * scale  # and it is a large bias
    assert pred[-1, 0] / U_star[-1, 0] < 0.8


def test_ess_target_is_met_and_keeps_the_lq_plan_unbiased():
    sysd, x0, lam = CASES["1d"]
    U_star = riccati(**sysd, x0=x0, **SHORT)[0]
    solve = _plan(lq_problem(**sysd, **SHORT), 8192, "iterative", 15)
    st, info = solve(
        jax.random.PRNGKey(0), jnp.asarray(x0), pc.pi_control_params(lam, ess=0.2)
    )
    np.testing.assert_allclose(np.asarray(info.ess), 0.2 * 8192, rtol=1e-3)
    err = np.max(np.abs(np.asarray(st.U) - U_star)) / np.max(np.abs(U_star))
    assert err < 0.05


def test_adapted_covariance_keeps_the_lq_plan_unbiased():
    """The fixed point of v_bar <- E_P[v] for a quadratic J does not depend on
    the sampling covariance, so adapting it keeps the plan exact."""
    sysd, x0, lam = CASES["1d"]
    U_star = riccati(**sysd, x0=x0, **SHORT)[0]
    prob = lq_problem(**sysd, **SHORT)
    solve = _plan(prob, 8192, "iterative", 15, cov="adapted")
    params = pc.pi_control_params(lam, ess=0.2, cov_rate=0.5)
    st, info = solve(jax.random.PRNGKey(0), jnp.asarray(x0), params)
    err = np.max(np.abs(np.asarray(st.U) - U_star)) / np.max(np.abs(U_star))
    assert err < 0.05
    C = np.asarray(st.C)
    assert C.shape == (T_SHORT, T_SHORT) and np.all(np.linalg.eigvalsh(C) > 0)
    assert not np.allclose(C, np.eye(T_SHORT), atol=0.05)  # it did adapt
    ctl = pc.make_pi_control(
        pc.PIControlConfig(n_samples=8, covariance="adapted"), prob, None, x0
    )
    with pytest.raises(ValueError, match="automatic temperature"):
        ctl.check(pc.pi_control_params(lam, cov_rate=0.1))
    with pytest.raises(ValueError, match="cov_rate > 0"):
        ctl.check(pc.pi_control_params(lam, ess=0.1))
    with pytest.raises(ValueError, match="cov_rate"):
        pc.pi_control_params(lam, cov_rate=1.0)


def test_rank_mu_update_follows_the_tilted_gaussian():
    """Draws y ~ N(0, C) weighted by exp(-J(y) / T), J = g^T y + y^T H y / 2:
    the weighted second moment about the old mean is Sigma + s s^T with the
    tilted Gaussian's Sigma = (C^-1 + H / T)^-1 and mean s = -Sigma g / T
    (a Gaussian times a Gaussian); the update keeps the trace."""
    from pijax.weighting import exp_weights

    n, K, temp, c_mu = 3, 200_000, 2.0, 0.4
    rng = np.random.default_rng(0)
    A = rng.normal(size=(n, n))
    C = A @ A.T + np.eye(n)
    C *= n / np.trace(C)
    H = np.diag([4.0, 1.0, 0.1])  # a narrow valley along the last axis
    g = np.array([1.0, 0.0, -0.5])
    y = rng.multivariate_normal(np.zeros(n), C, size=K)
    J = y @ g + 0.5 * np.einsum("ki,ij,kj->k", y, H, y)
    P = exp_weights(jnp.asarray(J), 1.0 / temp)
    C_new = np.asarray(
        pc.adapt_covariance(jnp.asarray(C), P, jnp.asarray(y), jnp.asarray(c_mu))
    )
    tilted = np.linalg.inv(np.linalg.inv(C) + H / temp)
    shift = -tilted @ g / temp
    ref = (1 - c_mu) * C + c_mu * (tilted + np.outer(shift, shift))
    np.testing.assert_allclose(C_new, ref * n / np.trace(ref), atol=0.01)
    np.testing.assert_allclose(np.trace(C_new), n, rtol=1e-9)
    # the variance across the valley (H = 4) fell relative to the one along it
    assert C_new[0, 0] / C_new[2, 2] < 0.9 * C[0, 0] / C[2, 2]


def test_covariance_factor_floors_the_condition_number():
    Q = np.linalg.qr(np.random.default_rng(1).normal(size=(4, 4)))[0]
    C = Q @ np.diag([1.0, 1e-3, 1e-9, 0.0]) @ Q.T  # singular
    B = np.asarray(pc.covariance_factor(jnp.asarray(C)))
    e = np.linalg.eigvalsh(B @ B.T)
    np.testing.assert_allclose(e, [1e-6, 1e-6, 1e-3, 1.0], rtol=1e-6, atol=1e-12)


def test_ess_temperature_bisection_hits_the_target():
    # costs on three scales (NumPy's gamma draw: JAX's compiles for seconds)
    rng = np.random.default_rng(0)
    S = jnp.asarray(rng.gamma(2.0, size=(500, 3)) * np.array([1, 10, 1e4]))
    from pijax.weighting import effective_sample_size, exp_weights

    @jax.jit
    def ess_of(target):
        temp = pc.ess_temperature(S, target)
        return effective_sample_size(exp_weights(S, 1.0 / temp))

    for target in (5.0, 400.0):
        np.testing.assert_allclose(np.asarray(ess_of(target)), target, rtol=1e-4)


@functools.cache
def _risk_solver(c):
    """``(check, jitted solve)`` of the risk-sensitive 1-D plan with noise
    ``c``: built and compiled once, ``gamma`` is a traced params leaf."""
    noise = lambda x, u, t, p: jnp.array([[c]])  # noqa: E731
    prob = lq_problem(**ONE_D, noise=noise, **SHORT)
    cfg = pc.PIControlConfig(
        n_samples=8192, state_dependent_G=False, risk_sensitive=True
    )
    ctl = pc.make_pi_control(cfg, prob, None, jnp.ones(1))
    zeros = jnp.zeros((T_SHORT, 1))
    return ctl.check, jax.jit(lambda k, p: ctl.solve(k, jnp.ones(1), zeros, p, 6))


def _risk_u0(gamma, c=0.6):
    check, solve = _risk_solver(c)
    params = pc.pi_control_params(0.1, gamma)
    check(params)
    st, _ = solve(jax.random.PRNGKey(1), params)
    M = 1.0 - c**2 / gamma  # eq. 2.118: the drift costs R_drift = M^-1
    U_rs = riccati(**ONE_D, x0=[1.0], R_drift=[[1.0 / M]], **SHORT)[0]
    return float(st.U[0, 0]), float(U_rs[0, 0]) / M  # u = R^-1 A v = v / M


@pytest.mark.parametrize("gamma", [0.6, 0.4])
def test_risk_sensitive_iterative_mode_matches_the_risk_sensitive_riccati(gamma):
    u_pi, u_rs = _risk_u0(gamma)
    u_rn = riccati(**ONE_D, x0=[1.0], **SHORT)[0][0, 0]
    assert abs(u_rs) > abs(u_rn)  # risk aversion: stronger control
    assert abs(u_pi - u_rs) < 0.05 * abs(u_rs)


def test_risk_condition_violation_is_refused_before_any_work():
    prob = lq_problem(**ONE_D, noise=lambda x, u, t, p: jnp.array([[2.0]]))
    cfg = pc.PIControlConfig(n_samples=16, risk_sensitive=True)
    ctl = pc.make_pi_control(cfg, prob, None, jnp.ones(1))
    with pytest.raises(ValueError, match="4.58"):
        ctl.check(pc.pi_control_params(0.1, gamma=2.0))  # 1 - 4/2 < 0
    ctl.check(pc.pi_control_params(0.1, gamma=8.0))  # 1 - 4/8 > 0: fine
    with pytest.raises(ValueError, match="temperature"):
        ctl.check(pc.pi_control_params(0.1, gamma=8.0, ess=0.1))


def test_plan_stays_exactly_inside_the_box():
    prob = lq_problem(**ONE_D, bounds=((-0.5,), (0.5,)))  # u* = -1.5 saturates
    cfg = pc.PIControlConfig(n_samples=256, state_dependent_G=False)
    ctl = pc.make_pi_control(cfg, prob, None, jnp.ones(1))
    st, _ = ctl.solve(
        jax.random.PRNGKey(0),
        jnp.ones(1),
        jnp.zeros((T, 1)),
        pc.pi_control_params(0.1),
        3,
    )
    U = np.asarray(st.U)
    assert U.min() >= -0.5 and U.max() <= 0.5  # exactly: no rounding outside
    assert U[0, 0] < -0.2  # pushed towards the bound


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
    with pytest.raises(ValueError, match="ess"):
        pc.pi_control_params(1.0, ess=1.5)
    with pytest.raises(ValueError, match="n_samples"):
        pc.PIControlConfig(n_samples=1)
    with pytest.raises(ValueError, match="plan_weights"):
        pc.PIControlConfig(plan_weights="per_step")


def test_split_is_read_in_one_compiled_call_and_still_refuses():
    """G(x0) of a state-dependent control-affine system against its closed form;
    a non-quadratic control cost and a disturbance outside the range of G are
    still refused (the checks moved into one compiled probe)."""

    def f(x, u, t, p):  # x' = [x1, -sin x0 + (1 + x0^2) u]
        return jnp.stack([x[1], -jnp.sin(x[0]) + (1.0 + x[0] ** 2) * u[0]])

    def prob(cost, noise=None):
        return Problem(
            dynamics=f,
            cost=cost,
            terminal_cost=lambda x, p: x @ x,
            n_state=2,
            n_control=1,
            horizon=T,
            dt=DT,
            noise=noise,
        )

    x0 = jnp.array([0.7, -0.2])
    quad = lambda x, u, t, p: x @ x + 0.5 * 3.0 * u @ u  # noqa: E731
    ca = pc.control_affine(prob(quad), None, x0, jax.random.PRNGKey(0))
    np.testing.assert_allclose(np.asarray(ca.G0), [[0.0], [1.49]], rtol=1e-6)
    np.testing.assert_allclose(np.asarray(ca.R), [[3.0]], rtol=1e-6)
    quartic = lambda x, u, t, p: x @ x + u[0] ** 4 + 0.5 * u @ u  # noqa: E731
    with pytest.raises(ValueError, match="q\\(x\\)"):
        pc.control_affine(prob(quartic), None, x0, jax.random.PRNGKey(0))
    off_range = lambda x, u, t, p: jnp.array([[0.3], [0.0]])  # noqa: E731
    cfg = pc.PIControlConfig(n_samples=16, risk_sensitive=True)
    ctl = pc.make_pi_control(cfg, prob(quad, off_range), None, x0)
    with pytest.raises(ValueError, match="control channels"):
        ctl.check(pc.pi_control_params(0.1, gamma=8.0))
    with pytest.raises(ValueError, match="control channels"):
        ctl.check(pc.pi_control_params(0.1, gamma=8.0), jnp.zeros(2))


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


@pytest.mark.slow
def test_runner_solves_a_pendulum_with_pi_control(tmp_path):
    from helpers import composed
    from pijax.runner import pi_control as runner

    cfg = composed(
        [
            "task=pendulum",
            "task.horizon=30",
            "algo=pi_control",
            "algo.samples=80",
            "algo.iterations=3",
        ]
    )
    m = runner.run(cfg, tmp_path)
    assert m["rollouts"] == 240 and np.isfinite(m["final_cost"])
    assert len(m["effective_sample_size"]) == 3
    assert m["final_ess"] == m["effective_sample_size"][-1]
    np.testing.assert_allclose(
        m["effective_sample_size"], cfg["algo"]["ess"] * 80, 1e-3
    )
    assert (tmp_path / "metrics.json").exists() and (
        tmp_path / "trajectories.png"
    ).exists()
    bad = dict(cfg["algo"], lam=-1.0)
    with pytest.raises(ValueError, match="lambda"):
        runner.settings(bad)
