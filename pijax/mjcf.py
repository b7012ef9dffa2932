"""Your own MuJoCo model (MJCF) as an optimal-control problem and as a DMP task.

::

    from pijax import mjcf, trajopt

    model = mjcf.load("/abs/path/arm.xml")          # or an MjModel / MjSpec
    cost = mjcf.cost(model, site_targets={"tip": [0.3, 0.0, 0.4]})
    problem = mjcf.problem(model, horizon=100, cost=cost)
    solver = trajopt.make_solver(problem, trajopt.SolverConfig("ilqr"))
    res = solver(mjcf.initial_state(model), jnp.zeros((100, model.nu)),
                 cost.params, trajopt.solver_params())

Conventions (the same as the MJX tasks of ``envs/trajopt_tasks.py``):

* state ``x = [qpos, qvel, act]``: ``n = nq + nv + na``; control ``u = ctrl``
  (``m = nu``); one ``mjx.step`` of ``opt.timestep`` is one discrete step
  (``Problem(discrete=True)``), so the running cost is charged as
  ``dt * l(x_k, u_k)`` (thesis eq. 8.2).
* ``nq == nv`` is required (hinge and slide joints only): free and ball
  joints store a quaternion, and ``mjd_transitionFD`` and the solvers'
  linear algebra would then use different coordinates for ``qpos``.
* Control bounds are the actuators' ``ctrlrange`` (box-QP in the solvers).
  The dynamics do not clamp ``ctrl`` (:func:`unclamped`): a clamp inside the
  step halves the autodiff slope at a bound (``jnp.clip`` splits ties) while
  ``mjd_transitionFD`` differentiates one-sided; the solver keeps ``u`` in
  the box instead. :func:`native_rollout` replays controls the same way.
* MJX steps the ``euler``, ``rk4`` and ``implicitfast`` integrators
  (:data:`INTEGRATORS`). MuJoCo's finite differences (``derivatives=
  "native_fd"`` / ``"native_fd2"``) refuse RK4 (``mjd_transitionFD: RK4
  integrator is not supported``; checked on MuJoCo 4.2: Euler, implicit and
  implicitfast pass). ``load(..., integrator="euler")`` replaces a model's
  integrator at the same timestep (an RK4 model's autodiff derivatives
  through ``mjx.step`` compiled ~5x slower than Euler's here).

Costs read positions and orientations through MJX forward kinematics
(:func:`kinematics`, :func:`site_pos`, :func:`body_pos`, :func:`site_xmat`,
:func:`body_xmat`); :func:`cost` builds the usual reaching cost from targets
named in the model, and its params pytree holds every weight and target, so
one compiled solver serves a sweep over them.

:func:`dmp_task` turns the same model and cost into a :class:`pijax.DMPTask`
for PI2 (and every episodic learner): one DMP per actuator whose output is
that actuator's control, normalised to its ``ctrlrange`` (``y = -1 .. 1``
spans the range; ``ctrl = mid + half_range * y``, clipped to the range as
MuJoCo's actuators clip).
"""

from __future__ import annotations

import copy
import dataclasses
import pathlib
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from pijax import _validate
from pijax.trajopt.problem import NativeModel, Problem

__all__ = [
    "DERIVATIVES",
    "INTEGRATORS",
    "NATIVE_FD_REFUSED",
    "NATIVE_PROVIDERS",
    "Cost",
    "DMPSettings",
    "body_pos",
    "body_xmat",
    "check",
    "check_derivatives",
    "control_bounds",
    "controls_of",
    "cost",
    "dmp_task",
    "dynamics",
    "initial_state",
    "integrator_name",
    "kinematics",
    "load",
    "model_path",
    "n_state",
    "names",
    "native_rollout",
    "object_id",
    "problem",
    "site_pos",
    "site_xmat",
    "target_errors",
    "unclamped",
]

# The integrators mjx.step implements, by the names used in settings.
INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
}
# Integrators mjd_transitionFD refuses (a FatalError inside a host callback).
NATIVE_FD_REFUSED = ("rk4",)
NATIVE_PROVIDERS = ("native_fd", "native_fd2")
DERIVATIVES = ("auto", "autodiff", "mjx_autodiff", *NATIVE_PROVIDERS)

