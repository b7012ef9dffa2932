"""DMPs: goal convergence, exact imitation, min-jerk, rhythmic period, gradients."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from pijax import dmp

FORMS = ["thesis", "ijspeert2013"]


@pytest.mark.parametrize("form", FORMS)
def test_reaches_goal_with_arbitrary_weights(form):
    cfg = dmp.DMPConfig(n_dof=3, duration=2.0, formulation=form)
    theta = 50.0 * jax.random.normal(jax.random.PRNGKey(1), (3, 10))
    if form == "ijspeert2013":
        theta = theta / 50.0
    y0, g = jnp.array([0.0, 1.0, -0.5]), jnp.array([1.0, -1.0, 0.7])
    traj = dmp.rollout(cfg, y0, g, theta)
    amp = jnp.abs(g - y0)
    assert jnp.all(jnp.abs(traj.y[-1] - g) < 5e-3 * amp)
    assert jnp.all(jnp.abs(traj.yd[-1]) < 5e-2 * amp)
    # and the forcing really shaped the movement
    flat = dmp.rollout(cfg, y0, g, jnp.zeros((3, 10)))
    assert jnp.max(jnp.abs(flat.y - traj.y)) > 1e-2


@pytest.mark.parametrize("form", FORMS)
def test_forcing_is_basis_times_theta(form):
    cfg = dmp.DMPConfig(n_dof=2, formulation=form)
    theta_t = jax.random.normal(jax.random.PRNGKey(2), (cfg.n_steps, 2, 10))
    traj = dmp.rollout(cfg, jnp.zeros(2), jnp.array([1.0, 2.0]), theta_t)
    np.testing.assert_allclose(
        traj.f, jnp.einsum("ndb,ndb->nd", traj.basis, theta_t), rtol=1e-12
    )
    assert traj.y.shape == (cfg.n_steps + 1, 2) and traj.psi.shape == (cfg.n_steps, 10)
    assert traj.basis.shape == (cfg.n_steps, 2, 10)


@pytest.mark.parametrize("form", FORMS)
def test_fit_recovers_weights_exactly(form):
    cfg = dmp.DMPConfig(n_dof=3, duration=1.0, formulation=form)
    theta = jax.random.normal(jax.random.PRNGKey(3), (3, 10)) * (
        30.0 if form == "thesis" else 1.0
    )
    g = jnp.array([1.0, 2.0, -1.0])
    traj = dmp.rollout(cfg, jnp.zeros(3), g, theta)
    fitted = dmp.fit(cfg, traj.y, goal=g)
    np.testing.assert_allclose(
        fitted, theta, rtol=1e-7, atol=1e-7 * float(jnp.abs(theta).max())
    )


@pytest.mark.parametrize(
    "form,n_basis,alpha_x", [("ijspeert2013", 10, 4.0), ("thesis", 20, 25.0 / 3.0)]
)
def test_imitation_of_min_jerk(form, n_basis, alpha_x):
    cfg = dmp.DMPConfig(n_basis=n_basis, alpha_x=alpha_x, formulation=form)
    demo = dmp.min_jerk(0.0, 1.0, cfg.duration, cfg.dt)
    theta = dmp.fit(cfg, demo)
    traj = dmp.rollout(cfg, jnp.zeros(1), jnp.ones(1), theta)
    rmse = float(jnp.sqrt(jnp.mean((traj.y - demo) ** 2)))
    assert rmse < 1e-3 * 1.0


def test_min_jerk_boundary_conditions():
    y = dmp.min_jerk([0.0, 1.0], [1.0, -1.0], 0.5, 0.001)
    np.testing.assert_allclose(y[0], [0.0, 1.0])
    np.testing.assert_allclose(y[-1], [1.0, -1.0])
    v = np.diff(y, axis=0) / 0.001
    assert np.all(np.abs(v[0]) < 1e-2) and np.all(np.abs(v[-1]) < 1e-2)
    # peak velocity of a min-jerk profile is 1.875 amplitude / duration, at mid-time
    np.testing.assert_allclose(
        np.abs(v).max(axis=0), 1.875 * np.array([1, 2]) / 0.5, rtol=1e-3
    )


def test_grad_through_rollout_matches_finite_differences():
    cfg = dmp.DMPConfig(n_dof=1)
    theta = 0.5 * jax.random.normal(jax.random.PRNGKey(4), (1, 10))

    def loss(th):
        return jnp.sum(dmp.rollout(cfg, jnp.zeros(1), jnp.ones(1), th).y[20:30] ** 2)

    g = jax.grad(loss)(theta)
    eps = 1e-6
    for b in (0, 3, 7):
        e = jnp.zeros_like(theta).at[0, b].set(eps)
        fd = (loss(theta + e) - loss(theta - e)) / (2 * eps)
        np.testing.assert_allclose(g[0, b], fd, rtol=1e-5, atol=1e-9)


def test_unknown_formulation_lists_valid_ones():
    with pytest.raises(ValueError, match="ijspeert2013"):
        dmp.DMPConfig(formulation="bogus")


def test_rhythmic_dmp_oscillates_with_configured_period():
    period = 0.8
    cfg = dmp.RhythmicDMPConfig(period=period, duration=8 * period, dt=0.001)
    theta = 20.0 * jnp.cos(jnp.linspace(0, 2 * jnp.pi, 10, endpoint=False))[None]
    traj = dmp.rhythmic_rollout(
        cfg, jnp.zeros(1), jnp.array([0.3]), theta, amplitude=1.0, v_start=0.2
    )
    t = np.arange(cfg.n_steps + 1) * cfg.dt
    y = np.asarray(traj.y[:, 0])
    tail = t > 4 * period  # after the transient
    yc = y[tail] - y[tail].mean()
    up = np.where((yc[:-1] < 0) & (yc[1:] >= 0))[0]
    measured = np.mean(np.diff(t[tail][up]))
    assert abs(measured - period) < 0.01 * period
    assert np.ptp(yc) > 1e-2  # it really oscillates
    # the Hopf-like canonical system converges to its amplitude r (eqs 6.4-6.5)
    np.testing.assert_allclose(np.linalg.norm(np.asarray(traj.v[-1])), 1.0, rtol=1e-6)
    # anchor: the oscillation is centred near the set point g
    assert abs(y[tail].mean() - 0.3) < 0.05
