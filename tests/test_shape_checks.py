"""A user's mistakes are one line at construction, not a deep JAX error (issue 31).

A cost of the wrong shape, ``theta0`` of the wrong shape, a scalar where a
vector is needed: each message names the function, the expected and the
actual shape. And the public API documents itself: every public name and
method has a docstring, and ``help(pijax)`` stays short.
"""

import inspect
import pydoc

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import pijax
from pijax.task import RolloutResult, TaskSpec

CFG = pijax.DMPConfig(n_dof=2, n_basis=4, duration=0.2, dt=0.01)  # N = 20


def _good_cost(traj):
    return jnp.sum(traj.f**2, axis=-1), jnp.sum((traj.y[-1] - 1.0) ** 2)


def _task(cost=_good_cost, control_weight=(1e-3, 1e-3), y0=(0.0, 0.0)):
    return pijax.DMPTask(CFG, y0, [1.0, 1.0], cost, control_weight)


def _one_line(call) -> str:
    with pytest.raises(ValueError) as err:
        call()
    text = str(err.value)
    assert "\n" not in text, text
    return text


@pytest.mark.parametrize(
    "cost, expected",
    [
        # q per step and DOF: the classic mistake (a missing sum over DOF)
        (lambda t: (t.f**2, jnp.zeros(())), "q must have shape [20] (the state cost"),
        (lambda t: (t.f[:, 0], t.y[-1]), "phi must have shape [] (the terminal cost)"),
        (lambda t: jnp.sum(t.f), "must return a pair (q [N], phi [])"),
        (lambda t: (jnp.sum(t.f), 0.0), "got a scalar (shape [])"),
    ],
)
def test_a_cost_of_the_wrong_shape_is_refused_at_construction(cost, expected):
    text = _one_line(lambda: _task(cost))
    assert text.startswith("DMPTask: cost_fn(traj)") and expected in text, text


def test_the_wrong_shape_names_the_actual_one():
    text = _one_line(lambda: _task(lambda t: (t.f**2, jnp.zeros(()))))
    assert text.endswith("got shape [20, 2]"), text


def test_a_cost_that_fails_on_the_trajectory_says_so_with_the_shapes():
    text = _one_line(lambda: _task(lambda t: (t.f @ t.y, 0.0)))  # [20,2] @ [21,2]
    assert text.startswith(
        "DMPTask: cost_fn(traj) failed on a trajectory with y [21, 2]"
    )


@pytest.mark.parametrize(
    "kwargs, expected",
    [
        ({"control_weight": 1e-3}, "control_weight must have shape [2]"),
        ({"control_weight": [1e-3] * 3}, "got shape [3]"),
        ({"control_weight": np.eye(2)}, "got shape [2, 2]"),
        ({"y0": [0.0]}, "y0 must have shape [2] (one per DOF), got shape [1]"),
    ],
)
def test_a_scalar_or_misshapen_vector_is_refused(kwargs, expected):
    text = _one_line(lambda: _task(**kwargs))
    assert text.startswith("DMPTask: ") and expected in text, text


@pytest.fixture(scope="module")
def task():
    return _task()


@pytest.mark.parametrize("name", sorted(pijax.LEARNERS))
def test_init_refuses_theta0_of_the_wrong_shape(name, task):
    learner = pijax.make_learner(name, task)
    params = pijax.default_params(name, task)
    key = jax.random.PRNGKey(0)
    for bad in (jnp.zeros(4), jnp.zeros((4, 2)), jnp.zeros((2, 4, 1))):
        text = _one_line(lambda bad=bad: learner.init(key, bad, params))
        want = f"{learner.name} init: theta0 must have shape [2, 4]"
        assert text.startswith(want) and f"got shape {list(bad.shape)}" in text


def test_cmaes_refuses_params_built_for_another_population(task):
    learner = pijax.make_learner("cmaes", task, n_rollouts=8)
    params = pijax.default_params("cmaes", task)  # population 15
    text = _one_line(
        lambda: learner.init(jax.random.PRNGKey(0), task.theta_min_jerk, params)
    )
    assert "must have shape [8]" in text and "got shape [15]" in text


def test_a_noise_of_the_wrong_shape_is_refused(task):
    text = _one_line(lambda: pijax.default_params("pi2", task, noise=[0.1, 0.2, 0.3]))
    assert "noise must be a number, a list of 2" in text and "got shape [3]" in text


class _OwnTask:
    """A user's own EpisodicTask (the protocol, not a DMPTask)."""

    name = "own"
    plot_kind = "dmp"

    def __init__(self, q_shape=(20,), control_weight=(1.0, 1.0)):
        self.spec = TaskSpec(20, 2, 4, 0.01)
        self.control_weight = jnp.asarray(control_weight)
        self.activation = jnp.ones((20, 2, 4))
        self.q_shape = q_shape

    def rollout(self, theta_t):
        q = jnp.broadcast_to(jnp.sum(theta_t**2), self.q_shape)
        return RolloutResult(q=q, phi=jnp.zeros(()), basis=jnp.ones((20, 2, 4)))


def test_make_learner_checks_a_users_own_task():
    pijax.make_learner("pibb", _OwnTask())  # the good one builds
    text = _one_line(lambda: pijax.make_learner("pibb", _OwnTask(q_shape=(8, 20))))
    assert text == (
        "make_learner('pibb'): task.rollout(theta_t).q must have shape [20] "
        "(one per step), got shape [8, 20]"
    )
    text = _one_line(lambda: pijax.make_learner("pi2", _OwnTask(control_weight=1.0)))
    assert "task.control_weight must have shape [2]" in text and "scalar" in text


# ------------------------------------------------------------- documentation


def _public_objects():
    for name in (*pijax.__all__, *pijax.RECORDS):
        obj = getattr(pijax, name)
        if inspect.ismodule(obj) or not callable(obj):
            continue
        yield name, obj


# pijax/trajopt/ is another helper's module in issue 31: these two properties
# get their docstrings there (at merge), then leave this set empty.
TRAJOPT_PENDING: set[str] = set()


def test_every_public_name_and_method_has_a_docstring():
    missing = []
    for name, obj in _public_objects():
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if not inspect.isclass(obj):
            continue
        for attr, member in vars(obj).items():  # defined here, not inherited
            if attr.startswith("_"):
                continue
            func = member.fget if isinstance(member, property) else member
            if inspect.isfunction(func) and not (func.__doc__ or "").strip():
                missing.append(f"{name}.{attr}")
    assert sorted(set(missing) - TRAJOPT_PENDING) == []
    for method in ("rollout", "trajectory", "initial_theta", "rollout_forcing"):
        assert getattr(pijax.DMPTask, method).__doc__


def test_help_pijax_is_concise():
    """4 082 lines before issue 31 (NamedTuple boilerplate); now the records
    live in their modules' pages."""
    text = pydoc.render_doc(pijax, renderer=pydoc.plaintext)
    assert len(text.splitlines()) < 1000
    for name in ("make_learner", "default_params", "tell_costs", "DMPTask"):
        assert name in text