_JOINT_TYPES = {
    int(mujoco.mjtJoint.mjJNT_FREE): "free",
    int(mujoco.mjtJoint.mjJNT_BALL): "ball",
    int(mujoco.mjtJoint.mjJNT_SLIDE): "slide",
    int(mujoco.mjtJoint.mjJNT_HINGE): "hinge",
}


def integrator_name(model: mujoco.MjModel) -> str:
    """The model's integrator as a settings name (``"euler"``, ``"rk4"``, ...)."""
    value = int(model.opt.integrator)
    for name, enum in INTEGRATORS.items():
        if int(enum) == value:
            return name
    return mujoco.mjtIntegrator(value).name.removeprefix("mjINT_").lower()


def model_path(path: str | pathlib.Path) -> pathlib.Path:
    """An MJCF file given by absolute path, checked (``ValueError``, one line)."""
    p = pathlib.Path(path)
    if not p.is_absolute():
        raise ValueError(f"model {str(path)!r}: give an absolute path to an .xml file")
    if p.suffix != ".xml" or not p.is_file():
        raise ValueError(f"model {str(p)!r} is not an existing .xml file")
    return p


def _one_line(e: BaseException) -> str:
    return " ".join(str(e).split())


def load(model, *, integrator: str | None = None) -> mujoco.MjModel:
    """A checked ``MjModel`` (a copy: the caller's model is not changed).

    Args:
        model: an ``mujoco.MjModel``, an ``mujoco.MjSpec`` (compiled here) or
            an absolute path (``str`` / ``Path``) to an MJCF ``.xml`` file.
        integrator: ``None`` (the model's own) or a name of
            :data:`INTEGRATORS` to step with instead, at the same timestep.

    Raises:
        ValueError: one line naming the problem and the fix: a bad path, an
            MJCF MuJoCo cannot compile, no actuators, free / ball joints
            (``nq != nv``), some actuators with a ``ctrlrange`` and others
            without, an integrator MJX does not implement (another feature
            MJX lacks is refused where the model is put on the device:
            :func:`problem`, :func:`cost`, :func:`dynamics`).
    """
    if isinstance(model, mujoco.MjModel):
        m = copy.copy(model)
    elif isinstance(model, mujoco.MjSpec):
        try:
            m = model.copy().compile()
        except Exception as e:  # noqa: BLE001 - MuJoCo's compiler errors
            raise ValueError(f"MjSpec does not compile: {_one_line(e)}") from None
    elif isinstance(model, str | pathlib.Path):
        path = model_path(model)
        try:
            m = mujoco.MjModel.from_xml_path(str(path))
        except Exception as e:  # noqa: BLE001 - MuJoCo's parser errors
            raise ValueError(f"model {str(path)!r}: {_one_line(e)}") from None
    else:
        raise ValueError(
            f"model must be a mujoco.MjModel, a mujoco.MjSpec or a path, "
            f"got {type(model).__name__}"
        )
    if integrator is not None:
        if integrator not in INTEGRATORS:
            raise ValueError(
                f"integrator must be null or one of {', '.join(INTEGRATORS)}, "
                f"got {integrator!r}"
            )
        m.opt.integrator = INTEGRATORS[integrator]
    check(m)
    return m


