"""One way to make any learner (issue 31): ``pijax.LEARNERS``, ``make_learner``,
``default_params`` (also under ``jit`` / ``vmap``) and ``tell_costs``.

The CLI builds its learners through the same two calls; here the CLI's
algorithm files are checked to state the library's defaults, and the update
from costs measured outside JAX against the update from the task's own
rollouts. A tiny 2-DOF via-point task keeps every test to seconds.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from omegaconf import OmegaConf
from pijax.runner import registry
from pijax.runner.run import CONFIGS, _group_file

import pijax
from pijax.learner import make_batch

N_BASIS = 5
VIA_STEP, VIA = 15, np.array([0.6, 0.3])


def _cost(traj):
    """Via-point at step 15 plus small accelerations (the thesis's shape, 6.4.2)."""
    q = 0.5 * jnp.sum(traj.f**2, axis=-1) * 1e-6
    q = q.at[VIA_STEP].add(1e3 * jnp.sum((traj.y[VIA_STEP] - VIA) ** 2))
    return q, jnp.zeros((), q.dtype)


@pytest.fixture(scope="module")
def task():
    cfg = pijax.DMPConfig(n_dof=2, n_basis=N_BASIS, duration=0.3, dt=0.01)
    return pijax.DMPTask(cfg, [0.0, 0.0], [1.0, 1.0], _cost, [1e-6, 1e-6])


def _leaves_equal(a, b) -> bool:
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    return len(la) == len(lb) and all(
        np.array_equal(np.asarray(x), np.asarray(y))
        for x, y in zip(la, lb, strict=True)
    )


# ----------------------------------------------------- the registry and the CLI


def test_every_cli_learner_is_a_library_learner_built_by_make_learner():
    assert set(registry.LEARNER_NAMES) == set(pijax.LEARNERS)
    for name in pijax.LEARNERS:
        entry = registry.ALGORITHMS[name]
        assert entry.kind == "policy_search"
        assert entry.build is registry._build_learner  # make_learner + default_params
        assert entry.doc == pijax.LEARNERS[name].doc


def _cli_defaults(name: str) -> dict:
    """The algorithm file with its base node, as the CLI composes it (no task,
    so no tuned file); run-length interpolations (``${updates}``) left out."""
    raw = OmegaConf.to_container(_group_file(CONFIGS / "algo" / f"{name}.yaml"))
    raw.pop("defaults", None)
    return {k: v for k, v in raw.items() if not (isinstance(v, str) and "${" in v)}


@pytest.mark.parametrize("name", sorted(pijax.LEARNERS))
def test_the_cli_files_state_the_library_defaults(name, task):
    """One source per default: the config and params the CLI builds from its
    algorithm file are the library's defaults (so library and CLI agree)."""
    cfg = _cli_defaults(name)
    assert cfg["name"] == name
    _, settings, overrides = registry.learner_settings(cfg)
    assert pijax.learner_config(name, **settings) == pijax.learner_config(name)
    cli = pijax.default_params(name, task, **overrides)
    assert _leaves_equal(cli, pijax.default_params(name, task))


def test_cli_overrides_reach_the_library_under_their_cli_names(task):
    cfg = {"name": "pi2_cma", "rollouts": 9, "covar_lr": 0.5, "upper_absolute": None}
    learner, params = registry.ALGORITHMS["pi2_cma"].build(cfg, task)
    assert learner.n_new_rollouts == 9
    assert float(params.lr) == 0.5 and np.isinf(params.upper_absolute)
    cfg = {"name": "pi2", "rollouts": 4, "reuse": 0, "noise": [0.2, 0.3]}
    learner, params = registry.ALGORITHMS["pi2"].build(cfg, task)
    assert learner.n_new_rollouts == 4
    np.testing.assert_array_equal(params.noise, [0.2, 0.3])


def test_unknown_names_and_settings_are_one_line_listing_the_valid_ones(task):
    cases = [
        (lambda: pijax.make_learner("pi3", task), "pi2_literal"),
        (lambda: pijax.make_learner("pi2", task, n_rollout=3), "n_rollouts"),
        (lambda: pijax.make_learner("fd", task, lr=1e-3), "noise_mode"),
        (lambda: pijax.default_params("pi2", task, lr=1e-3), "noise"),
        (lambda: pijax.default_params("cmaes", task, h=1.0), "std_min"),
        (lambda: pijax.make_learner("pi2", task, n_rollouts=2.5), "int"),
        (lambda: pijax.make_learner("pi2", task, n_rollouts=1), "at least 2"),
        (lambda: pijax.default_params("pibb", task, noise=-1.0), "> 0"),
    ]
    for call, needle in cases:
        with pytest.raises(ValueError) as err:
            call()
        text = str(err.value)
        assert "\n" not in text and needle in text, text


def test_every_learner_swaps_by_name(task):
    """Each learner, by its name alone, makes a run whose shapes are the task's
    (traced, not compiled: the tutorial docs/tutorials/swap_learners.py runs
    them all)."""
    key = jax.random.PRNGKey(0)
    theta0 = task.initial_theta(key)
    for name in pijax.LEARNERS:
        learner = pijax.make_learner(name, task)
        params = pijax.default_params(name, task)
        state = learner.init(key, theta0, params)
        run = pijax.make_run(learner, task, 2)
        out, info = jax.eval_shape(run, state, params)
        assert out.theta.shape == task.spec.theta_shape, name
        assert info.eval_cost.shape == (2,), name


def test_params_builders_work_under_vmap_and_feed_a_vmapped_run(task):
    noises = jnp.array([0.05, 0.2])
    for name in pijax.LEARNERS:  # every builder: traced == built one by one
        stacked = jax.vmap(
            lambda n, name=name: pijax.default_params(name, task, noise=n)
        )(noises)
        for i, n in enumerate(np.asarray(noises)):
            one = pijax.default_params(name, task, noise=float(n))
            got = jax.tree.map(lambda a, i=i: a[i], stacked)
            ok = jax.tree.map(lambda a, b: np.allclose(a, b, rtol=1e-15), got, one)
            assert all(jax.tree.leaves(ok)), name
    noises = jnp.array([0.05, 0.1, 0.2])
    params = jax.vmap(lambda n: pijax.default_params("pi2", task, noise=n, updates=3))(
        noises
    )
    learner = pijax.make_learner("pi2", task)
    keys = jax.random.split(jax.random.PRNGKey(1), 3)
    theta0 = jax.vmap(task.initial_theta)(keys)
    state = jax.vmap(learner.init)(keys, theta0, params)
    run = jax.jit(jax.vmap(pijax.make_run(learner, task, 3)))
    _, info = run(state, params)
    assert info.eval_cost.shape == (3, 3)
    # the middle run is the run with its noise built concretely
    p1 = pijax.default_params("pi2", task, noise=0.1, updates=3)
    s1 = learner.init(keys[1], theta0[1], p1)
    _, info1 = jax.jit(pijax.make_run(learner, task, 3))(s1, p1)
    np.testing.assert_allclose(info.eval_cost[1], info1.eval_cost, rtol=1e-10)


# ------------------------------------------------------------------ tell_costs


def _state_costs(batch):
    """What a system outside JAX measures: ``phi + sum_t q_t`` per rollout."""
    return batch.phi + jnp.sum(batch.q, axis=-1)


@pytest.mark.parametrize("name", ["pibb", "cmaes", "power", "reinforce", "fd"])
def test_tell_costs_of_the_tasks_own_costs_is_the_update(name, task):
    """Learners that use only each rollout's total: the update from the
    measured costs is exactly the one from the task's own rollouts."""
    learner = pijax.make_learner(name, task, n_rollouts=6)
    params = (
        pijax.default_params(name, task, n_rollouts=6)
        if name == "cmaes"
        else (pijax.default_params(name, task))
    )
    key = jax.random.PRNGKey(3)
    state, samples = learner.ask(
        learner.init(key, task.initial_theta(key), params), params
    )

    @jax.jit
    def both(state, samples):
        batch = make_batch(task, samples)
        ref, _ = learner.tell(state, params, batch)
        got, _ = pijax.tell_costs(learner, state, samples, _state_costs(batch), params)
        return ref, got

    ref, got = both(state, samples)
    assert _leaves_equal(got, ref)


@pytest.mark.parametrize("structured", [True, False])
def test_pi2_tell_costs_is_pi2_with_every_cost_at_the_final_step(structured, task):
    """PI2 from totals = PI2 on the same task with its state cost moved into
    the terminal cost (q = 0), on both of PI2's paths."""
    final = pijax.DMPTask(
        task.dmp,
        task.y0,
        task.goal,
        lambda traj: (jnp.zeros(task.spec.n_steps), sum(map(jnp.sum, _cost(traj)))),
        task.control_weight,
    )
    learner = pijax.make_learner("pi2", task, structured=structured)
    params = pijax.default_params("pi2", task)
    key = jax.random.PRNGKey(4)
    state, samples = learner.ask(
        learner.init(key, task.initial_theta(key), params), params
    )

    @jax.jit
    def both(state, samples):
        ref, _ = learner.tell(state, params, make_batch(final, samples))
        costs = _state_costs(make_batch(task, samples))
        return ref, *pijax.tell_costs(learner, state, samples, costs, params)

    ref, got, info = both(state, samples)
    np.testing.assert_allclose(got.theta, ref.theta, rtol=1e-9, atol=1e-12)
    assert float(jnp.max(jnp.abs(info.dtheta))) > 0


def test_tell_costs_refuses_learners_that_need_per_step_costs_and_bad_shapes(task):
    learner = pijax.make_learner("gpomdp", task)
    params = pijax.default_params("gpomdp", task)
    key = jax.random.PRNGKey(0)
    state, samples = learner.ask(
        learner.init(key, task.initial_theta(key), params), params
    )
    with pytest.raises(ValueError, match="'gpomdp' needs per-step costs") as err:
        pijax.tell_costs(learner, state, samples, np.zeros(15), params)
    assert "\n" not in str(err.value)
    learner = pijax.make_learner("pibb", task)
    params = pijax.default_params("pibb", task)
    state, samples = learner.ask(
        learner.init(key, task.initial_theta(key), params), params
    )
    with pytest.raises(
        ValueError, match=r"costs must have shape \[15\].*got shape \[14\]"
    ):
        pijax.tell_costs(learner, state, samples, np.zeros(14), params)


def _plant(y_ref: np.ndarray, dt: float, lag: float = 0.02) -> np.ndarray:
    """A "robot" outside JAX: joints tracking the DMP's positions through a
    first-order lag, ``y' = (y_ref - y) / lag`` (explicit Euler, NumPy)."""
    y = np.empty_like(y_ref)
    y[..., 0, :] = y_ref[..., 0, :]
    for i in range(1, y_ref.shape[-2]):
        y[..., i, :] = y[..., i - 1, :] + dt / lag * (
            y_ref[..., i - 1, :] - y[..., i - 1, :]
        )
    return y


def _measured_cost(y: np.ndarray) -> np.ndarray:
    """The via-point error measured on the plant's motion, ``[K]``."""
    return 1e3 * np.sum((y[..., VIA_STEP, :] - VIA) ** 2, axis=-1)


def _via_noise(task) -> np.ndarray:
    """The exploration std per DOF, by a rule fixed before any run: one std
    moves the via-point position by the min-jerk motion's error there
    (``|y_via - VIA| / |d y_via / d theta|``; theta is in forcing units,
    about 2e4 here)."""
    theta = task.theta_min_jerk
    jac = jax.jacobian(lambda th: task.trajectory(th).y[VIA_STEP])(theta)  # [D, D, B]
    sens = np.linalg.norm(np.asarray(jac)[np.arange(2), np.arange(2)], axis=-1)
    err = np.abs(np.asarray(task.trajectory(theta).y[VIA_STEP]) - VIA)
    return err / sens


def test_a_hardware_loop_with_costs_from_numpy_lowers_the_cost(task):
    """ask -> execute and measure outside JAX (NumPy) -> tell_costs, 25 updates
    of PI^BB: the measured cost of the mean motion falls below a tenth. The
    measured cost is all the cost: the task's control_weight is zero."""
    task = pijax.DMPTask(task.dmp, task.y0, task.goal, _cost, [0.0, 0.0])
    learner = pijax.make_learner("pibb", task, n_rollouts=10)
    params = pijax.default_params("pibb", task, noise=_via_noise(task))
    key = jax.random.PRNGKey(5)
    state = learner.init(key, task.theta_min_jerk, params)
    ask = jax.jit(learner.ask)
    tell = jax.jit(lambda s, smp, c: pijax.tell_costs(learner, s, smp, c, params))
    motion = jax.jit(jax.vmap(lambda th: task.trajectory(th).y))
    dt = task.spec.dt

    def measure(theta):  # [..., D, B] -> cost of the plant's motion
        y_ref = np.asarray(motion(theta.reshape((-1,) + theta.shape[-2:])))
        return _measured_cost(_plant(y_ref, dt))

    before = measure(np.asarray(state.theta)[None])[0]
    for _ in range(25):
        state, samples = ask(state, params)
        theta_t = np.asarray(samples.parameters())  # [K, N, D, B], constant in t
        state, _ = tell(state, samples, measure(theta_t[:, 0]))
    after = measure(np.asarray(state.theta)[None])[0]
    assert after < 0.1 * before, (before, after)
