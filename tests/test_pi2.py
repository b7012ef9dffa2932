"""PI2: weights (eqs 6.22, 6.27), the update against a NumPy reference, learning,
NaN handling, elite reuse, no recompilation, determinism."""

import functools
import pathlib
import sys

import chex
import jax
import jax.extend
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from pijax.envs import kinematic

from pijax import dmp, pi2
from pijax import learner as learner_lib
from pijax import task as task_lib
from pijax.exploration import (
    make_held_sampler,
    most_active_mask,
    noise_pattern,
    sample_eps,
)
from pijax.task import (
    RolloutResult,
    control_cost,
    held_control_cost,
    noiseless_cost,
    trajectory_cost,
)

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "benchmarks"))
import numpy_pi2  # noqa: E402

costs = arrays(np.float64, st.integers(2, 12), elements=st.floats(-1e6, 1e6))


@settings(max_examples=60, deadline=None)
@given(S=costs, shift=st.floats(-1e6, 1e6), scale=st.floats(1e-3, 1e3))
def test_weights_are_a_distribution_invariant_to_shift_and_scale(S, shift, scale):
    P = np.asarray(pi2.pi2_weights(jnp.asarray(S), 10.0))
    assert np.all(P >= 0)
    np.testing.assert_allclose(P.sum(), 1.0, rtol=1e-12)
    # invariance holds where the affine map keeps the costs distinguishable in
    # float64 (a spread far above the rounding of the shifted values)
    spread = np.ptp(S)
    assume(
        spread == 0 or spread * scale > 1e-6 * (np.abs(S * scale).max() + abs(shift))
    )
    P2 = np.asarray(pi2.pi2_weights(jnp.asarray(S * scale + shift), 10.0))
    np.testing.assert_allclose(P2, P, atol=1e-6)
    # the cheapest rollout gets the largest weight
    assert P[np.argmin(S)] == P.max()


def test_equal_costs_give_uniform_weights():
    P = pi2.pi2_weights(jnp.full((7, 3), 42.0), 10.0)
    np.testing.assert_allclose(P, 1.0 / 7.0)


def test_nonfinite_costs_get_zero_weight():
    S = jnp.array([1.0, jnp.nan, 3.0, jnp.inf, 2.0])
    P = np.asarray(pi2.pi2_weights(S, 10.0))
    assert P[1] == 0 and P[3] == 0
    np.testing.assert_allclose(P.sum(), 1.0)
    # the finite ones follow eq. 6.27 among themselves
    np.testing.assert_allclose(
        P[[0, 2, 4]], np.asarray(pi2.pi2_weights(S[jnp.array([0, 2, 4])], 10.0))
    )
    assert np.all(np.asarray(pi2.pi2_weights(jnp.full(4, jnp.nan), 10.0)) == 0)


def test_projection_M_is_idempotent_and_keeps_the_active_component():
    g = jax.random.normal(jax.random.PRNGKey(0), (5, 10))
    eps = jax.random.normal(jax.random.PRNGKey(1), (5, 10))
    m = pi2.projected_noise(g, eps)
    np.testing.assert_allclose(pi2.projected_noise(g, m), m, rtol=1e-10, atol=1e-12)
    # M eps is parallel to g, with g^T M eps = g^T eps
    np.testing.assert_allclose(jnp.sum(g * m, -1), jnp.sum(g * eps, -1), rtol=1e-10)


def test_time_average_of_a_constant_update_is_that_constant():
    act = jax.random.uniform(jax.random.PRNGKey(2), (20, 3, 4)) + 0.1
    d = jax.random.normal(jax.random.PRNGKey(3), (3, 4))
    np.testing.assert_allclose(
        pi2.time_average(jnp.broadcast_to(d, (20, 3, 4)), act), d
    )


@pytest.mark.parametrize("n", [7, task_lib._TRIANGULAR_MAX_STEPS + 3])
def test_cost_to_go_is_the_reverse_cumulative_sum(n):
    # both strategies (triangular product, cumulative sum) against a loop
    x = np.random.default_rng(0).normal(size=(3, n, 2))
    expected = np.stack([x[:, i:].sum(axis=1) for i in range(n)], axis=1)
    np.testing.assert_allclose(
        task_lib.cost_to_go(jnp.asarray(x)), expected, atol=1e-11
    )