def check(model: mujoco.MjModel) -> None:
    """Refuse a model the solvers cannot take (see :func:`load`; a feature MJX
    does not implement is refused where the model is first put on the device,
    :func:`dynamics` / :func:`cost`); one line."""
    m = model
    if m.nu < 1:
        raise ValueError(
            "model has no actuators (nu = 0): add <actuator> entries (motor, "
            "position, ...) for the controls to optimise"
        )
    if m.nq != m.nv:
        bad = [
            f"{m.joint(j).name or j} ({_JOINT_TYPES[int(m.jnt_type[j])]})"
            for j in range(m.njnt)
            if int(m.jnt_type[j])
            in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL)
        ]
        raise ValueError(
            f"model has free or ball joints ({', '.join(bad)}; nq = {m.nq} != "
            f"nv = {m.nv}): the state [qpos, qvel] needs hinge and slide joints "
            "only (fix the base with no <freejoint>, or replace a ball joint by "
            "three hinges)"
        )
    name = integrator_name(m)
    if name not in INTEGRATORS:
        raise ValueError(
            f"integrator {name!r} is not implemented by MJX; load the model with "
            f"integrator= one of {', '.join(INTEGRATORS)}"
        )
    limited = np.asarray(m.actuator_ctrllimited, bool)
    if limited.any() and not limited.all():
        free = [m.actuator(a).name or str(a) for a in np.where(~limited)[0]]
        raise ValueError(
            f"actuators {', '.join(free)} have no ctrlrange while the others "
            "have one: give every actuator a ctrlrange (the solvers' box) or none"
        )


def control_bounds(model: mujoco.MjModel):
    """``(lower, upper)`` tuples ``[nu]`` from ``ctrlrange``, or ``None`` when
    no actuator is ``ctrllimited``."""
    if not np.any(model.actuator_ctrllimited):
        return None
    lo, hi = np.asarray(model.actuator_ctrlrange, float).T
    return tuple(float(v) for v in lo), tuple(float(v) for v in hi)


