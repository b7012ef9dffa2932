"""pijax tasks: a registry from config names to task constructors.

Each entry builds a task from plain keyword arguments (the ``task`` config
group minus the runner keys). ``kind`` tells which algorithm family can solve
it: ``"episodic"`` tasks implement :class:`pijax.task.EpisodicTask` (PI2 and
the policy-gradient learners); ``"trajopt"`` tasks are optimal-control
problems for the model-based solvers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

from envs import kinematic

# Keys of a task config that belong to the runner, not to the task constructor.
RUNNER_KEYS = ("name", "updates", "tuned")


@dataclasses.dataclass(frozen=True)
class TaskEntry:
    kind: str
    make: Callable[..., Any]
    doc: str


def _dmp_settings(kw: dict) -> kinematic.DMPTaskSettings:
    fields = {f.name for f in dataclasses.fields(kinematic.DMPTaskSettings)}
    return kinematic.DMPTaskSettings(**{k: kw.pop(k) for k in list(kw) if k in fields})


def _kinematic(factory):
    def make(**kw):
        return factory(_dmp_settings(kw), **kw)

    return make


TASKS: dict[str, TaskEntry] = {
    "reach_1dof": TaskEntry("episodic", _kinematic(kinematic.reach_1dof), "1-DOF reach, eq. 6.28"),
    "viapoint_1dof": TaskEntry(
        "episodic", _kinematic(kinematic.viapoint_1dof), "1-DOF via-point, eq. 6.29"
    ),
    "viapoint_ndof": TaskEntry(
        "episodic", _kinematic(kinematic.viapoint_ndof), "N-DOF planar via-point, eqs 6.30-6.33"
    ),
}


def register_task(name: str, entry: TaskEntry) -> None:
    """Add a task to the registry (used by the physics and trajopt modules)."""
    TASKS[name] = entry


def get_task_entry(name: str) -> TaskEntry:
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; valid tasks: {', '.join(sorted(TASKS))}")
    return TASKS[name]


def make_task(task_name: str, **kwargs):
    """Build task ``task_name`` from its config keys (runner keys are ignored)."""
    entry = get_task_entry(task_name)
    kw = {k: v for k, v in kwargs.items() if k not in RUNNER_KEYS}
    try:
        return entry.make(**kw)
    except TypeError as e:  # an unknown key in the config
        raise ValueError(f"bad settings for task {task_name!r}: {e}") from None
