"""pijax tasks: a registry from config names to task constructors.

Each entry builds a task from plain keyword arguments (the ``task`` config
group minus the runner keys). ``kind`` tells which algorithm family can solve
it: ``"episodic"`` tasks implement :class:`pijax.task.EpisodicTask` (PI2 and
the policy-gradient learners); ``"trajopt"`` tasks are optimal-control
problems for the model-based solvers.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from collections.abc import Callable, Iterable
from typing import Any

from pijax.envs import kinematic, rhythmic
from pijax.envs._mujoco import quiet_mujoco

# Keys of a task config that belong to the runner, not to the task constructor.
RUNNER_KEYS = ("name", "updates")


@dataclasses.dataclass(frozen=True)
class TaskEntry:
    """How to build one task.

    Attributes:
        kind: ``"episodic"`` or ``"trajopt"``.
        make: ``(**config keys) -> task``.
        doc: one line for listings.
        keys: ``() -> names`` of the config keys ``make`` accepts (unknown keys
            are refused by :func:`make_task` before ``make`` is called); ``None``:
            read from ``make``'s signature.
        size: ``(config keys) -> (N, D, B)`` roll-out shape, computed from the
            config alone (no task built), for the runner's memory guard.
    """

    kind: str
    make: Callable[..., Any]
    doc: str
    keys: Callable[[], Iterable[str]] | None = None
    size: Callable[[dict], tuple[int, int, int]] | None = None


def _signature_keys(fn, drop=()) -> set[str]:
    """Keyword names ``fn`` accepts (``None`` where it takes ``**kwargs``)."""
    params = inspect.signature(fn).parameters.values()
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    return {p.name for p in params if p.name not in drop}


def _dmp_settings(kw: dict) -> kinematic.DMPTaskSettings:
    fields = {f.name for f in dataclasses.fields(kinematic.DMPTaskSettings)}
    return kinematic.DMPTaskSettings(**{k: kw.pop(k) for k in list(kw) if k in fields})


def _kinematic(factory):
    def make(**kw):
        return factory(_dmp_settings(kw), **kw)

    return make


def _kinematic_keys(factory):
    def keys():
        fields = {f.name for f in dataclasses.fields(kinematic.DMPTaskSettings)}
        return fields | _signature_keys(factory, drop=("settings",))

    return keys


def _steps(kw: dict, defaults) -> int:
    duration = float(kw.get("duration", defaults.duration))
    return int(round(duration / float(kw.get("dt", defaults.dt))))


def _kinematic_size(kw: dict) -> tuple[int, int, int]:
    # the settings resolve the preset's values (config null = the preset's)
    s = _dmp_settings(dict(kw))
    return int(round(s.duration / s.dt)), int(kw.get("dof", 1)), int(s.n_basis)


def _kinematic_entry(factory, doc: str) -> TaskEntry:
    return TaskEntry(
        "episodic", _kinematic(factory), doc, _kinematic_keys(factory), _kinematic_size
    )


TASKS: dict[str, TaskEntry] = {
    "reach_1dof": _kinematic_entry(kinematic.reach_1dof, "1-DOF reach, eq. 6.28"),
    "viapoint_1dof": _kinematic_entry(
        kinematic.viapoint_1dof, "1-DOF via-point, eq. 6.29"
    ),
    "viapoint_ndof": _kinematic_entry(
        kinematic.viapoint_ndof, "N-DOF planar via-point, eqs 6.30-6.33"
    ),
}


def _trajopt(factory_name: str, module: str = "trajopt_tasks"):
    def factory():
        module_name = f"pijax.envs.{module}"  # MuJoCo only when the task is built
        return getattr(importlib.import_module(module_name), factory_name)

    def make(**kw):
        quiet_mujoco()
        return factory()(**kw)

    def keys():
        return _signature_keys(factory())

    return make, keys


def _trajopt_entry(make_keys, doc: str) -> TaskEntry:
    make, keys = make_keys
    return TaskEntry("trajopt", make, doc, keys=keys)


TASKS.update(
    {
        "pendulum": _trajopt_entry(_trajopt("pendulum"), "MJX pendulum swing-up"),
        "cartpole": _trajopt_entry(_trajopt("cartpole"), "MJX cart-pole swing-up"),
        "unicycle": _trajopt_entry(_trajopt("unicycle"), "crocoddyl's unicycle"),
        "cart_double_pendulum": _trajopt_entry(
            _trajopt("cart_double_pendulum"), "cart-double-pendulum balance (RK4)"
        ),
    }
)


_make_mjcf_dmp = _trajopt("mjcf_dmp_task", "mjcf_task")[0]


def _mjcf_dmp_keys():
    from pijax.envs import mjcf_task  # lazy: MuJoCo only when a task is built

    return mjcf_task.mjcf_dmp_keys()


TASKS["mjcf"] = _trajopt_entry(
    _trajopt("mjcf_task", "mjcf_task"), "your own MJCF model (task.model), targets"
)
TASKS["mjcf_dmp"] = TaskEntry(
    "episodic",
    _make_mjcf_dmp,
    "your own MJCF model, one DMP per actuator (PI2 and co.)",
    _mjcf_dmp_keys,
)


def _finger(factory_name: str):
    def make(**kw):
        quiet_mujoco()
        from pijax.envs import finger  # lazy: MuJoCo / MJX only for a finger task

        return getattr(finger, factory_name)(**kw)

    def keys():
        quiet_mujoco()
        from pijax.envs import finger  # lazy: MuJoCo / MJX only for a finger task

        return _signature_keys(finger.finger, drop=("movement",))

    return make, keys


TASKS.update(
    {
        "finger_flex": _trajopt_entry(
            _finger("finger_flex"), "tendon-driven finger flexing, 8.4.1"
        ),
        "finger_tap": _trajopt_entry(
            _finger("finger_tap"), "tendon-driven finger tapping, 8.4.2"
        ),
    }
)

# Actuated joints of the arm models (envs/assets/*.xml), for the size estimate.
_ARM_JOINTS = {"arm3_waypoints": 3, "arm6_waypoint": 6, "door": 7}


def _arm(name: str):
    def make(**kw):
        quiet_mujoco()
        from pijax.envs import arms  # lazy: MuJoCo / MJX only for an arm task

        return arms.make_arm_task(arms.ARM_TASKS[name], **kw)

    def keys():
        quiet_mujoco()
        from pijax.envs import arms  # lazy: MuJoCo / MJX only for an arm task

        fields = {f.name for f in dataclasses.fields(arms.ArmSettings)}
        factory = _signature_keys(arms.ARM_TASKS[name], drop=("settings",))
        return fields | factory | {"pi2"}

    def arms_defaults(name):
        quiet_mujoco()
        from pijax.envs import arms  # lazy: MuJoCo / MJX only for an arm task

        return arms._default_settings(arms.ARM_TASKS[name])

    def size(kw):
        n_basis = int(kw.get("n_basis", 10))
        steps = _steps(kw, arms_defaults(name))
        return steps, 2 * _ARM_JOINTS[name], n_basis

    return make, keys, size


def _arm_entry(name: str, doc: str) -> TaskEntry:
    make, keys, size = _arm(name)
    return TaskEntry("episodic", make, doc, keys, size)


TASKS.update(
    {
        "arm3_waypoints": _arm_entry(
            "arm3_waypoints", "3-DOF arm, joint way-points + gains, 6.6.1"
        ),
        "arm6_waypoint": _arm_entry(
            "arm6_waypoint", "6-DOF arm, task-space way-point + gains, 6.6.2"
        ),
        "door": _arm_entry("door", "7-DOF arm opens a door, gains, 6.7.1"),
    }
)


def _gap_jump(**kw):
    from pijax.envs import gap_jump  # lazy: MuJoCo / MJX only for the task

    return gap_jump.make_gap_jump(**kw)


TASKS["gap_jump"] = TaskEntry(
    "episodic", _gap_jump, "12-DOF robot dog jumps a gap, eqs 6.34-6.37, 6.4.4"
)


def _rhythmic(**kw):
    return rhythmic.rhythmic_viapoint(**kw)


TASKS["rhythmic_viapoint"] = TaskEntry(
    "episodic", _rhythmic, "2-DOF rhythmic DMP, via-point once per cycle"
)


def register_task(name: str, entry: TaskEntry) -> None:
    """Add a task to the registry (used by the physics and trajopt modules)."""
    TASKS[name] = entry


def get_task_entry(name: str) -> TaskEntry:
    if name not in TASKS:
        raise ValueError(
            f"unknown task {name!r}; valid tasks: {', '.join(sorted(TASKS))}"
        )
    return TASKS[name]


def task_keys(task_name: str) -> set[str] | None:
    """Config keys task ``task_name`` accepts (``None``: not known)."""
    entry = get_task_entry(task_name)
    keys = entry.keys() if entry.keys is not None else _signature_keys(entry.make)
    return None if keys is None else set(keys) | set(RUNNER_KEYS)


def check_task_keys(task_name: str, keys: Iterable[str]) -> None:
    """Refuse config keys that task ``task_name`` does not take (``ValueError``)."""
    valid = task_keys(task_name)
    if valid is None:
        return
    unknown = sorted(set(keys) - valid)
    if unknown:
        raise ValueError(
            f"bad settings for task {task_name!r}: unknown key task.{unknown[0]}; "
            f"valid keys: {', '.join(sorted(valid - set(RUNNER_KEYS)))}"
        )


def make_task(task_name: str, **kwargs):
    """Build task ``task_name`` from its config keys (runner keys are ignored).

    Unknown keys are refused with a ``ValueError`` naming the key; any other
    error of the constructor (including a ``TypeError``) propagates unchanged.
    """
    entry = get_task_entry(task_name)
    check_task_keys(task_name, kwargs)
    kw = {k: v for k, v in kwargs.items() if k not in RUNNER_KEYS}
    return entry.make(**kw)