def test_active_basis_noise_is_held_while_a_basis_is_most_active():
    task = kinematic.reach_1dof()
    eps = sample_eps(jax.random.PRNGKey(4), "active_basis", 1.0, task.activation, 6)
    mask = most_active_mask(task.activation)  # [N, D, B]
    # exactly one active basis per step, and the value is constant over its window
    assert np.all(np.asarray((eps != 0).sum(-1)) == 1)
    for b in range(task.spec.n_basis):
        window = np.asarray(mask[:, 0, b]) > 0
        if window.any():
            vals = np.asarray(eps[:, window, 0, b])
            np.testing.assert_allclose(vals, vals[:, :1].repeat(vals.shape[1], 1))


def _jax_update_with_eps(task, theta, eps):
    """One PI2 update with given exploration (bypasses sampling)."""
    samples = learner_lib.Samples(theta + eps, eps)
    batch = learner_lib.make_batch(task, samples)
    return pi2.pi2_delta(batch, theta, task.control_weight, task.activation, 10.0)


def test_update_matches_plain_numpy_reference():
    task = kinematic.viapoint_ndof(kinematic.PIJAX2026, dof=4)  # numpy_pi2 scaling
    theta = task.initial_theta(jax.random.PRNGKey(5))
    eps = sample_eps(jax.random.PRNGKey(6), "active_basis", 0.3, task.activation, 8)
    ours = np.asarray(theta + _jax_update_with_eps(task, theta, eps))
    ref = numpy_pi2.viapoint_ndof_update(task, theta, eps)
    np.testing.assert_allclose(ours, ref, rtol=1e-9, atol=1e-12)
    assert np.abs(ref - np.asarray(theta)).max() > 1e-3  # a real update, not zero


def test_large_h_picks_the_best_rollout_per_time_step():
    task = kinematic.reach_1dof()
    theta = task.initial_theta(jax.random.PRNGKey(7))
    eps = sample_eps(jax.random.PRNGKey(8), "per_step", 0.5, task.activation, 5)
    batch = learner_lib.make_batch(task, learner_lib.Samples(theta + eps, eps))
    S = pi2.path_costs(batch, theta, task.control_weight)  # [K, N, 1]
    P = pi2.pi2_weights(S, 1e9, batch.valid)
    best = np.asarray(jnp.argmin(S, axis=0))
    np.testing.assert_allclose(np.asarray(P).argmax(0), best)
    np.testing.assert_allclose(np.asarray(P).max(0), 1.0)


REACH = kinematic.reach_1dof(kinematic.PIJAX2026)


@functools.cache
def _compiled(task, config, n_updates):
    L = pi2.make_pi2(config, task)
    return L, jax.jit(learner_lib.make_run(L, task, n_updates))


DEFAULT = pi2.PI2Config()


def _run(task, n_updates, config=DEFAULT, noise=0.1, seed=0):
    L, run = _compiled(task, config, n_updates)
    params = pi2.pi2_params(noise)
    key = jax.random.PRNGKey(seed)
    theta0 = task.initial_theta(key)
    state = L.init(key, theta0, params)
    state, info = run(state, params)
    return theta0, state, info


def test_pi2_lowers_the_cost_of_reach_1dof():
    task = REACH
    theta0, state, info = _run(task, 40)
    c0 = float(noiseless_cost(task, theta0))
    assert float(info.eval_cost[-1]) < 0.1 * c0
    assert int(info.nan_rollouts.sum()) == 0


class _NaNTask:
    """reach_1dof whose physics 'diverges' (NaN cost) when theta_0 is large."""

    def __init__(self, threshold):
        self.base = kinematic.reach_1dof()
        self.threshold = threshold
        for k in ("name", "spec", "control_weight", "activation", "plot_kind"):
            setattr(self, k, getattr(self.base, k))

    def initial_theta(self, key):
        return self.base.initial_theta(key)

    def rollout(self, theta_t):
        r = self.base.rollout(theta_t)
        bad = jnp.max(theta_t[:, 0, 0]) > self.threshold
        return RolloutResult(jnp.where(bad, jnp.nan, r.q), r.phi, r.basis)


