"""The CLI's ``task=mjcf`` (model-based solvers, MPPI, path-integral control)
and ``task=mjcf_dmp`` (PI2 and the other episodic learners, a DMP per
actuator): a user's MJCF model with the cost of :func:`pijax.mjcf.cost`.

Both take the same keys (``configs/task/mjcf.yaml``, ``mjcf_dmp.yaml``):
``model`` (null: the packaged 2-link arm ``envs/assets/arm2.xml``; a bare
name: a packaged model; otherwise an absolute path to an ``.xml`` file,
validated as every task's model path, :func:`pijax.envs.physics.model_path`),
``integrator`` (null: the model's), ``horizon``, ``qpos0`` / ``qvel0``,
the targets ``site_targets`` / ``body_targets`` / ``joint_targets`` and the
cost weights (null: :func:`pijax.mjcf.cost`'s defaults). With ``model`` null
and no target the arm's demonstration target applies (:data:`DEMO_TARGETS`);
a model of one's own needs a target.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from pijax.envs.trajopt_tasks import TrajOptTask

from pijax import mjcf

DEMO_MODEL = "arm2.xml"
# The arm's tip from hanging down (0, 0, -0.5) to the side and up (reachable).
DEMO_TARGETS = {"site_targets": {"tip": [0.3, 0.0, -0.1]}}


def _plain_targets(targets):
    """A config mapping (OmegaConf containers already made plain) or None."""
    if targets is None:
        return None
    if not isinstance(targets, dict):
        return targets  # refused by pijax.mjcf.cost with the key's name
    return dict(targets)


def _model_and_cost(model, integrator, targets: dict, weights: dict):
    """``(MjModel, targets, Cost)`` of the task keys (module doc)."""
    from pijax.envs import physics  # lazy: mujoco.mjx only when a model is built

    targets = {k: _plain_targets(v) for k, v in targets.items()}
    if model is not None and not isinstance(model, str):
        raise ValueError(f"task.model must be null or a path, got {model!r}")
    path = physics.model_path(DEMO_MODEL if model is None else model)
    if not any(v for v in targets.values()):
        if model is not None:
            raise ValueError(
                "task.model needs a target: set task.site_targets, "
                "task.body_targets or task.joint_targets (e.g. "
                "+task.site_targets.tip=[0.3,0,0.2])"
            )
        targets = dict(DEMO_TARGETS)
    m = mjcf.load(path, integrator=integrator)
    given = {k: v for k, v in weights.items() if v is not None}
    return m, targets, mjcf.cost(m, **targets, **given)


def _state_names(m) -> tuple[str, ...]:
    dof = [m.joint(m.dof_jntid[i]).name or f"dof {i}" for i in range(m.nv)]
    return (
        tuple(f"qpos {n}" for n in dof)
        + tuple(f"qvel {n}" for n in dof)
        + tuple(f"act {i}" for i in range(m.na))
    )


@dataclasses.dataclass(frozen=True, eq=False)
class MJCFTask(TrajOptTask):
    """A :class:`TrajOptTask` of a user's model; its goal has NaN where no
    joint target fixes a state, and its metrics report the target errors."""

    model: Any = None
    targets: dict | None = None

    def terminal_error(self, X) -> float:
        """Root sum of squares of :func:`pijax.mjcf.target_errors` at ``X[-1]``."""
        errors = mjcf.target_errors(self.model, np.asarray(X[-1]), **self.targets)
        return float(np.sqrt(sum(e * e for e in errors.values())))

    def metrics(self, result) -> dict[str, Any]:
        X, U = np.asarray(result.X), np.asarray(result.U)
        return {
            "terminal_target_errors": mjcf.target_errors(
                self.model, X[-1], **self.targets
            ),
            "terminal_error": self.terminal_error(X),
            "terminal_state": X[-1].tolist(),
            "max_abs_control": float(np.max(np.abs(U))),
        }


def _parts(
    model, integrator, horizon, qpos0, qvel0, site_targets, body_targets,
    joint_targets, **weights,
):  # fmt: skip
    """``(MjModel, targets, Cost, x0)`` of the task keys (module doc)."""
    targets = {"site_targets": site_targets, "body_targets": body_targets,
               "joint_targets": joint_targets}  # fmt: skip
    m, targets, cost = _model_and_cost(model, integrator, targets, weights)
    return m, targets, cost, mjcf.initial_state(m, qpos0, qvel0)


def mjcf_task(
    model: str | None = None,
    integrator: str | None = None,
    horizon: int = 100,
    qpos0: Sequence[float] | None = None,
    qvel0: Sequence[float] | None = None,
    site_targets: Mapping[str, tuple[float, float, float]] | None = None,
    body_targets: Mapping[str, tuple[float, float, float]] | None = None,
    joint_targets: Mapping[str, float] | None = None,
    control_weight: float | None = None,
    velocity_weight: float | None = None,
    target_weight: float | None = None,
    terminal_weight: float | None = None,
    terminal_velocity_weight: float | None = None,
) -> MJCFTask:
    """``task=mjcf``: the model and cost of the module doc as a trajopt task."""
    m, targets, cost, x0 = _parts(**locals())
    problem = mjcf.problem(m, horizon, cost=cost)
    goal = np.full(x0.shape, np.nan)
    for name, q in (targets.get("joint_targets") or {}).items():
        goal[m.jnt_qposadr[m.joint(name).id]] = float(q)
    return MJCFTask(
        "mjcf",
        problem,
        cost.params,
        x0,
        goal,
        _state_names(m),
        tuple(m.actuator(a).name or f"ctrl {a}" for a in range(m.nu)),
        model=m,
        targets=targets,
    )


DMP_KEYS = tuple(f.name for f in dataclasses.fields(mjcf.DMPSettings))


def mjcf_dmp_keys() -> set[str]:
    """Config keys of ``task=mjcf_dmp``: :func:`mjcf_task`'s and :data:`DMP_KEYS`."""
    return set(inspect.signature(mjcf_task).parameters) | set(DMP_KEYS)


def mjcf_dmp_task(**kw):
    """``task=mjcf_dmp``: :func:`mjcf_task`'s keys and :class:`pijax.mjcf.
    DMPSettings`'s (``n_basis``, ``init_noise``, ``theta_weight``): the same
    model and cost, a DMP per actuator (:func:`pijax.mjcf.dmp_task`)."""
    settings = mjcf.DMPSettings(**{k: kw.pop(k) for k in DMP_KEYS if k in kw})
    given = inspect.signature(mjcf_task).bind(**kw)  # TypeError on other keys
    given.apply_defaults()
    m, _, cost, x0 = _parts(**given.arguments)
    horizon = given.arguments["horizon"]
    return mjcf.dmp_task(m, horizon, cost, x0=x0, settings=settings, name="mjcf_dmp")
