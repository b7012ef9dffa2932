"""PI2-CMA, PI^BB and the evosax CMA-ES wrapper: the covariance update stays
symmetric positive definite, the PI^BB update against NumPy, the wrapper gives
evosax's own numbers, and all three lower the reach cost."""

import types

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from evosax.algorithms import CMA_ES
from hypothesis import given, settings
from hypothesis import strategies as st

from pijax import cmaes, engine, envs, pi2_cma, pibb
from pijax.learner import Batch
from pijax.task import TaskSpec

_D, _K, _B = 3, 6, 4


@jax.jit
def _adapt(old, P, eps, lr, lower_relative, diag):
    params = pi2_cma.covar_params(1.0)._replace(lr=lr, lower_relative=lower_relative)
    est = pi2_cma.weighted_outer(P, eps)
    full = pi2_cma.adapt_covariance(old, est, params, "full")
    return jnp.where(diag, pi2_cma.adapt_covariance(old, est, params, "diag"), full)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    log_scale=st.floats(-6, 3),
    lr=st.floats(0.05, 1.0),
    lower_relative=st.floats(1e-4, 0.5),
    diag=st.booleans(),
    sparse=st.booleans(),
)
def test_covariance_update_stays_symmetric_positive_definite(
    seed, log_scale, lr, lower_relative, diag, sparse
):
    rng = np.random.default_rng(seed)
    scale = 10.0**log_scale
    A = rng.normal(size=(_D, _B, _B)) * scale
    old = np.einsum("dij,dkj->dik", A, A) + 1e-3 * scale**2 * np.eye(_B)
    if diag:  # diag mode starts from, and keeps, a diagonal covariance
        old = old * np.eye(_B)
    eps = rng.normal(size=(_K, _D, _B)) * scale
    P = rng.dirichlet(np.ones(_K), _D).T  # [K, D]
    if sparse:  # rank-1 estimate, and DOF 1 without exploration (degenerate)
        eps = eps * (np.arange(_B) == 0) * (np.arange(_D) != 1)[:, None]
        P = np.eye(_K)[rng.integers(0, _K, _D)].T
    new = np.asarray(_adapt(old, P, eps, lr, lower_relative, diag))
    np.testing.assert_array_equal(new, np.swapaxes(new, -1, -2))
    lam = np.linalg.eigvalsh(new)
    assert np.all(lam > 0)
    updated = np.arange(_D) != 1 if sparse else np.ones(_D, bool)
    if sparse:  # a degenerate estimate keeps the old covariance
        np.testing.assert_array_equal(new[1], old[1])
    # the relative bound holds (up to the rounding of the eigendecomposition)
    top = lam.max(axis=-1, keepdims=True)
    bound_ok = lam >= lower_relative * top * (1 - 1e-6) - 1e-12 * top
    assert np.all(bound_ok[updated])
    if diag:
        off = new - np.einsum("dii->di", new)[..., None] * np.eye(_B)
        assert np.abs(off).max() <= 1e-12 * np.abs(new).max()


def test_eigenvalue_bounds_clip_to_absolute_limits():
    C = jnp.diag(jnp.array([1e-6, 1.0, 100.0]))[None]
    p = pi2_cma.covar_params(
        1.0, lower_relative=0.0, lower_absolute=0.01, upper_absolute=10.0
    )
    np.testing.assert_allclose(
        np.linalg.eigvalsh(np.asarray(pi2_cma.bound_covariance(C, p)))[0],
        [0.01, 1.0, 10.0],
        rtol=1e-12,
    )


def test_degenerate_estimate_keeps_the_old_covariance():
    old = jnp.eye(4)[None] * 0.3
    p = pi2_cma.covar_params(1.0)
    zero = jnp.zeros((1, 4, 4))
    np.testing.assert_array_equal(pi2_cma.adapt_covariance(old, zero, p, "full"), old)
    nan = jnp.full((1, 4, 4), jnp.nan)
    np.testing.assert_array_equal(pi2_cma.adapt_covariance(old, nan, p, "full"), old)


def _fake_batch(samples, cost, n_basis):
    k, n, d, b = samples.theta_t.shape
    zeros = jnp.zeros((k, n))
    return Batch(
        theta_t=samples.theta_t,
        eps=samples.eps,
        q=zeros,
        phi=jnp.zeros(k),
        basis=jnp.ones((k, n, d, b)),
        control=zeros,
        cost=cost,
        valid=jnp.isfinite(cost),
    )