def test_nan_rollouts_are_counted_and_never_reach_theta():
    task = _NaNTask(threshold=0.0)  # about half the rollouts diverge
    theta0, state, info = _run(task, 5, noise=0.3)
    n_nan = int(info.nan_rollouts.sum())
    assert 0 < n_nan < 5 * 15
    assert bool(jnp.all(jnp.isfinite(state.theta)))
    assert bool(jnp.all(jnp.isfinite(info.mean_cost)))


def test_all_rollouts_invalid_gives_zero_update():
    task = _NaNTask(threshold=-1e9)
    theta0, state, info = _run(task, 3)
    np.testing.assert_array_equal(state.theta, theta0)
    assert int(info.nan_rollouts.sum()) == 3 * 15


@pytest.mark.parametrize("structured", [True, False], ids=["fast", "reference"])
def test_elite_reuse_keeps_the_best_rollouts(structured):
    task = kinematic.reach_1dof()
    config = pi2.PI2Config(n_rollouts=6, n_reuse=3, structured=structured)
    L = pi2.make_pi2(config, task)
    params = pi2.pi2_params(0.2)
    state = L.init(
        jax.random.PRNGKey(9), task.initial_theta(jax.random.PRNGKey(9)), params
    )
    # compiled: op by op the roll-outs of the two batches dominated the time
    make_batch = jax.jit(functools.partial(learner_lib.make_batch, task))
    state, samples = jax.jit(L.ask)(state, params)
    batch = make_batch(samples)
    assert batch.cost.shape[0] == 9  # 6 new + 3 reused
    new_state, _ = jax.jit(L.tell)(state, params, batch)
    kept = np.sort(np.asarray(batch.cost))[:3]
    elite = new_state.elite
    if isinstance(elite, learner_lib.HeldNoise):  # the fast path keeps held draws
        recomputed = make_batch(
            learner_lib.Samples(None, None, elite, samples.pattern)
        ).cost
    else:
        recomputed = make_batch(
            learner_lib.Samples(elite, elite - new_state.theta)
        ).cost
    np.testing.assert_allclose(np.sort(np.asarray(recomputed)), kept, rtol=1e-12)
    if structured:  # and learning with reuse works (the default path)
        _, _, info = _run(task, 30, config, noise=0.1)
        assert float(info.eval_cost[-1]) < float(info.eval_cost[0])


def _sigmas(config, params, n_updates):
    task = kinematic.reach_1dof()
    L = pi2.make_pi2(config, task)
    state = L.init(
        jax.random.PRNGKey(0), task.initial_theta(jax.random.PRNGKey(0)), params
    )
    _, info = jax.jit(learner_lib.make_run(L, task, n_updates))(state, params)
    return np.asarray(info.extra.sigma)


def test_noise_annealing_follows_gamma_power_n():
    config = pi2.PI2Config(anneal="geometric")
    sig = _sigmas(config, pi2.pi2_params(0.5, decay=0.9), 4)
    np.testing.assert_allclose(sig, 0.5 * 0.9 ** np.arange(4), rtol=1e-6)


