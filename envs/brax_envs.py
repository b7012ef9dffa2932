"""The arm tasks as Brax environments (MJX pipeline), for users' own agents.

Registered in ``brax.envs`` as ``pijax_arm3_waypoints``, ``pijax_arm6_waypoint``
and ``pijax_door`` when this module is imported::

    import pijax.envs.brax_envs  # noqa: F401
    env = brax.envs.get_environment("pijax_arm3_waypoints")
    state = jax.jit(env.reset)(jax.random.PRNGKey(0))
    state = jax.jit(env.step)(state, jnp.zeros(env.action_size))

Action ``[2 J]`` in ``[-1, 1]``: the first ``J`` entries are the PD set point
``q_d = q_start + action_scale * a`` (rad), the last ``J`` the proportional gains,
mapped affinely to ``[K_min, K_max]``; ``K_D = xi sqrt(K_P)`` as in the
PI2 tasks (:mod:`pijax.envs.arms`). The reward is minus the task's per-step cost
(eq. 6.38 for the way-point tasks without its end-effector acceleration
term, which one step does not determine; gains plus the door's opening
shortfall on the last step for the door); ``done`` after the task's ``N`` steps.
Observation: ``[qpos, qvel, t / duration]``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from pijax.envs._mujoco import quiet_mujoco

quiet_mujoco()  # before brax imports MJX: its notices off stdout

from brax import envs as brax_envs  # noqa: E402
from brax.envs.base import PipelineEnv, State  # noqa: E402
from brax.io import mjcf  # noqa: E402
from pijax.envs import arms, physics  # noqa: E402


class ArmEnv(PipelineEnv):
    """One :class:`pijax.envs.arms.ArmTask`'s model and cost as a Brax ``PipelineEnv``.

    Args:
        task_name: a key of :data:`pijax.envs.arms.ARM_TASKS`.
        action_scale: rad of set-point offset per unit action.
    """

    def __init__(
        self, task_name: str = "arm3_waypoints", action_scale: float = 1.0, **kw
    ):
        if task_name not in arms.ARM_TASKS:
            raise ValueError(
                f"unknown arm task {task_name!r}; valid: {sorted(arms.ARM_TASKS)}"
            )
        self.task = arms.ARM_TASKS[task_name]()
        sys = mjcf.load_model(self.task.model)
        super().__init__(sys, backend="mjx", n_frames=1, **kw)
        self.action_scale = action_scale
        self.n_steps = self.task.spec.n_steps

    @property
    def action_size(self) -> int:
        return 2 * self.task.n_joints

    def reset(self, rng: jax.Array) -> State:
        del rng  # deterministic start, as in the PI2 tasks
        q = jnp.asarray(self.task.physics.qpos0)
        ps = self.pipeline_init(q, jnp.zeros(self.sys.nv))
        zero = jnp.zeros(())
        info = {"step": jnp.zeros((), jnp.int32)}
        return State(ps, self._obs(ps, info["step"]), zero, zero, {}, info)

    def _obs(self, ps, step):
        t = step.astype(ps.qpos.dtype) / self.n_steps
        return jnp.concatenate([ps.qpos, ps.qvel, t[None]])

    def step(self, state: State, action: jax.Array) -> State:
        t = self.task
        J = t.n_joints
        a = jnp.clip(action, -1.0, 1.0)
        q_d = jnp.asarray(t.q_start) + self.action_scale * a[:J]
        kp = t.k_min + 0.5 * (a[J:] + 1.0) * (t.k_max - t.k_min)
        kd = jnp.asarray(t.xi) * jnp.sqrt(kp)
        ctrl = physics.pd_controls(kp, kd, q_d, jnp.zeros(J))
        ps = self.pipeline_step(state.pipeline_state, ctrl)
        i = state.info["step"]
        reward = -self._cost(state.pipeline_state, ps, kp, i)
        step = i + 1
        done = (step >= self.n_steps).astype(reward.dtype)
        return state.replace(
            pipeline_state=ps,
            obs=self._obs(ps, step),
            reward=reward,
            done=done,
            info={**state.info, "step": step},
        )

    def _cost(self, before, after, kp, i):
        """Per-step cost of the task at step ``i`` (state ``before`` is at ``t_i``)."""
        t, N = self.task, self.n_steps
        gain = jnp.sum(kp) / N
        if t.name == "door":
            psi_max = t.info["psi_max"]
            short = psi_max - jnp.minimum(after.qpos[t.n_joints], psi_max)
            return gain + jnp.where(i == N - 1, 1e4 * short, 0.0)
        # the task's own way-point term w_int C(t) on a trajectory holding step i
        ee = before.sensordata[t.ee_sensor]
        sim = arms.ArmSim(
            qpos=jnp.zeros((N + 1, before.qpos.shape[0])).at[i].set(before.qpos),
            q_ref=None,
            qd_ref=None,
            ee=jnp.zeros((N, 3)).at[i].set(ee),
            kp=None,
            kd=None,
        )
        return gain + t.w_int * t.subgoal(sim)[i]


def _factory(task_name: str):
    def make(**kw):
        return ArmEnv(task_name, **kw)

    return make


BRAX_NAMES = {f"pijax_{name}": name for name in arms.ARM_TASKS}
for _brax_name, _task in BRAX_NAMES.items():
    brax_envs.register_environment(_brax_name, _factory(_task))