def _stand_in_task(n_steps, n_dof, n_basis):
    """Only the shapes a learner reads (the cost is supplied by the test)."""
    return types.SimpleNamespace(
        spec=TaskSpec(n_steps, n_dof, n_basis, 0.01),
        activation=jnp.ones((n_steps, n_dof, n_basis)),
        control_weight=jnp.ones(n_dof),
    )


def test_pibb_update_matches_numpy():
    task = _stand_in_task(3, 2, 4)
    learner = pibb.make_pibb(pibb.PIBBConfig(n_rollouts=6, covar_update="full"), task)
    params = pi2_cma.covar_params(0.5, lower_relative=0.0)
    state = learner.init(jax.random.PRNGKey(0), jnp.ones((2, 4)), params)
    state, samples = jax.jit(learner.ask)(state, params)
    cost = jnp.sum(samples.theta_t[:, 0] ** 2, axis=(1, 2)).at[2].set(jnp.inf)
    new, _ = jax.jit(learner.tell)(state, params, _fake_batch(samples, cost, 4))
    eps = np.asarray(samples.eps[:, 0])
    np.testing.assert_array_equal(eps, np.asarray(samples.eps[:, -1]))  # constant
    J = np.asarray(cost)
    ok = np.isfinite(J)
    P = np.where(ok, np.exp(-10 * (J - J[ok].min()) / np.ptp(J[ok])), 0.0)
    P /= P.sum()
    np.testing.assert_allclose(new.theta, 1.0 + np.einsum("k,kdb->db", P, eps))
    np.testing.assert_allclose(
        new.covariance, np.einsum("k,kdi,kdj->dij", P, eps, eps), rtol=1e-10
    )


def test_evosax_wrapper_gives_evosax_numbers_on_a_sphere():
    d, b, K, gens = 2, 3, 8, 15
    task = _stand_in_task(2, d, b)
    config = cmaes.CMAESConfig(n_rollouts=K)
    learner = cmaes.make_cmaes(config, task)
    params = cmaes.cmaes_params(config, task, noise=0.7)
    theta0 = jnp.arange(d * b, dtype=float).reshape(d, b) / 3.0
    key = jax.random.PRNGKey(42)
    sphere = lambda x: jnp.sum(x**2, axis=-1)

    state = learner.init(key, theta0, params)
    ask, tell = learner.ask, learner.tell  # evosax's ask / tell are jitted
    ours = []
    for _ in range(gens):
        state, samples = ask(state, params)
        cost = sphere(samples.theta_t[:, 0].reshape(K, -1))
        state, _ = tell(state, params, _fake_batch(samples, cost, b))
        ours.append(np.asarray(state.theta).reshape(-1))

    # evosax's own ask-eval-tell loop with the same keys and settings
    es = CMA_ES(population_size=K, solution=jnp.zeros(d * b))
    es_params = es.default_params.replace(std_init=0.7, std_min=1e-8)
    key, key_init = jax.random.split(key)
    es_state = es.init(key_init, theta0.reshape(-1), es_params)
    theirs = []
    for _ in range(gens):
        key, key_ask, key_tell = jax.random.split(key, 3)
        pop, es_state = es.ask(key_ask, es_state, es_params)
        es_state, _ = es.tell(key_tell, pop, sphere(pop), es_state, es_params)
        theirs.append(np.asarray(es_state.mean))
    np.testing.assert_allclose(np.array(ours), np.array(theirs), rtol=1e-12, atol=0)
    assert sphere(jnp.asarray(theirs[-1])) < 0.5 * sphere(theta0.reshape(-1))


@pytest.fixture(scope="module")
def reach():
    # the well-conditioned scaling these learners' settings (noise 0.01) are for
    return envs.make_task("reach_1dof", preset="pijax2026")


@pytest.mark.slow
@pytest.mark.parametrize(
    "name, make",
    [
        ("pi2_cma", lambda t: pi2_cma.make_pi2_cma(pi2_cma.PI2CMAConfig(), t)),
        ("pibb", lambda t: pibb.make_pibb(pibb.PIBBConfig(), t)),
    ],
)
def test_learners_lower_the_reach_cost(reach, name, make):
    # (CMA-ES: the sphere test above shows evosax's own optimisation)
    learner = make(reach)
    params = pi2_cma.covar_params(0.01)
    res = engine.run_batched(learner, reach, params, seed=0, runs=2, updates=30)
    curve = res.curve
    assert np.all(np.isfinite(curve))
    assert np.all(curve[:, -1] < 0.5 * curve[:, 0]), (name, curve[:, [0, -1]])
    # the covariance stays SPD along the way
    assert np.all(np.linalg.eigvalsh(np.asarray(res.final.state.covariance)) > 0)
