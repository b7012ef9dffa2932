"""Every name in the task and algorithm registries composes from configs/ and builds.

A registry entry without a config file (``task=<name>`` would be advertised
but unusable) or a config that its constructor refuses fails here. Building
compiles nothing; each task is built with one algorithm that can solve it and
each algorithm with one cheap task of its kind.
"""

import pytest
from helpers import CONFIGS, composed
from pijax.runner.registry import ALGORITHMS, TASK_KIND_FOR_FAMILY

from pijax import envs

# The algorithm each task kind is built with, and the task each family is.
ALGO_FOR_KIND = {"episodic": "pi2", "trajopt": "ilqg"}
TASK_FOR_FAMILY = {"policy_search": "reach_1dof", "trajopt": "pendulum"}
# Settings a task needs beyond its algorithm's defaults (documented in its yaml).
EXTRA = {"unicycle": ["algo.box=none", "algo.derivatives=autodiff"]}
# pi_control checks eq. 4.58 by differentiating the dynamics op by op: on the
# pendulum's MJX step that takes minutes, on its identical pure-JAX step not.
EXTRA_ALGO = {"pi_control": ["task.dynamics=jax"]}


def _build(overrides):
    from pijax.runner.run import build

    plain = composed(overrides)
    return plain, build(plain)


@pytest.mark.parametrize("name", sorted(envs.TASKS))
def test_every_task_composes_and_builds(name):
    assert (CONFIGS / "task" / f"{name}.yaml").is_file(), f"task {name} has no config"
    kind = envs.TASKS[name].kind
    algo = ALGO_FOR_KIND[kind]
    plain, (family, task, obj, params) = _build(
        [f"task={name}", f"algo={algo}", "runs=1", *EXTRA.get(name, [])]
    )
    assert plain["task"]["name"] == name and TASK_KIND_FOR_FAMILY[family] == kind
    assert getattr(task, "kind", kind) == kind and obj is not None


@pytest.mark.parametrize("name", sorted(ALGORITHMS))
def test_every_algorithm_composes_and_builds(name):
    assert (CONFIGS / "algo" / f"{name}.yaml").is_file(), f"algo {name} has no config"
    family = ALGORITHMS[name].kind
    plain, (built_family, task, obj, params) = _build(
        [f"task={TASK_FOR_FAMILY[family]}", f"algo={name}", "runs=1"]
        + EXTRA_ALGO.get(name, [])
    )
    assert plain["algo"]["name"] == name and built_family == family
    if family == "policy_search":
        assert obj.n_new_rollouts == plain["algo"]["rollouts"]
