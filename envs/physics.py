"""Physics backends for the PD-controlled arm models (MJX and native MuJoCo).

The PD law of thesis eq. 6.8 with time-varying gains,

    u_t = K_P(t) (q_d(t) - q_t) + K_D(t) (qdot_d(t) - qdot_t),

is realised *inside* the MuJoCo model: every actuated joint has three
``general`` actuators (see ``envs/assets/phantom3.xml``), in the order
``[K_P x J, K_D x J, feed-forward x J]``:

* ``gaintype="affine" gainprm="0 -1 0"``: force ``-q * ctrl``, ``ctrl = K_P(t)``;
* ``gaintype="affine" gainprm="0 0 -1"``: force ``-qdot * ctrl``, ``ctrl = K_D(t)``;
* fixed gain 1: force ``ctrl = K_P(t) q_d(t) + K_D(t) qdot_d(t)``.

All ``3 J`` controls are known before the rollout (the gains come from the
time-indexed gain schedule, the reference from the DMP), so a whole closed-loop
PD rollout is an *open-loop* control sequence ``ctrl: [N, 3 J]``
(:func:`pd_controls`). Both backends then run the same model:

* ``"mjx"``: ``lax.scan`` over ``mjx.step``; differentiable, vmappable, the path
  for GPUs and gradients.
* ``"native"``: ``mujoco.rollout`` with its thread pool, reached through a
  ``jax.pure_callback`` whose ``vmap_method="broadcast_all"`` hands every
  vmapped rollout (rollouts x runs, any number of leading batch axes) to one
  ``mujoco.rollout`` call. Not differentiable.

Shapes: ``N`` steps, ``J`` actuated joints, ``nq``/``nv`` of the whole model
(the door adds its hinge), ``ns`` sensor values. States are reported at
``t_0 .. t_N``; sensors are recorded by step ``i`` and so describe the state at
``t_i`` (``i = 0 .. N-1``), in both backends.

Instability is reported the same way by both backends: a diverging MJX
roll-out turns into NaN by itself, while native MuJoCo warns ("Nan, Inf or
huge value in QACC ... the simulation is unstable") and *resets* the data to
the model's reference pose, then carries on as if nothing happened. The
native backend therefore detects every reset (the simulation time of step
``i`` is not ``(i + 1) dt``) and every non-finite state, and returns that
whole roll-out as NaN, so that the learner counts it as invalid and gives it
zero weight exactly as for MJX. MuJoCo's warning text goes to the ``envs``
logger, not to stdout or ``MUJOCO_LOG.TXT`` (:func:`pijax.envs.quiet_mujoco`).
"""

from __future__ import annotations

import os
import pathlib
import threading
from typing import NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from pijax.envs._mujoco import quiet_mujoco

from pijax import _validate, mjcf

quiet_mujoco()  # before the first `from mujoco import mjx` (its notices)

from mujoco import mjx  # noqa: E402
from mujoco import rollout as mj_rollout  # noqa: E402

ASSETS = pathlib.Path(__file__).resolve().parent / "assets"
BACKENDS = ("mjx", "native")


class PhysicsTrajectory(NamedTuple):
    """One simulated rollout.

    Attributes:
        qpos: ``[N + 1, nq]`` positions at ``t_0 .. t_N``.
        qvel: ``[N + 1, nv]`` velocities at ``t_0 .. t_N``.
        sensordata: ``[N, ns]`` sensor values of the states ``t_0 .. t_{N-1}``.
    """

    qpos: jax.Array
    qvel: jax.Array
    sensordata: jax.Array


def pd_controls(kp, kd, q_ref, qd_ref) -> jax.Array:
    """Controls of the three-actuator PD law, ``[..., N, 3 J]`` (eq. 6.8).

    Args:
        kp, kd: ``[..., N, J]`` gains; q_ref, qd_ref: ``[..., N, J]`` reference.
    """
    return jnp.concatenate([kp, kd, kp * q_ref + kd * qd_ref], axis=-1)


def explicit_pd_torque(kp, kd, q_ref, qd_ref, q, qd):
    """``u = K_P (q_d - q) + K_D (qdot_d - qdot)`` (eq. 6.8), for checks."""
    return kp * (q_ref - q) + kd * (qd_ref - qd)