def unclamped(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of ``model`` whose actuators do not clamp ``ctrl`` (module doc)."""
    m = copy.copy(model)
    m.actuator_ctrllimited[:] = 0
    return m


def n_state(model: mujoco.MjModel) -> int:
    """``n = nq + nv + na``."""
    return model.nq + model.nv + model.na


def initial_state(model: mujoco.MjModel, qpos=None, qvel=None) -> np.ndarray:
    """``x0 = [qpos, qvel, act]``: ``[n]``; ``qpos`` defaults to the model's
    ``qpos0``, ``qvel`` and ``act`` to zero."""
    q = np.array(model.qpos0, float) if qpos is None else np.asarray(qpos, float)
    v = np.zeros(model.nv) if qvel is None else np.asarray(qvel, float)
    if q.shape != (model.nq,) or not np.all(np.isfinite(q)):
        raise ValueError(f"qpos0 must be {model.nq} finite numbers, got {qpos!r}")
    if v.shape != (model.nv,) or not np.all(np.isfinite(v)):
        raise ValueError(f"qvel0 must be {model.nv} finite numbers, got {qvel!r}")
    return np.concatenate([q, v, np.zeros(model.na)])


def _mjx_model(model):
    """``mjx.put_model(model)`` with concrete arrays (also under ``jit``);
    a feature MJX does not implement is a one-line ``ValueError``."""
    from pijax._mujoco import import_mjx

    mjx = import_mjx()
    with jax.ensure_compile_time_eval():
        try:
            return mjx.put_model(model)
        except (NotImplementedError, ValueError) as e:
            raise ValueError(f"MJX cannot step this model: {_one_line(e)}") from None


def _load_state(mx, x, nq: int, nv: int):
    from pijax._mujoco import import_mjx

    d = import_mjx(check=False).make_data(mx)
    return d.replace(
        qpos=x[:nq].astype(d.qpos.dtype),
        qvel=x[nq : nq + nv].astype(d.qvel.dtype),
        act=x[nq + nv :].astype(d.act.dtype),
    )


def dynamics(model: mujoco.MjModel) -> Callable:
    """One ``mjx.step`` as discrete dynamics ``(x, u, t, params) -> x_next``.

    ``x = [qpos, qvel, act]`` (``nq == nv`` required), ``u = ctrl``; the step
    uses ``model`` as given (:func:`problem` passes it :func:`unclamped`).
    The step is a jitted function of its own: a solver that calls it at
    several places (the initial roll-out, the line search's trials) traces
    ``mjx.step`` once per shape and dtype, not at each place (XLA inlines
    it: the same program, the same numbers).
    """
    if model.nq != model.nv:
        raise ValueError("mjcf.dynamics needs nq == nv (no free or ball joints)")
    from pijax._mujoco import import_mjx

    mjx = import_mjx()
    mx = _mjx_model(model)
    nq, nv = model.nq, model.nv

    @jax.jit
    def advance(x, u):  # x: [n], u: [m] -> x_next: [n]
        d = _load_state(mx, x, nq, nv).replace(ctrl=u.astype(x.dtype))
        d = mjx.step(mx, d)
        return jnp.concatenate([d.qpos, d.qvel, d.act]).astype(x.dtype)

    def step(x, u, t, params):
        return advance(x, u)

    return step


# ---------------------------------------------------------------- kinematics

_OBJECTS = {
    "site": (mujoco.mjtObj.mjOBJ_SITE, "nsite"),
    "body": (mujoco.mjtObj.mjOBJ_BODY, "nbody"),
    "joint": (mujoco.mjtObj.mjOBJ_JOINT, "njnt"),
    "actuator": (mujoco.mjtObj.mjOBJ_ACTUATOR, "nu"),
}


def names(model, kind: str) -> list[str]:
    """Names of the model's ``kind`` objects (``"site"``, ``"body"``,
    ``"joint"``, ``"actuator"``), unnamed ones left out."""
    obj, count = _OBJECTS[kind]
    if isinstance(model, mujoco.MjModel):
        found = [mujoco.mj_id2name(model, obj, i) for i in range(getattr(model, count))]
    else:
        from pijax._mujoco import import_mjx

        mjx = import_mjx(check=False)
        found = [mjx.id2name(model, obj, i) for i in range(getattr(model, count))]
    return [n for n in found if n]


def object_id(model, kind: str, name: str) -> int:
    """Index of the ``kind`` object called ``name`` in an ``MjModel`` or an
    ``mjx.Model``; ``ValueError`` (one line, listing the valid names)."""
    valid = names(model, kind)
    if not isinstance(name, str) or name not in valid:
        listing = ", ".join(valid) if valid else f"the model has no named {kind}"
        raise ValueError(f"unknown {kind} {name!r}; valid {kind}s: {listing}")
    obj = _OBJECTS[kind][0]
    if isinstance(model, mujoco.MjModel):
        return int(mujoco.mj_name2id(model, obj, name))
    from pijax._mujoco import import_mjx

    return int(import_mjx(check=False).name2id(model, obj, name))


def kinematics(model, x):
    """MJX forward kinematics of the state ``x = [qpos, ...]`` (or ``qpos``).

    Args:
        model: an ``MjModel`` (put on the device here: build the closure once,
            outside the traced function, with an ``mjx.Model`` where it is
            called often) or an ``mjx.Model``.
        x: ``[n]`` state or ``[nq]`` positions.

    Returns:
        ``mjx.Data`` with ``xpos [nbody, 3]``, ``xmat [nbody, 3, 3]``,
        ``site_xpos [nsite, 3]``, ``site_xmat [nsite, 3, 3]`` filled in.
    """
    from pijax._mujoco import import_mjx

    mjx = import_mjx(check=False)
    mx = _mjx_model(model) if isinstance(model, mujoco.MjModel) else model
    x = jnp.asarray(x)
    d = mjx.make_data(mx)
    d = d.replace(qpos=x[: mx.nq].astype(d.qpos.dtype))
    return mjx.kinematics(mx, d)


def site_pos(model, data, name: str) -> jax.Array:
    """World position ``[3]`` of site ``name`` in ``data`` (after kinematics)."""
    return data.site_xpos[object_id(model, "site", name)]


def site_xmat(model, data, name: str) -> jax.Array:
    """World orientation ``[3, 3]`` of site ``name`` (rotation matrix)."""
    return data.site_xmat[object_id(model, "site", name)].reshape(3, 3)


def body_pos(model, data, name: str) -> jax.Array:
    """World position ``[3]`` of body ``name``'s frame."""
    return data.xpos[object_id(model, "body", name)]


def body_xmat(model, data, name: str) -> jax.Array:
    """World orientation ``[3, 3]`` of body ``name``'s frame."""
    return data.xmat[object_id(model, "body", name)].reshape(3, 3)


# --------------------------------------------------------------------- costs


class Cost(NamedTuple):
    """A cost for :func:`problem` / :func:`dmp_task`.

    Attributes:
        running: running cost rate ``l(x, u, t, params) -> []``.
        terminal: terminal cost ``h(x, params) -> []``.
        params: the weights and targets (pytree of arrays).
    """

    running: Callable
    terminal: Callable
    params: Any


def _targets(model, kind: str, targets, size: int):
    """``(ids, values [k, size])`` of ``{name: value}``; ``ValueError`` on
    unknown names or values of the wrong size."""
    if targets is None:
        return [], np.zeros((0, size))
    if not isinstance(targets, Mapping):
        raise ValueError(
            f"{kind}_targets must be a mapping {{name: value}}, got {targets!r}"
        )
    ids, values = [], []
    for name, value in targets.items():
        ids.append(object_id(model, kind, name))
        key = f"{kind}_targets.{name}"
        v = _validate.finite(key, value)
        if v.size != size:
            what = "a number" if size == 1 else f"a list of {size} numbers"
            raise ValueError(f"{key} must be {what}, got {value!r}")
        values.append(v.reshape(size))
    return ids, np.asarray(values, float).reshape(len(ids), size)


def cost(
    model: mujoco.MjModel,
    site_targets: Mapping[str, Any] | None = None,
    body_targets: Mapping[str, Any] | None = None,
    joint_targets: Mapping[str, float] | None = None,
    *,
    control_weight=1e-2,
    velocity_weight: float = 0.0,
    target_weight: float = 0.0,
    terminal_weight: float = 1e3,
    terminal_velocity_weight: float = 0.1,
) -> Cost:
    """The reaching cost of named sites, bodies and joints.

    With the target error ``e(x) = sum_s |p_s(q) - p*_s|^2 + sum_b |p_b(q) -
    p*_b|^2 + sum_j (q_j - q*_j)^2`` (positions by MJX kinematics, in the
    model's units), the running cost rate and the terminal cost are::

        l(x, u) = 1/2 (w_e e(x) + sum_i r_i u_i^2 + w_v |qvel|^2)
        h(x)    = 1/2 w_T (e(x) + w_tv |qvel|^2)

    (charged ``dt * l`` per step, thesis eq. 8.2).

    Args:
        model: the model the names refer to.
        site_targets, body_targets: ``{name: [x, y, z]}`` world positions.
        joint_targets: ``{joint name: q}`` (hinge / slide ``qpos``).
        control_weight: ``r``, a number or ``[nu]`` (one per actuator), > 0.
        velocity_weight: ``w_v >= 0`` on every ``qvel``.
        target_weight: ``w_e >= 0``, the targets along the way. 0: at the end
            only; the running term then reads no kinematics (the solvers
            expand its second derivatives at every step: with an MJX
            kinematics tree most of their compile time) and ``params`` has no
            ``"w_e"`` (a weight along the way is a structural choice, made
            here, not a swept number).
        terminal_weight: ``w_T >= 0``.
        terminal_velocity_weight: ``w_tv >= 0`` (to arrive at rest).

    Returns:
        :class:`Cost` whose ``params`` hold the weights and the targets.

    Raises:
        ValueError: one line: an unknown name (listing the model's names), a
            target of the wrong size, a weight out of range, no target at all.
    """
    sites, p_site = _targets(model, "site", site_targets, 3)
    bodies, p_body = _targets(model, "body", body_targets, 3)
    joints, q_joint = _targets(model, "joint", joint_targets, 1)
    if not (sites or bodies or joints):
        raise ValueError(
            "cost needs a target: give site_targets, body_targets or joint_targets"
        )
    r = _validate.finite("control_weight", control_weight, low=0, low_open=True)
    if r.shape not in ((), (model.nu,)):
        raise ValueError(
            f"control_weight must be a number or a list of {model.nu} numbers "
            f"(one per actuator), got {control_weight!r}"
        )
    for key, w in (
        ("velocity_weight", velocity_weight),
        ("target_weight", target_weight),
        ("terminal_weight", terminal_weight),
        ("terminal_velocity_weight", terminal_velocity_weight),
    ):
        _validate.finite(key, w, low=0)
    for j in joints:
        if int(model.jnt_type[j]) not in (
            mujoco.mjtJoint.mjJNT_HINGE,
            mujoco.mjtJoint.mjJNT_SLIDE,
        ):
            raise ValueError(
                f"joint_targets: joint {model.joint(j).name!r} is not a hinge or slide"
            )
    qadr = np.asarray([model.jnt_qposadr[j] for j in joints], int)
    nq, nv = model.nq, model.nv
    mx = _mjx_model(model) if (sites or bodies) else None
    sites, bodies = np.asarray(sites, int), np.asarray(bodies, int)

    def error(x, p):
        q = x[:nq]
        e = jnp.sum((q[qadr] - p["joint_targets"]) ** 2)
        if mx is not None:
            d = kinematics(mx, x)
            e += jnp.sum((d.site_xpos[sites] - p["site_targets"]) ** 2)
            e += jnp.sum((d.xpos[bodies] - p["body_targets"]) ** 2)
        return e

    def running(x, u, t, p):
        qd = x[nq : nq + nv]
        effort = jnp.sum(p["r"] * u**2) + p["w_v"] * qd @ qd
        if "w_e" not in p:  # targets at the end only: no kinematics to expand
            return 0.5 * effort
        return 0.5 * (p["w_e"] * error(x, p) + effort)

    def terminal(x, p):
        qd = x[nq : nq + nv]
        return 0.5 * p["w_T"] * (error(x, p) + p["w_tv"] * qd @ qd)

    dtype = jnp.result_type(float)
    params = {
        "site_targets": jnp.asarray(p_site, dtype),
        "body_targets": jnp.asarray(p_body, dtype),
        "joint_targets": jnp.asarray(q_joint[:, 0], dtype),
        "r": jnp.broadcast_to(jnp.asarray(r, dtype), (model.nu,)),
        "w_v": jnp.asarray(velocity_weight, dtype),
        "w_T": jnp.asarray(terminal_weight, dtype),
        "w_tv": jnp.asarray(terminal_velocity_weight, dtype),
    }
    if target_weight > 0:  # else the running term holds no target error
        params["w_e"] = jnp.asarray(target_weight, dtype)
    return Cost(running, terminal, params)


def target_errors(
    model: mujoco.MjModel,
    x,
    site_targets: Mapping[str, Any] | None = None,
    body_targets: Mapping[str, Any] | None = None,
    joint_targets: Mapping[str, float] | None = None,
) -> dict[str, float]:
    """Distance of each targeted site / body (Euclidean, model units) and joint
    (absolute) from its target at state ``x: [n]`` (native kinematics), by
    ``"site:<name>"``, ``"body:<name>"``, ``"joint:<name>"``."""
    d = mujoco.MjData(model)
    d.qpos[:] = np.asarray(x, float)[: model.nq]
    mujoco.mj_kinematics(model, d)
    out = {}
    for kind, targets, table in (
        ("site", site_targets, d.site_xpos),
        ("body", body_targets, d.xpos),
    ):
        ids, values = _targets(model, kind, targets, 3)
        for name, i, v in zip(targets or {}, ids, values, strict=True):
            out[f"{kind}:{name}"] = float(np.linalg.norm(table[i] - v))
    ids, values = _targets(model, "joint", joint_targets, 1)
    for name, j, v in zip(joint_targets or {}, ids, values, strict=True):
        out[f"joint:{name}"] = float(abs(d.qpos[model.jnt_qposadr[j]] - v[0]))
    return out


# ------------------------------------------------------------------ problems


def check_derivatives(model: mujoco.MjModel, derivatives: str) -> None:
    """Refuse a derivative provider the model cannot support (one line)."""
    if derivatives not in DERIVATIVES:
        raise ValueError(
            f"derivatives must be one of {', '.join(DERIVATIVES)}, got {derivatives!r}"
        )
    name = integrator_name(model)
    if derivatives in NATIVE_PROVIDERS and name in NATIVE_FD_REFUSED:
        raise ValueError(
            f"derivatives={derivatives!r}: mjd_transitionFD does not support the "
            f"model's {name} integrator; use derivatives='mjx_autodiff' or load "
            "the model with integrator='euler' or 'implicitfast'"
        )


def problem(
    model,
    horizon: int,
    *,
    cost: Cost | tuple[Callable, Callable],
    derivatives: str = "auto",
    noise: Callable | None = None,
    dynamics_fn: Callable | None = None,
    native: bool = True,
    bounds: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
) -> Problem:
    """A discrete :class:`pijax.trajopt.Problem` stepping ``model``.

    Args:
        model: anything :func:`load` takes (checked by it).
        horizon: ``T`` control steps of ``opt.timestep``.
        cost: a :class:`Cost` or a ``(running, terminal)`` pair of the
            problem's signatures (``params`` is then the caller's).
        derivatives: the provider the solver will use (``SolverConfig.
            derivatives``), checked against the model here: ``native_fd`` /
            ``native_fd2`` with an RK4 model are refused at construction.
        noise: optional diffusion ``noise(x, u, t, params) -> [n, p]``
            (iLQG / SDDP; none: they reduce to iLQR / DDP).
        dynamics_fn: replaces the ``mjx.step`` (e.g. a pure-JAX twin).
        native: attach the native model for MuJoCo's finite differences.
        bounds: ``(lower, upper)`` replacing the ``ctrlrange`` box.

    Returns:
        ``Problem(n_state = nq + nv + na, n_control = nu, dt = opt.timestep,
        discrete=True)`` with bounds from ``ctrlrange`` (none when no
        actuator is limited) and the unclamped model (module doc).
    """
    m = model if isinstance(model, mujoco.MjModel) else load(model)
    if isinstance(model, mujoco.MjModel):
        check(m)
    check_derivatives(m, derivatives)
    if bounds is None:
        bounds = control_bounds(m)
    free = unclamped(m)
    running, terminal = (
        (cost.running, cost.terminal) if isinstance(cost, Cost) else cost
    )
    lower, upper = (None, None) if bounds is None else bounds
    return Problem(
        dynamics=dynamics(free) if dynamics_fn is None else dynamics_fn,
        cost=running,
        terminal_cost=terminal,
        n_state=n_state(m),
        n_control=m.nu,
        horizon=int(horizon),
        dt=float(m.opt.timestep),
        noise=noise,
        discrete=True,
        lower=lower,
        upper=upper,
        native=NativeModel(free) if native else None,
    )


def native_rollout(model: mujoco.MjModel, x0, U) -> np.ndarray:
    """Replay controls ``U: [T, nu]`` from ``x0: [n]`` with native ``mj_step``
    (no ctrl clamping, as the problem's dynamics): ``X: [T+1, n]``."""
    m = unclamped(model)
    d = mujoco.MjData(m)
    x0, U = np.asarray(x0, float), np.asarray(U, float)
    nq, nv = m.nq, m.nv
    d.qpos[:], d.qvel[:] = x0[:nq], x0[nq : nq + nv]
    if m.na:
        d.act[:] = x0[nq + nv :]
    X = [x0]
    for u in U:
        d.ctrl[:] = u
        mujoco.mj_step(m, d)
        X.append(np.concatenate([d.qpos, d.qvel, d.act]))
    return np.asarray(X)


# ------------------------------------------------------------------ DMP task


@dataclasses.dataclass(frozen=True)
class DMPSettings:
    """Static settings of :func:`dmp_task` (the DMP over the actuators; its
    other constants are :class:`pijax.dmp.DMPConfig`'s defaults).

    Attributes:
        n_basis: kernels per actuator.
        init_noise: std of the per-run perturbation of the initial weights
            (which are zero: every control at the middle of its range).
        theta_weight: ``R`` of Table 6.1 on the DMP weights (the controls'
            own cost is already in the model cost's ``r``), >= 0.
    """

    n_basis: int = 10
    init_noise: float = 0.0
    theta_weight: float = 0.0

    def __post_init__(self):
        _validate.integer("n_basis", self.n_basis, low=2)
        for key in ("init_noise", "theta_weight"):
            _validate.finite(key, getattr(self, key), low=0)


def controls_of(model: mujoco.MjModel, y):
    """Controls ``[..., nu]`` of normalised DMP outputs ``y`` (module doc)."""
    bounds = control_bounds(model)
    if bounds is None:
        return y
    lo, hi = (jnp.asarray(b, y.dtype) for b in bounds)
    return jnp.clip(0.5 * (lo + hi) + 0.5 * (hi - lo) * y, lo, hi)


def dmp_task(
    model,
    horizon: int,
    cost: Cost,
    *,
    x0=None,
    settings: DMPSettings = DMPSettings(),
    name: str = "mjcf_dmp",
):
    """An episodic task: one DMP per actuator drives the model (PI2 and co.).

    The DMP (``ijspeert2013`` form, ``y0 = goal = 0``, ``duration = T dt``,
    ``dt = opt.timestep``) outputs the normalised control ``y_i`` of each
    actuator; step ``k`` applies ``u_k = controls_of(y[k + 1])`` (the output
    that step ``k``'s forcing produces) to one ``mjx.step``. The rollout's
    state cost is ``q_k = dt l(x_k, u_k)`` and ``phi = h(x_T)``: the total
    ``sum q + phi`` is :func:`pijax.trajopt.trajectory_cost` of the same
    controls (the DMP weights' own cost ``1/2 R |theta|^2`` comes on top).

    Args:
        model: anything :func:`load` takes.
        horizon: ``T`` steps.
        cost: a :class:`Cost` (its params are fixed into the task).
        x0: ``[n]`` start state (default :func:`initial_state`).
        settings: :class:`DMPSettings`.

    Returns:
        :class:`pijax.dmp_task.DMPTask` with ``D = nu`` blocks; its
        ``metrics`` report the final cost terms and the controls' range.
    """
    from pijax import dmp
    from pijax.dmp_task import DMPTask

    m = model if isinstance(model, mujoco.MjModel) else load(model)
    check(m)
    if not isinstance(settings, DMPSettings):
        raise ValueError(
            f"settings must be a DMPSettings, got {type(settings).__name__}"
        )
    _validate.horizon(horizon)
    dt = float(m.opt.timestep)
    T = int(horizon)
    cfg = dmp.DMPConfig(
        n_dof=m.nu,
        n_basis=settings.n_basis,
        duration=T * dt,
        dt=dt,
        formulation="ijspeert2013",
    )
    step = dynamics(unclamped(m))
    start = jnp.asarray(initial_state(m) if x0 is None else x0, float)
    if start.shape != (n_state(m),):
        raise ValueError(f"x0 must have shape ({n_state(m)},), got {start.shape}")
    params = cost.params

    def simulate(traj):
        U = controls_of(m, traj.y[1:])

        def body(x, tu):
            t, u = tu
            return step(x, u, t, params), x

        ts = jnp.arange(U.shape[0])
        xT, X = jax.lax.scan(body, start.astype(U.dtype), (ts, U))
        return X, xT, U, ts

    def cost_fn(traj):
        X, xT, U, ts = simulate(traj)
        q = dt * jax.vmap(lambda x, u, t: cost.running(x, u, t, params))(X, U, ts)
        return q, cost.terminal(xT, params)

    def metrics_fn(traj):
        X, xT, U, ts = simulate(traj)
        q = dt * jax.vmap(lambda x, u, t: cost.running(x, u, t, params))(X, U, ts)
        return {
            "running_cost": jnp.sum(q),
            "terminal_cost": cost.terminal(xT, params),
            "max_abs_control": jnp.max(jnp.abs(U)),
        }

    zeros = jnp.zeros(m.nu)
    return DMPTask(
        cfg,
        zeros,
        zeros,
        cost_fn,
        jnp.full((m.nu,), settings.theta_weight),
        name=name,
        init_noise=settings.init_noise,
        metrics_fn=metrics_fn,
    )
