"""Policy-gradient baselines and PoWER against analytic answers.

The reference problem is a Gaussian (parameter-space) policy on a quadratic
cost: ``J(theta_t)`` is quadratic in the time-varying parameters, so for
zero-mean exploration ``grad_theta E[J(theta + eps)] = grad J(theta)`` exactly
(computed by ``jax.grad`` of the noiseless cost), and the Fisher matrix of the
exploration is ``diag(1 / sigma^2)`` for ``constant`` noise.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from pijax.runner.registry import get_algorithm

from pijax import envs
from pijax.enac import enac_direction, make_enac
from pijax.exploration import most_active_mask, sample_eps
from pijax.fd import fd_gradient
from pijax.gpomdp import gpomdp_gradient
from pijax.learner import Batch, Samples, make_batch, make_run
from pijax.policy_gradient import (
    EstimatorContext,
    PGConfig,
    broadcast_sigma,
    costs_to_go,
    noise_onset,
    pg_params,
    projected_scores,
)
from pijax.power import PoWERConfig, make_power, power_params, power_weights
from pijax.reinforce import reinforce_gradient
from pijax.task import RolloutResult, TaskSpec, noiseless_cost

N, D, B = 4, 2, 3


class QuadraticTask:
    """Tiny episodic task, quadratic in ``theta_t: [N, D, B]``."""

    name = "quadratic"
    plot_kind = "dmp"

    def __init__(self):
        k1, k2, k3 = jax.random.split(jax.random.PRNGKey(42), 3)
        self.spec = TaskSpec(n_steps=N, n_dof=D, n_basis=B, dt=0.1)
        self.g = jax.random.uniform(k1, (N, D, B), minval=0.2, maxval=1.0)
        self.target = jax.random.normal(k2, (N, D))
        self.theta_star = jax.random.normal(k3, (D, B))
        self.control_weight = jnp.array([0.3, 0.1])
        self.activation = jax.nn.softmax(
            -((jnp.arange(N)[:, None] - jnp.linspace(0, N - 1, B)) ** 2), axis=-1
        )[:, None, :] * jnp.ones((1, D, 1))

    def initial_theta(self, key):
        return jnp.zeros((D, B))

    def rollout(self, theta_t):
        f = jnp.einsum("ndb,ndb->nd", self.g, theta_t)
        q = 0.5 * jnp.sum((f - self.target) ** 2, axis=-1)
        phi = jnp.sum((theta_t[-1] - self.theta_star) ** 2)
        return RolloutResult(q=q, phi=phi, basis=self.g)

    def describe(self, theta):
        return {}


TASK = QuadraticTask()
THETA = jnp.full((D, B), 0.3)
SIGMA = jnp.array([[0.05, 0.1, 0.2], [0.3, 0.15, 0.4]])


@functools.cache  # the same array for every test: compiled and computed once
def true_gradient():
    return jax.jit(jax.grad(lambda th: noiseless_cost(TASK, th)))(THETA)


def make_ctx(
    mode: str, per_block: bool = True, score: str = "parameter", to_go: str = "sum"
) -> EstimatorContext:
    """Context of the unbiased estimators by default (parameter-space score,
    summed cost-to-go); ``score="projected"``, ``to_go="average"`` are
    thesis eqs 5.9 / 5.10."""
    onset = noise_onset(mode, TASK.activation)
    return EstimatorContext(THETA, SIGMA, onset, per_block, score, to_go)


@functools.partial(jax.jit, static_argnames=("mode", "K", "M", "seed"))
def draw_batches(mode: str, K: int, M: int, seed: int = 0) -> Batch:
    """``M`` independent batches of ``K`` rollouts (leading axis ``M``),
    compiled (op by op the batched roll-outs dominated the file's time)."""

    def one(key):
        eps = sample_eps(key, mode, SIGMA, TASK.activation, K)
        return make_batch(TASK, Samples(THETA + eps, eps))

    return jax.vmap(one)(jax.random.split(jax.random.PRNGKey(seed), M))


def rms_errors(estimator, mode, target, Ks, M=64, per_block=True):
    ctx = make_ctx(mode, per_block)
    out = []
    for i, K in enumerate(Ks):
        est = jax.jit(jax.vmap(lambda b: estimator(b, ctx)))(
            draw_batches(mode, K, M, i)
        )
        err = jnp.sqrt(jnp.mean(jnp.sum((est - target) ** 2, axis=(1, 2))))
        out.append(float(err / jnp.linalg.norm(target)))
    return np.asarray(out)


KS = (32, 128, 512, 2048)


def assert_root_k(errors):
    """Error shrinks like ``1 / sqrt(K)``: log-log slope near -1/2, small at the end."""
    slope = np.polyfit(np.log(KS), np.log(errors), 1)[0]
    assert -0.65 < slope < -0.35, (slope, errors)
    assert errors[-1] < 0.5 * errors[0], errors


@pytest.mark.parametrize("mode", ["constant", "per_step"])
@pytest.mark.parametrize(
    "estimator",
    [reinforce_gradient, gpomdp_gradient, fd_gradient],
    ids=lambda f: f.__name__,
)
def test_gradient_estimates_converge_to_the_analytic_gradient(estimator, mode):
    errors = rms_errors(estimator, mode, true_gradient(), KS)
    assert_root_k(errors)


def test_active_basis_estimates_the_gradient_through_the_active_basis_only():
    """With noise only on the most active basis, the score sees the masked path."""
    active = most_active_mask(TASK.activation)  # where each draw acts

    def cost_of_draw(z):
        theta_t = THETA + active * z
        res = TASK.rollout(theta_t)
        ctrl = 0.5 * jnp.einsum("d,ndb->n", TASK.control_weight, theta_t**2)
        return res.phi + jnp.sum(res.q) + jnp.sum(ctrl)

    masked = jax.grad(cost_of_draw)(jnp.zeros((D, B)))
    errors = rms_errors(reinforce_gradient, "active_basis", masked, KS)
    assert_root_k(errors)


@pytest.mark.parametrize("per_block", [True, False])
def test_enac_direction_is_the_fisher_preconditioned_gradient(per_block):
    g = true_gradient()
    natural = SIGMA**2 * g  # F^-1 grad J with F = diag(1 / sigma^2)
    cos = lambda a, b: float(jnp.sum(a * b) / jnp.linalg.norm(a) / jnp.linalg.norm(b))
    assert cos(natural, g) < 0.9  # the preconditioning changes the direction
    errors = rms_errors(enac_direction, "constant", natural, KS, per_block=per_block)
    assert_root_k(errors)
    ctx = make_ctx("constant", per_block)
    w = enac_direction(
        jax.tree.map(lambda a: a[0], draw_batches("constant", 4096, 1)), ctx
    )
    assert cos(w, natural) > 0.99
    assert cos(w, g) < 0.95


@pytest.mark.parametrize("per_block", [True, False])
@pytest.mark.parametrize("mode", ["active_basis", "per_step"])
def test_enac_is_fd_with_rescaled_columns(mode, per_block):
    """The summed score is linear in the perturbation: w = sigma^2 / n * g_FD."""
    batch = jax.tree.map(lambda a: a[0], draw_batches(mode, 40, 1, seed=3))
    ctx = make_ctx(mode, per_block)
    n = N if mode == "per_step" else 1
    np.testing.assert_allclose(
        enac_direction(batch, ctx), SIGMA**2 / n * fd_gradient(batch, ctx), rtol=1e-6
    )


@pytest.mark.parametrize("per_block", [True, False])
def test_enac_with_the_projected_score_is_not_fd(per_block):
    """Eq. 5.9's score makes eNAC's regression differ from FD's on one batch."""
    batch = jax.tree.map(lambda a: a[0], draw_batches("active_basis", 40, 1, seed=3))
    ctx = make_ctx("active_basis", per_block, score="projected")
    w, g_fd = enac_direction(batch, ctx), fd_gradient(batch, ctx)
    cos = float(jnp.sum(w * g_fd) / jnp.linalg.norm(w) / jnp.linalg.norm(g_fd))
    assert cos < 0.95, cos  # not a rescaling of FD (that would give cos = 1)


def test_projected_score_is_the_score_of_the_action():
    """Eq. 5.9: for ``a_t = g_t^T (theta + eps_t)``, ``eps_t ~ N(0, s^2 I)``,
    ``d/dtheta log N(a_t; g^T theta, s^2 g^T g) = g g^T eps / (s^2 g^T g)``."""
    sigma = jnp.full((D, B), 0.2)
    eps = 0.2 * jax.random.normal(jax.random.PRNGKey(5), (1, N, D, B))
    basis = TASK.g[None]
    a = jnp.einsum("kndb,kndb->knd", basis, THETA + eps)

    def log_lik(theta):
        mean = jnp.einsum("kndb,db->knd", basis, theta)
        var = 0.2**2 * jnp.sum(basis**2, axis=-1)
        return -0.5 * (a - mean) ** 2 / var  # [K, N, D]

    # the gradient of step t's log-likelihood, for every (t, d)
    per_step = jax.jacobian(lambda th: log_lik(th))(THETA)  # [K, N, D, D, B]
    expected = jnp.einsum("kndeb,de->kndb", per_step, jnp.eye(D))
    np.testing.assert_allclose(
        projected_scores(basis, eps, sigma), expected, rtol=1e-10, atol=1e-12
    )


def test_gpomdp_average_cost_to_go_is_eq_5_10():
    batch = jax.tree.map(lambda a: a[0], draw_batches("per_step", 3, 1, seed=1))
    r = np.asarray(batch.q + batch.control)
    phi = np.asarray(batch.phi)
    expected = np.stack(
        [(phi + r[:, i:].sum(axis=1)) / (N - i) for i in range(N)], axis=1
    )
    np.testing.assert_allclose(costs_to_go(batch, average=True), expected, rtol=1e-12)
    np.testing.assert_allclose(
        costs_to_go(batch), expected * (N - np.arange(N)), rtol=1e-12
    )


def _with_invalid(batch: Batch, bad: np.ndarray) -> Batch:
    """Mark rollouts ``bad`` invalid the way :func:`make_batch` does."""
    valid = batch.valid & ~jnp.asarray(bad)

    def clean(a):
        return jnp.where(valid.reshape(valid.shape + (1,) * (a.ndim - 1)), a, 0.0)

    return batch._replace(
        q=clean(batch.q),
        phi=clean(batch.phi),
        basis=clean(batch.basis),
        control=clean(batch.control),
        cost=jnp.where(valid, batch.cost, jnp.inf),
        valid=valid,
    )


@pytest.mark.parametrize(
    "estimator",
    [reinforce_gradient, gpomdp_gradient, fd_gradient, enac_direction],
    ids=lambda f: f.__name__,
)
def test_invalid_rollouts_get_zero_weight(estimator):
    batch = jax.tree.map(lambda a: a[0], draw_batches("constant", 24, 1, seed=7))
    bad = np.zeros(24, bool)
    bad[[3, 10, 17]] = True
    # poison the invalid rollouts' noise too: it must not leak into the estimate
    poisoned = _with_invalid(batch, bad)
    poisoned = poisoned._replace(eps=poisoned.eps.at[bad].set(1e6))
    keep = np.flatnonzero(~bad)
    subset = jax.tree.map(lambda a: a[keep], batch)
    ctx = make_ctx("constant")
    got = estimator(poisoned, ctx)
    assert bool(jnp.all(jnp.isfinite(got)))
    np.testing.assert_allclose(got, estimator(subset, ctx), rtol=1e-8, atol=1e-10)


def test_power_weights_and_pool():
    w = power_weights(jnp.array([3.0, 1.0, jnp.inf, 2.0]), jnp.asarray(1.0))
    expected = np.exp(-np.array([2.0, 0.0, 1.0]))
    np.testing.assert_allclose(w[jnp.array([0, 1, 3])], expected / expected.sum())
    assert float(w[2]) == 0.0
    # with a tiny temperature PoWER jumps to the best explored parameters seen
    learner = make_power(
        PoWERConfig(n_rollouts=6, n_best=3, noise_mode="constant"), TASK
    )
    params = power_params(0.2, 1e-9)
    state = learner.init(jax.random.PRNGKey(0), THETA, params)
    state, samples = learner.ask(state, params)
    batch = make_batch(TASK, samples)
    new, info = learner.tell(state, params, batch)
    best = int(jnp.argmin(batch.cost))
    np.testing.assert_allclose(new.theta, samples.theta_t[best, 0], atol=1e-12)
    np.testing.assert_allclose(jnp.sort(batch.cost)[:3], new.pool_cost)
    assert float(info.best_cost) == float(jnp.min(batch.cost))


def test_enac_refuses_too_few_rollouts_before_any_work():
    task = envs.make_task("reach_1dof")
    with pytest.raises(ValueError, match="at least 11 rollouts"):
        make_enac(PGConfig(n_rollouts=10), task)
    with pytest.raises(ValueError, match="at least 21 rollouts"):
        make_enac(
            PGConfig(n_rollouts=15, per_block=False),
            envs.make_task("viapoint_ndof", dof=2),
        )
    cfg = {"name": "enac", "rollouts": 2, "noise": 0.1, "lr": 1e-4}
    with pytest.raises(ValueError, match="eNAC needs"):
        get_algorithm("enac").build(cfg, task)


@pytest.mark.parametrize(
    "bad",
    [{"lr": -1.0}, {"noise": 0.0}, {"optimizer": "lbfgs"}, {"noise_mode": "x"}],
)
def test_registry_validates_gradient_settings(bad):
    cfg = {"name": "reinforce", "rollouts": 15, "noise": 0.1, "lr": 1e-6, **bad}
    entry = get_algorithm("reinforce")
    with pytest.raises(ValueError):
        entry.validate(cfg)


LOWER = {  # 40 updates on reach_1dof, preset pijax2026 (tuned values: configs)
    "fd": {"noise": 0.1, "lr": 1e-6},
    "reinforce": {"noise": 0.1, "lr": 1e-6},
    "gpomdp": {"noise": 0.1, "lr": 1e-5},
    "enac": {"noise": 0.1, "lr": 1e-3},
    "power": {"noise": 0.1, "lam": 1e4},
}


@pytest.mark.parametrize("name", sorted(LOWER))
def test_each_learner_lowers_the_reach_cost(name):
    task = envs.make_task("reach_1dof", preset="pijax2026")
    cfg = {"name": name, "rollouts": 15, **LOWER[name]}
    learner, params = get_algorithm(name).build(cfg, task)
    keys = jax.random.split(jax.random.PRNGKey(1), 2)
    theta0 = jax.vmap(task.initial_theta)(keys)
    state = jax.vmap(learner.init, in_axes=(0, 0, None))(keys, theta0, params)
    run = jax.jit(jax.vmap(make_run(learner, task, 40), in_axes=(0, None)))
    _, info = run(state, params)
    initial = jax.vmap(lambda th: noiseless_cost(task, th))(theta0)
    final = info.eval_cost[:, -1]
    assert bool(jnp.all(final < 0.3 * initial)), (initial, final)
    assert int(jnp.sum(info.nan_rollouts)) == 0


def test_sigma_broadcast_matches_sample_eps():
    np.testing.assert_allclose(
        broadcast_sigma(jnp.array([1.0, 2.0]), (D, B))[:, 0], [1, 2]
    )
    params = pg_params([0.1, 0.2], 1e-3)
    assert params.noise.shape == (2,)


@pytest.mark.parametrize(
    "make, score, mode",
    [
        (make, score, "active_basis")
        for make in ("reinforce", "gpomdp", "enac", "fd")
        for score in ("projected", "parameter")
    ]
    + [("gpomdp", "parameter", "constant"), ("reinforce", "projected", "constant")],
)
def test_fast_path_gives_the_reference_estimate(make, score, mode):
    # the same draws (the held sampler equals the expanded one bit for bit) give
    # the same estimate on the [K, N, D, B] path and the held-noise fast path
    from pijax.envs import kinematic

    from pijax import enac, fd, gpomdp, reinforce

    makers = {
        "reinforce": reinforce.make_reinforce,
        "gpomdp": gpomdp.make_gpomdp,
        "enac": enac.make_enac,
        "fd": fd.make_fd,
    }
    task = kinematic.viapoint_ndof(kinematic.PIJAX2026, dof=2)
    params = pg_params(0.1, 1e-7)
    theta0 = task.initial_theta(jax.random.PRNGKey(0))
    grads = []
    for structured in (True, False):
        config = PGConfig(
            n_rollouts=12, noise_mode=mode, score=score, structured=structured
        )
        learner = makers[make](config, task)
        state = learner.init(jax.random.PRNGKey(1), theta0, params)
        state, samples = learner.ask(state, params)
        assert (samples.held is not None) == structured
        _, info = learner.tell(state, params, make_batch(task, samples))
        grads.append(np.asarray(info.grad))
    assert np.abs(grads[1]).max() > 0
    np.testing.assert_allclose(
        grads[0], grads[1], rtol=1e-9, atol=1e-12 * np.abs(grads[1]).max()
    )