def test_default_noise_annealing_is_the_labs_linear_schedule():
    """runPI2Learning.m: std x max(0.1, (U - i) / U) at its update i = n + 1;
    here U = 8 and a floor of 0.3 (reached at n = 5), vmapped over two U."""
    assert pi2.PI2Config().anneal == "linear"
    assert (pi2.PI2Config().n_rollouts, pi2.PI2Config().n_reuse) == (10, 5)
    sig = _sigmas(pi2.PI2Config(), pi2.pi2_params(0.5, floor=0.3, updates=8), 8)
    n = np.arange(8)
    want = 0.5 * np.maximum(0.3, (8 - n - 1) / 8)
    np.testing.assert_allclose(sig, want, rtol=1e-6)
    assert want[5] == 0.5 * 0.3 and want[4] > want[5]  # the floor is reached
    none = _sigmas(pi2.PI2Config(anneal="none"), pi2.pi2_params(0.5, decay=0.5), 3)
    np.testing.assert_allclose(none, 0.5)
    # U is a params leaf: a grid over run lengths vmaps, one compilation
    task = kinematic.reach_1dof()
    L = pi2.make_pi2(pi2.PI2Config(), task)
    grid = jax.tree.map(
        lambda *x: jnp.stack(x), pi2.pi2_params(0.5, updates=4), pi2.pi2_params(0.5)
    )
    theta0 = task.initial_theta(jax.random.PRNGKey(0))
    init = jax.vmap(lambda p: L.init(jax.random.PRNGKey(0), theta0, p))
    run = jax.vmap(learner_lib.make_run(L, task, 2))
    _, info = jax.jit(run)(init(grid), grid)
    np.testing.assert_allclose(
        info.extra.sigma,
        [[0.5 * 3 / 4, 0.5 * 2 / 4], [0.5 * 0.999, 0.5 * 0.998]],
        rtol=1e-6,
    )


def test_the_config_files_restate_no_pi2_default():
    """configs/algo/_pi2.yaml and _pi2_literal.yaml are the library's defaults
    (pijax.runner.schema, the untuned noise included since issue 31; the
    literal reading's three deviations are pijax.LEARNERS["pi2_literal"]'s,
    issue 32); pi2.yaml and pi2_literal.yaml add nothing."""
    from omegaconf import OmegaConf
    from pijax.runner import schema
    from pijax.runner.run import CONFIGS

    node = schema.node("pi2")
    assert node["rollouts"] == 10 and node["reuse"] == 5 and node["anneal"] == "linear"
    literal = schema.node("pi2_literal")
    assert {k for k in node if node[k] != literal[k]} == {"rollouts", "reuse", "anneal"}
    assert (literal["rollouts"], literal["reuse"], literal["anneal"]) == (15, 0, "none")
    for name in ("pi2", "pi2_literal"):
        cfg = OmegaConf.to_container(OmegaConf.load(CONFIGS / "algo" / f"{name}.yaml"))
        assert cfg.pop("defaults") == [f"_{name}", "_self_"] and cfg.pop("name") == name
        assert cfg == {}, name


def test_no_recompilation_across_updates_and_new_params():
    task = kinematic.reach_1dof()
    L = pi2.make_pi2(pi2.PI2Config(n_rollouts=4), task)

    @jax.jit
    @chex.assert_max_traces(n=1)
    def step(state, params):
        return learner_lib.update(L, task, state, params)

    params = pi2.pi2_params(0.1)
    state = L.init(
        jax.random.PRNGKey(0), task.initial_theta(jax.random.PRNGKey(0)), params
    )
    for noise in (0.1, 0.2, 0.05):
        for _ in range(3):
            state, _ = step(state, pi2.pi2_params(noise))
    chex.clear_trace_counter()


def test_same_seed_same_numbers_and_other_seed_differs():
    task = REACH
    _, s1, i1 = _run(task, 5, seed=3)
    _, s2, i2 = _run(task, 5, seed=3)
    _, s3, _ = _run(task, 5, seed=4)
    np.testing.assert_array_equal(s1.theta, s2.theta)
    np.testing.assert_array_equal(i1.eval_cost, i2.eval_cost)
    assert not np.allclose(s1.theta, s3.theta)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"n_rollouts": 1}, "at least 2"),
        ({"noise_mode": "x"}, "active_basis"),
        ({"n_reuse": -1}, ">= 0"),
        ({"anneal": "cosine"}, "linear, geometric, none"),
    ],
)
def test_impossible_settings_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        pi2.PI2Config(**kwargs)


def test_negative_noise_is_refused():
    with pytest.raises(ValueError, match="noise"):
        pi2.pi2_params(-0.1)
    with pytest.raises(ValueError, match="floor"):
        pi2.pi2_params(0.1, floor=1.5)
    with pytest.raises(ValueError, match="updates"):
        pi2.pi2_params(0.1, updates=0)