def model_path(xml: str | pathlib.Path) -> pathlib.Path:
    """Where :func:`load_model` reads ``xml`` from (validated).

    A bare file name (``"phantom3.xml"``) is one of the package's models in
    ``envs/assets``; nothing is ever looked up in the working directory. Any
    other model must be given as an absolute path to an existing ``.xml`` file.

    Raises:
        ValueError: a relative path with folders, a missing file, or not ``.xml``.
    """
    path = pathlib.Path(xml)
    if path.is_absolute():
        chosen = path
    elif path.name == str(xml):
        chosen = ASSETS / path
    else:
        raise ValueError(
            f"model {str(xml)!r}: give a packaged model by name "
            f"({', '.join(sorted(p.name for p in ASSETS.glob('*.xml')))}) "
            "or an absolute path"
        )
    return mjcf.model_path(chosen)  # an existing .xml file (one-line refusal)


def load_model(xml: str | pathlib.Path) -> mujoco.MjModel:
    """Load an MJCF model: a bare name from ``envs/assets``, else an absolute path."""
    return mujoco.MjModel.from_xml_path(str(model_path(xml)))


def unstable_rollouts(time: np.ndarray, state: np.ndarray, dt: float) -> np.ndarray:
    """Which native roll-outs MuJoCo reset or let go non-finite.

    Args:
        time: ``[R, N]`` simulation time after each step (``mjSTATE_TIME``).
        state: ``[R, N, ...]`` any state arrays of the same roll-outs.
        dt: model timestep.

    Returns:
        ``[R]`` bool: True where some step's time is not ``(i + 1) dt`` (MuJoCo's
        automatic reset after a bad ``qpos``/``qvel``/``qacc`` warning) or some
        state value is NaN / infinite.
    """
    expected = (np.arange(time.shape[-1]) + 1) * dt
    reset = np.any(np.abs(time - expected) > 0.5 * dt, axis=-1)
    finite = np.all(np.isfinite(state.reshape(state.shape[0], -1)), axis=-1)
    return reset | ~finite


