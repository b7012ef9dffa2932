"""MPPI (Williams et al. 2017) on LQ problems against discrete Riccati."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import ONE_D, lq_problem, riccati

from pijax import mppi

H, DT = 20, 0.05


def test_savgol_matrix_keeps_quadratics_and_is_off_at_zero():
    S = mppi.savgol_matrix(30, 7)
    t = np.arange(30.0)
    quad = 0.3 * t**2 - 2 * t + 1
    np.testing.assert_allclose(S @ quad, quad, atol=1e-9)
    assert np.allclose(S.sum(1), 1.0)
    np.testing.assert_array_equal(mppi.savgol_matrix(30, 0), np.eye(30))
    wiggle = (-1.0) ** t
    assert np.abs(S[5:-5] @ wiggle).max() < 0.5  # high frequencies are damped


def test_mppi_updates_converge_to_the_riccati_plan():
    """Full-cost weights exp(-J(v) / T): for quadratic J the fixed point of
    U <- E_P[v] is the minimiser, at any noise and temperature."""
    prob = lq_problem(**ONE_D, horizon=H, dt=DT)
    U_star = riccati(**ONE_D, x0=[1.0], horizon=H, dt=DT)[0]
    ctl = mppi.make_mppi(mppi.MPPIConfig(n_samples=4096), prob)
    params = mppi.mppi_params(0.5, ess=0.2)

    def run(key):
        return jax.lax.scan(
            lambda s, _: ctl.update(s, jnp.ones(1), params, None),
            ctl.init(key, jnp.zeros((H, 1))),
            None,
            length=30,
        )

    st, info = jax.jit(run)(jax.random.PRNGKey(0))
    np.testing.assert_allclose(np.asarray(info.ess), 0.2 * 4096, rtol=1e-3)
    err = np.max(np.abs(np.asarray(st.U) - U_star)) / np.max(np.abs(U_star))
    assert err < 0.05


def test_closed_loop_mppi_tracks_receding_horizon_lqr():
    prob = lq_problem(**ONE_D, horizon=H, dt=DT)
    n_steps = 30
    ctl = mppi.make_mppi(mppi.MPPIConfig(n_samples=1024, iterations=3), prob)
    params = mppi.mppi_params(0.5, ess=0.2)
    res = jax.jit(
        lambda k: ctl.mpc(k, jnp.ones(1), jnp.zeros((H, 1)), params, None, n_steps)
    )(jax.random.PRNGKey(1))
    # receding-horizon LQR: the first gain of the H-step Riccati, every step
    K0 = riccati(**ONE_D, x0=[1.0], horizon=H, dt=DT)[2][0]
    F, B = 1 + 0.5 * DT, DT
    x, X, U = np.ones(1), [np.ones(1)], []
    for _ in range(n_steps):
        U.append(-K0 @ x)
        x = F * x + B * U[-1]
        X.append(x)
    full = dataclasses.replace(prob, horizon=n_steps)
    cost = lambda X, U: float(  # noqa: E731
        __import__("pijax").trajopt.problem.trajectory_cost(
            full, jnp.asarray(np.array(X)), jnp.asarray(np.array(U)), None
        )
    )
    c_mppi, c_lqr = cost(res.X, res.U), cost(X, U)
    assert c_lqr <= c_mppi < 1.05 * c_lqr
    # once warm started, the applied controls follow the LQR feedback (three
    # updates of 1024 samples per step: a few % of |u| of sampling noise)
    dev = np.abs(np.asarray(res.U[3:, 0]) - np.array(U)[3:, 0])
    assert dev.mean() < 0.05 and dev.max() < 0.2


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="noise"):
        mppi.mppi_params(0.0)
    with pytest.raises(ValueError, match="ess"):
        mppi.mppi_params(1.0, ess=1.0)
    with pytest.raises(ValueError, match="smoothing"):
        mppi.MPPIConfig(smoothing=4)
    with pytest.raises(ValueError, match="n_samples"):
        mppi.MPPIConfig(n_samples=1)


@pytest.mark.slow
def test_runner_runs_mppi_closed_loop_on_the_pendulum(tmp_path):
    from helpers import composed
    from pijax.runner import pi_control as runner

    cfg = composed(
        [
            "task=pendulum",
            "algo=mppi",
            "algo.samples=16",
            "algo.horizon=10",
            "algo.steps=5",
        ]
    )
    assert cfg["algo"]["noise"] == 1.0  # the tuned value for this task
    m = runner.run_mppi(cfg, tmp_path)
    assert m["closed_loop_steps"] == 5 and np.isfinite(m["final_cost"])
    assert len(m["effective_sample_size"]) == 5
    assert (tmp_path / "metrics.json").exists()
    with pytest.raises(ValueError, match="noise"):
        runner.mppi_settings(dict(cfg["algo"], noise=-1.0))