# --- the structured-noise fast path (held noise, forcing-driven rollouts) -----


def _fast_and_reference(task, mode, E, noise=0.3, updates=1, seed=0):
    """Both paths from the same state and keys: (fast, reference) outputs."""
    out = []
    for structured in (True, False):
        config = pi2.PI2Config(
            n_rollouts=7, n_reuse=E, noise_mode=mode, structured=structured
        )
        L = pi2.make_pi2(config, task)
        params = pi2.pi2_params(noise)
        key = jax.random.PRNGKey(seed)
        state = L.init(key, task.initial_theta(key), params)
        out.append(jax.jit(learner_lib.make_run(L, task, updates))(state, params))
    return out


@pytest.mark.parametrize("mode,E", [("active_basis", 3), ("constant", 0)])
def test_fast_path_gives_the_reference_update(mode, E):
    task = kinematic.viapoint_ndof(dof=3)
    (fast, fi), (ref, ri) = _fast_and_reference(task, mode, E, updates=3)
    assert isinstance(fast.elite, learner_lib.HeldNoise)  # the fast path ran
    assert not isinstance(ref.elite, learner_lib.HeldNoise)
    assert float(jnp.abs(ri.extra.dtheta).max()) > 1e-2  # real updates
    np.testing.assert_allclose(fi.extra.dtheta, ri.extra.dtheta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fast.theta, ref.theta, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fi.eval_cost, ri.eval_cost, rtol=1e-12)
    np.testing.assert_allclose(fi.mean_cost, ri.mean_cost, rtol=1e-12)


def test_fast_path_update_matches_plain_numpy_reference():
    task = kinematic.viapoint_ndof(kinematic.PIJAX2026, dof=4)  # numpy_pi2 scaling
    theta = task.initial_theta(jax.random.PRNGKey(5))
    pattern = jnp.asarray(noise_pattern("active_basis", task.activation))
    z = make_held_sampler("active_basis", task.activation)(
        jax.random.PRNGKey(6), 0.3, 8
    )

    @jax.jit
    def step(theta, z):
        held = learner_lib.HeldNoise(jnp.broadcast_to(theta, z.shape), z)
        batch = learner_lib.make_batch(
            task, learner_lib.Samples(None, None, held, pattern)
        )
        assert batch.theta_t is None and batch.basis is None  # no [K, N, D, B]
        R, act, g = task.control_weight, task.activation, task.constant_basis
        return pi2.pi2_delta_held(batch, theta, R, act, 10.0, g)

    dtheta = step(theta, z)
    eps = np.asarray(z)[:, None] * np.asarray(pattern)[None]
    ref = numpy_pi2.viapoint_ndof_update(task, theta, eps)
    np.testing.assert_allclose(theta + dtheta, ref, rtol=1e-9, atol=1e-12)
    # and the same held draws, expanded, are those of the reference sampler
    eps_ref = sample_eps(jax.random.PRNGKey(6), "active_basis", 0.3, task.activation, 8)
    np.testing.assert_array_equal(eps, eps_ref)


def test_forcing_driven_rollout_and_control_cost_equal_the_reference():
    task = kinematic.viapoint_ndof(dof=3)
    key = jax.random.PRNGKey(11)
    theta_t = task.initial_theta(key) + 0.3 * jax.random.normal(
        key, (task.spec.n_steps,) + task.spec.theta_shape
    )
    ref = dmp.rollout(task.dmp, task.y0, task.goal, theta_t)
    forcing = jnp.einsum("ndb,ndb->nd", task.constant_basis, theta_t)
    got = dmp.rollout_forcing(task.dmp, task.y0, task.goal, forcing)
    for a, b in zip(got, ref, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=1e-13)
    c = jax.random.normal(key, (4,) + task.spec.theta_shape)
    z = jax.random.normal(jax.random.PRNGKey(12), c.shape)
    pattern = jnp.asarray(noise_pattern("active_basis", task.activation))
    expanded = learner_lib.HeldNoise(c, z).expand(pattern)
    np.testing.assert_allclose(
        held_control_cost(c, z, pattern, task.control_weight),
        jax.vmap(control_cost, in_axes=(0, None))(expanded, task.control_weight),
        rtol=1e-12,
    )
    theta = task.initial_theta(key)
    theta_n = jnp.broadcast_to(theta, (task.spec.n_steps,) + theta.shape)
    slow = trajectory_cost(task.rollout(theta_n), theta_n, task.control_weight)
    np.testing.assert_allclose(noiseless_cost(task, theta), slow, rtol=1e-12)