class ArmPhysics:
    """A PD-actuated MuJoCo model with an MJX and a native backend.

    Args:
        model: the ``MjModel`` (its actuators must follow the three-actuator
            layout above for ``J = model.nu // 3`` joints).
        qpos0: ``[nq]`` initial positions (velocities start at zero).
        backend: ``"mjx"`` or ``"native"``.
        nthread: native thread-pool size (default: number of CPUs).
    """

    def __init__(self, model: mujoco.MjModel, qpos0, backend: str, nthread=None):
        if backend not in BACKENDS:
            raise ValueError(
                f"unknown physics backend {backend!r}; valid: {', '.join(BACKENDS)}"
            )
        if model.nu % 3:
            raise ValueError(f"expected 3 actuators per joint, model has nu={model.nu}")
        self.model = model
        self.backend = backend
        self.n_joints = model.nu // 3
        self.qpos0 = np.asarray(qpos0, float)
        if self.qpos0.shape != (model.nq,):
            raise ValueError(
                f"qpos0 must have shape ({model.nq},), got {self.qpos0.shape}"
            )
        self._check_actuators()
        if nthread is not None:
            _validate.integer("nthread", nthread, low=1, high=4096)
        self.nthread = int(nthread or max(1, len(_available_cpus())))
        self._mjx_model = {}
        self._pool = None
        self._datas = None
        self._lock = threading.Lock()

    def _check_actuators(self):
        m, J = self.model, self.n_joints
        want = [(0.0, -1.0, 0.0), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0)]
        for group, prm in enumerate(want):
            for j in range(J):
                a = group * J + j
                if tuple(m.actuator_gainprm[a, :3]) != prm:
                    raise ValueError(
                        f"actuator {a} has gainprm {m.actuator_gainprm[a, :3]}"
                    )
                if m.actuator_trnid[a, 0] != m.actuator_trnid[j, 0]:
                    raise ValueError(f"actuator {a} drives a different joint than {j}")
        self.joint_qpos = np.array(
            [m.jnt_qposadr[m.actuator_trnid[j, 0]] for j in range(J)]
        )
        self.joint_dof = np.array(
            [m.jnt_dofadr[m.actuator_trnid[j, 0]] for j in range(J)]
        )

    # ------------------------------------------------------------------ MJX
    def mjx_model(self):
        """The MJX model in the current default float dtype (cached)."""
        dtype = jnp.zeros(()).dtype
        if dtype not in self._mjx_model:
            with jax.ensure_compile_time_eval():  # concrete arrays, even under jit
                self._mjx_model[dtype] = mjx.put_model(self.model)
        return self._mjx_model[dtype]

    def mjx_rollout(self, ctrl: jax.Array) -> PhysicsTrajectory:
        """One rollout: ``lax.scan`` of ``mjx.step`` over ``ctrl: [N, 3 J]``."""
        m = self.mjx_model()
        d0 = mjx.make_data(m)
        d0 = d0.replace(qpos=jnp.asarray(self.qpos0, d0.qpos.dtype))

        def step(d, u):
            d_new = mjx.step(m, d.replace(ctrl=u))
            return d_new, (d_new.qpos, d_new.qvel, d_new.sensordata)

        _, (qpos, qvel, sens) = jax.lax.scan(step, d0, ctrl.astype(d0.qpos.dtype))
        qpos = jnp.concatenate([d0.qpos[None], qpos], axis=0)
        qvel = jnp.concatenate([d0.qvel[None], qvel], axis=0)
        dt = ctrl.dtype
        return PhysicsTrajectory(qpos.astype(dt), qvel.astype(dt), sens.astype(dt))

    # --------------------------------------------------------------- native
    def initial_state(self) -> np.ndarray:
        """``mjSTATE_FULLPHYSICS`` vector of the initial state."""
        d = mujoco.MjData(self.model)
        d.qpos[:] = self.qpos0
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(self.model, spec))
        mujoco.mj_getState(self.model, d, state, spec)
        return state

    def native_batch(self, ctrl: np.ndarray):
        """Run ``ctrl: [..., N, 3 J]`` (NumPy) through one ``mujoco.rollout`` call.

        Returns:
            ``(qpos [..., N + 1, nq], qvel [..., N + 1, nv], sens [..., N, ns])``;
            all NaN for roll-outs MuJoCo found unstable (:func:`unstable_rollouts`).
        """
        ctrl = np.asarray(ctrl)
        lead, (n, nu) = ctrl.shape[:-2], ctrl.shape[-2:]
        flat = np.ascontiguousarray(ctrl.reshape((-1, n, nu)), dtype=np.float64)
        m = self.model
        with self._lock:
            if self._pool is None:
                self._pool = mj_rollout.Rollout(nthread=self.nthread)
                self._datas = [mujoco.MjData(m) for _ in range(self.nthread)]
                self._init = self.initial_state()
            state, sens = self._pool.rollout(m, self._datas, self._init[None], flat)
        nq, nv = m.nq, m.nv
        bad = unstable_rollouts(state[..., 0], state, m.opt.timestep)
        if bad.any():  # reported as MJX reports a diverging roll-out: NaN
            state[bad] = np.nan
            sens[bad] = np.nan
        qpos = np.concatenate(
            [
                np.broadcast_to(self.qpos0, (flat.shape[0], 1, nq)),
                state[..., 1 : 1 + nq],
            ],
            1,
        )
        qvel = np.concatenate(
            [np.zeros((flat.shape[0], 1, nv)), state[..., 1 + nq : 1 + nq + nv]], 1
        )
        qpos[bad] = np.nan
        qvel[bad] = np.nan
        out = (qpos, qvel, sens)
        return tuple(
            a.reshape(lead + a.shape[1:]).astype(ctrl.dtype, copy=False) for a in out
        )

    def native_rollout(self, ctrl: jax.Array) -> PhysicsTrajectory:
        """One rollout through ``jax.pure_callback`` (batched over any vmaps)."""
        n = ctrl.shape[0]
        m = self.model
        shapes = (
            jax.ShapeDtypeStruct((n + 1, m.nq), ctrl.dtype),
            jax.ShapeDtypeStruct((n + 1, m.nv), ctrl.dtype),
            jax.ShapeDtypeStruct((n, m.nsensordata), ctrl.dtype),
        )
        out = jax.pure_callback(
            self.native_batch, shapes, ctrl, vmap_method="broadcast_all"
        )
        return PhysicsTrajectory(*out)

    def rollout(self, ctrl: jax.Array) -> PhysicsTrajectory:
        """One rollout with the configured backend, ``ctrl: [N, 3 J]``."""
        if ctrl.shape[-1] != self.model.nu:
            raise ValueError(f"ctrl must be [N, {self.model.nu}], got {ctrl.shape}")
        if self.backend == "mjx":
            return self.mjx_rollout(ctrl)
        return self.native_rollout(ctrl)

    def close(self):
        """Release the native thread pool."""
        with self._lock:
            if self._pool is not None:
                self._pool.close()
            self._pool = None
            self._datas = None


def _available_cpus():
    try:
        return os.sched_getaffinity(0)
    except AttributeError:  # pragma: no cover (not Linux)
        return range(os.cpu_count() or 1)