def _max_intermediate_size(jaxpr) -> int:
    best = 0
    for eqn in jaxpr.eqns:
        for v in eqn.outvars:
            best = max(best, int(np.prod(getattr(v.aval, "shape", ()))))
        for sub in jax.extend.core.jaxprs_in_params(eqn.params):
            best = max(best, _max_intermediate_size(sub))
    return best


def test_fast_path_never_forms_a_K_N_D_B_tensor():
    task = kinematic.viapoint_ndof(dof=3)
    spec, K = task.spec, 7
    full = K * spec.n_steps * spec.n_dof * spec.n_basis
    sizes = {}
    for structured in (True, False):
        L = pi2.make_pi2(pi2.PI2Config(n_rollouts=K, structured=structured), task)
        params = pi2.pi2_params(0.1)
        state = L.init(jax.random.PRNGKey(0), task.theta_min_jerk, params)
        jaxpr = jax.make_jaxpr(
            lambda s, L=L, p=params: learner_lib.update(L, task, s, p)
        )
        sizes[structured] = _max_intermediate_size(jaxpr(state).jaxpr)
    assert sizes[False] >= full  # the reference path does form it
    assert sizes[True] < full / 2


@pytest.mark.parametrize("structured", [True, False], ids=["fast", "reference"])
def test_reused_rollouts_are_re_expressed_against_the_new_theta(structured):
    # thesis 6.4.4: the kept roll-outs' costs are re-computed under the latest
    # parameters, i.e. eq. 6.23 with eps = (theta_old + eps_old) - theta_new;
    # checked against the plain NumPy update (eqs 6.22-6.27) on that eps
    task = kinematic.reach_1dof()  # the shapes of the elite test above: no compile
    K, E = 6, 3
    L = pi2.make_pi2(
        pi2.PI2Config(n_rollouts=K, n_reuse=E, structured=structured), task
    )
    params = pi2.pi2_params(0.2)
    key = jax.random.PRNGKey(11)
    state = L.init(key, task.initial_theta(key), params)
    state, samples = L.ask(state, params)
    first = learner_lib.make_batch(task, samples)
    state, _ = L.tell(state, params, first)
    prev = samples.held.expand(samples.pattern) if structured else samples.theta_t
    best = np.argsort(np.asarray(first.cost))[:E]
    state, samples = L.ask(state, params)  # update 2: K new + the E kept
    batch = learner_lib.make_batch(task, samples)
    theta_t = np.asarray(
        samples.held.expand(samples.pattern) if structured else samples.theta_t
    )
    np.testing.assert_allclose(theta_t[K:], np.asarray(prev)[best], rtol=0, atol=1e-14)
    np.testing.assert_allclose(batch.cost[K:], np.asarray(first.cost)[best], rtol=1e-12)
    theta = np.asarray(state.theta)
    assert np.abs(theta_t[K:, 0] - theta).max() > 1e-3  # they explore elsewhere
    _, info = L.tell(state, params, batch)
    basis = np.asarray(task.constant_basis if structured else batch.basis[0])
    ref = numpy_pi2.pi2_update(
        theta,
        theta_t - theta,
        np.asarray(batch.q),
        np.asarray(batch.phi),
        basis,
        np.asarray(task.activation)[:, 0],
        np.asarray(task.control_weight),
    )
    np.testing.assert_allclose(info.dtheta, ref, rtol=1e-9, atol=1e-12)
