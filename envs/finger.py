"""The tendon-driven index finger of thesis chapter 8: MJCF model and iLQG tasks.

Model (thesis 8.3, data and sources in ``shared/reference/index_finger.md``):
three hinge joints (MCP, PIP, DIP; flexion positive) on uniform-rod bones with
the thesis's masses and lengths, joint damping, physiological joint ranges and
no gravity by default. Seven active tendons (FDP, FDS, EI, EC, LUM, RI, UI) are
MuJoCo *fixed* tendons whose joint coefficients are minus the moment arms, so
that a tendon's length ``L = -sum_j r_ij q_j`` shortens when a flexor
(``r > 0``) flexes. Each tendon has one actuator with first-order dynamics
``dF/dt = -(F - u) / tau`` (thesis eq. 8.10, MuJoCo ``dyntype="filter"``) and
gain ``-F_max``: with the non-negative command ``u`` in ``[0, 1]`` (a fraction
of the tendon's maximal force) MuJoCo's actuator force is ``-F_max act <= 0``,
i.e. a pull that shortens the tendon, and the joint torques are
``tau = M F`` with ``M = [r_ij]`` (eq. 8.9) and tension ``F = F_max act``.

The MJX state is ``x = [qpos (3), qvel (3), act (7)]`` (13-dim, thesis 8.3).

Tasks (thesis 8.4): ``finger_flex`` from ``(0, 0, pi/10)`` to
``(0, pi/2, pi/12)`` in 400 ms and ``finger_tap`` from ``(5pi/6, pi/2, pi/10)``
to ``(7pi/6, pi/4, pi/12)`` in 300 ms, with a terminal posture cost plus a
control cost and no desired trajectory, and (not in the thesis) a barrier on
the angles past the joint ranges, which MuJoCo's soft limits alone do not hold
at this time step (:func:`finger`). The thesis's first tapping angle is the
proximal link's absolute orientation; the MCP joint angle is that minus ``pi``
(so tapping swings the MCP from -30 to +30 deg).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from pijax.envs.trajopt_tasks import ASSETS, TrajOptTask, cost_params, mjx_problem

from pijax import _validate

JOINTS = ("MCP", "PIP", "DIP")
TENDONS = ("FDP", "FDS", "EI", "EC", "LUM", "RI", "UI")
FLEXORS = ("FDP", "FDS")
EXTENSORS = ("EI", "EC")

# Moment arms [mm], flexion positive, rows MCP / PIP / DIP (index_finger.md).
MOMENT_ARMS_MM = {
    "A": (  # An et al. 1983, as tabulated by Valero-Cuevas et al. 1998
        (12.00, 13.20, -7.77, -7.77, 7.00, 2.00, 4.00),
        (6.50, 5.85, -1.375, -1.375, -2.14, 0.0, -2.14),
        (3.64, 0.0, -0.75, -0.75, -0.41, 0.0, -0.41),
    ),
    "B": (  # Valero-Cuevas, Zajac & Burgar 1998 (adjusted)
        (9.00, 9.90, -9.32, -9.32, 7.00, 2.00, 4.00),
        (5.07, 4.563, -2.15, -2.15, -2.40, 0.0, -2.40),
        (3.64, 0.0, -0.5625, -0.5625, -1.65, 0.0, -1.65),
    ),
}
# Maximal tendon forces [N] (PCSA x 35 N/cm^2, index_finger.md).
MAX_FORCES = {
    "A": (143.5, 127.8, 39.2, 48.7, 12.6, 145.6, 56.0),
    "B": (143.5, 255.5, 27.4, 107.0, 25.2, 145.6, 151.2),
}
MASSES = (0.05, 0.04, 0.03)  # kg, proximal / middle / distal (thesis 8.3)
LENGTHS = (0.0508, 0.0254, 0.01905)  # m
# Joint ranges [deg]. MCP allows 45 deg hyperextension (the tapping start is
# -30 deg); PIP reaches 100 deg (the flexing target sits at 90 deg).
JOINT_RANGES_DEG = ((-45.0, 90.0), (0.0, 100.0), (0.0, 90.0))
TAU = 0.04  # s, eq. 8.10
DAMPING = 0.005  # N m s / rad (measured 0.002-0.003, MyoHand 0.05)
TIMESTEP = 0.005  # s

# (start, target) joint angles [rad]; first angle as printed (thesis 8.4).
POSTURES = {
    "flex": ((0.0, 0.0, np.pi / 10), (0.0, np.pi / 2, np.pi / 12), 0.4, 0.0),
    "tap": (
        (5 * np.pi / 6, np.pi / 2, np.pi / 10),
        (7 * np.pi / 6, np.pi / 4, np.pi / 12),
        0.3,
        np.pi,  # first angle = absolute orientation = MCP angle + pi
    ),
}


def joint_ranges(limited: bool = True):
    """``(lower [3], upper [3])`` joint ranges [rad]; +-inf without limits."""
    r = np.radians(np.asarray(JOINT_RANGES_DEG))
    if not limited:
        r = np.array([[-np.inf, np.inf]] * len(JOINTS))
    return r[:, 0], r[:, 1]


def limit_excess(q, lower, upper):
    """Angles beyond the ranges ``[..., 3]``: ``q - upper`` above, ``q - lower``
    below, 0 inside (works on NumPy and JAX arrays)."""
    return q - jnp.clip(q, lower, upper)


def moment_arm_matrix(spec: Any = "A", max_forces: Any = None):
    """``(M [3, 7] in metres, flexion positive; F_max [7] in N, name)``.

    Args:
        spec: ``"A"`` (An et al. 1983), ``"B"`` (Valero-Cuevas et al. 1998), or
            any 3x7 nested sequence of moment arms in millimetres.
        max_forces: 7 maximal forces [N]; default model A's for a custom matrix.

    Raises:
        ValueError: unknown name, wrong shape, or a tendon crossing no joint.
    """
    if isinstance(spec, str):
        if spec not in MOMENT_ARMS_MM:
            raise ValueError(
                f"unknown moment_arms {spec!r}; valid: A, B or a 3x7 matrix [mm]"
            )
        name, mm = spec, np.asarray(MOMENT_ARMS_MM[spec], float)
        fmax = MAX_FORCES[spec]
    else:
        name, mm, fmax = "custom", np.asarray(spec, float), MAX_FORCES["A"]
    if max_forces is not None:
        fmax = max_forces
    fmax = np.asarray(fmax, float)
    if mm.shape != (3, 7):
        raise ValueError(f"moment_arms must be 3x7 (joints x tendons), got {mm.shape}")
    if fmax.shape != (7,) or np.any(fmax <= 0):
        raise ValueError("max_forces must be 7 positive forces [N]")
    if np.any(np.all(mm == 0, axis=0)):
        raise ValueError("every tendon must cross at least one joint")
    return mm * 1e-3, fmax, name


def finger_xml(
    moment_arms: Any = "A",
    max_forces: Any = None,
    gravity: bool = False,
    joint_limits: bool = True,
    damping: float = DAMPING,
    tau: float = TAU,
    timestep: float = TIMESTEP,
) -> str:
    """The MJCF text of the finger (see the module docstring for conventions)."""
    M, fmax, name = moment_arm_matrix(moment_arms, max_forces)
    g = "0 0 -9.81" if gravity else "0 0 0"
    bodies = ""
    close = ""
    for j, (joint, m, length, (lo, hi)) in enumerate(
        zip(JOINTS, MASSES, LENGTHS, JOINT_RANGES_DEG, strict=True)
    ):
        bone = ("proximal", "middle", "distal")[j]
        pos = "0 0 0" if j == 0 else f"{LENGTHS[j - 1]:.6g} 0 0"
        i_t = m * length**2 / 12.0  # uniform rod about its centre
        limited = "true" if joint_limits else "false"
        ind = "  " * (j + 2)
        bodies += (
            f'{ind}<body name="{bone}" pos="{pos}">\n'
            f'{ind}  <joint name="{joint}" type="hinge" axis="0 1 0" '
            f'limited="{limited}" range="{lo:g} {hi:g}" damping="{damping:g}"/>\n'
            f'{ind}  <inertial pos="{length / 2:.6g} 0 0" mass="{m:g}" '
            f'diaginertia="{1e-3 * i_t:.6g} {i_t:.6g} {i_t:.6g}"/>\n'
            f'{ind}  <geom type="capsule" fromto="0 0 0 {length:.6g} 0 0" '
            f'size="0.004" mass="0"/>\n'
        )
        close = f"{ind}</body>\n" + close
    tendons = ""
    actuators = ""
    for i, tendon in enumerate(TENDONS):
        coefs = "".join(
            f'\n      <joint joint="{joint}" coef="{-M[j, i]:.6g}"/>'
            for j, joint in enumerate(JOINTS)
            if M[j, i] != 0
        )
        tendons += f'    <fixed name="{tendon}">{coefs}\n    </fixed>\n'
        actuators += (
            f'    <general name="{tendon}" tendon="{tendon}" dyntype="filter" '
            f'dynprm="{tau:g}" gaintype="fixed" gainprm="{-fmax[i]:g}" '
            'biastype="none" ctrllimited="true" ctrlrange="0 1"/>\n'
        )
    return (
        f'<mujoco model="index_finger_{name}">\n'
        "  <!-- generated by envs/finger.py: finger_xml(); do not edit -->\n"
        '  <compiler angle="degree" autolimits="true"/>\n'
        f'  <option timestep="{timestep:g}" gravity="{g}" integrator="Euler">\n'
        '    <flag contact="disable"/>\n'
        "  </option>\n"
        "  <worldbody>\n"
        '    <body name="metacarpal">\n'
        '      <geom type="sphere" size="0.005" contype="0" conaffinity="0" '
        'mass="0"/>\n'
        f"{bodies}{close}"
        "    </body>\n"
        "  </worldbody>\n"
        "  <tendon>\n"
        f"{tendons}"
        "  </tendon>\n"
        "  <actuator>\n"
        f"{actuators}"
        "  </actuator>\n"
        "</mujoco>\n"
    )


def load_finger(**kw):
    """Compile :func:`finger_xml` into an ``MjModel`` with ctrl clamping off.

    As in :func:`pijax.envs.trajopt_tasks.load_model`: ``ctrlrange`` stays (it gives
    the solver's non-negative box) but MJX does not clamp, the solver does.
    """
    model = mujoco.MjModel.from_xml_string(finger_xml(**kw))
    model.actuator_ctrllimited[:] = 0
    return model


@dataclasses.dataclass(frozen=True, eq=False)
class FingerTask(TrajOptTask):
    """A finger task: :class:`TrajOptTask` plus the tendon geometry.

    Attributes:
        moment_arms: ``M [3, 7]`` in metres, flexion positive (eq. 8.9).
        max_forces: ``F_max [7]`` in N.
        model_name: ``"A"``, ``"B"`` or ``"custom"``.
        first_angle_offset: thesis first angle minus the MCP joint angle.
        mj_model: the native ``MjModel``.
    """

    moment_arms: np.ndarray = None
    max_forces: np.ndarray = None
    model_name: str = "A"
    first_angle_offset: float = 0.0
    mj_model: Any = None

    def joint_errors(self, X) -> np.ndarray:
        """Terminal posture error ``q_T - q*`` per joint [rad]: ``[3]``."""
        return np.asarray(X[-1][:3]) - self.goal[:3]

    def terminal_error(self, X) -> float:
        """Euclidean terminal posture error [rad] (velocities and tensions aside)."""
        return float(np.linalg.norm(self.joint_errors(X)))

    def metrics(self, result) -> dict:
        """Finger numbers for the runner's ``task_metrics``."""
        X, U = np.asarray(result.X), np.asarray(result.U)
        F = self.tensions(X)
        dt = self.problem.dt
        by_tendon = lambda v: dict(zip(TENDONS, np.asarray(v).tolist(), strict=True))
        return super().metrics(result) | {
            "moment_arms": self.model_name,
            "joint_errors_rad": dict(
                zip(JOINTS, self.joint_errors(X).tolist(), strict=True)
            ),
            "min_control": float(U.min()),
            "limit_excess_deg": dict(
                zip(JOINTS, self.limit_excess_deg(X).tolist(), strict=True)
            ),
            "peak_tension_N": by_tendon(F.max(axis=0)),
            "min_tension_N": by_tendon(F.min(axis=0)),
            "peak_tension_time_s": by_tendon(F.argmax(axis=0) * dt),
            "final_excursion_mm": by_tendon(1e3 * self.excursions(X)[-1]),
        }

    def limit_excess_deg(self, X) -> np.ndarray:
        """Largest angle beyond each joint's range over ``X`` [deg] ``[3]`` (0:
        the range is kept)."""
        lo, hi = joint_ranges()
        e = np.asarray(limit_excess(np.asarray(X)[:, :3], lo, hi))
        return np.degrees(np.abs(e).max(axis=0))

    def tensions(self, X) -> np.ndarray:
        """Tendon tensions ``F = F_max act`` [N]: ``[..., 7]``."""
        return np.asarray(X)[..., 6:] * self.max_forces

    def torques(self, X) -> np.ndarray:
        """Joint torques ``M F`` [N m] (eq. 8.9): ``[..., 3]``."""
        return self.tensions(X) @ self.moment_arms.T

    def excursions(self, X) -> np.ndarray:
        """Tendon length changes from the start ``-M^T (q - q_0)`` [m]: ``[..., 7]``.

        Negative = the tendon shortens (moves inwards).
        """
        q = np.asarray(X)[..., :3]
        return -(q - q[..., :1, :]) @ self.moment_arms


def finger(
    movement: str = "flex",
    moment_arms: str | Sequence[Sequence[float]] = "A",
    max_forces: Sequence[float] | None = None,
    gravity: bool = False,
    joint_limits: bool = True,
    damping: float = DAMPING,
    tau: float = TAU,
    timestep: float = TIMESTEP,
    duration: float | None = None,
    control_weight: float = 1.0,
    terminal_weight: float = 1000.0,
    terminal_velocity_weight: float = 1.0,
    limit_weight: float = 1000.0,
    noise_scale: float = 0.1,
    additive_noise: float = 0.0,
) -> FingerTask:
    """Build the flexing or tapping task (thesis 8.4) on one MJX step.

    Cost (no desired trajectory): running ``1/2 r |u|^2`` with ``u`` the
    normalised tendon commands, terminal ``1/2 w_T |q_T - q*|^2 +
    1/2 w_v |qd_T|^2``; with ``joint_limits``, at every state (terminal too)
    also ``1/2 w_L |e(q)|^2``, ``e`` the angles beyond the joint ranges (0
    inside; crocoddyl's quadratic-barrier activation of a state residual).
    MuJoCo's limits alone do not hold here: at dt = 5 ms one step of a large
    tendon force (bone inertias ~1e-6 kg m^2) carries a joint far past its
    range before the soft limit acts (model A, both flexors at full command
    for 0.4 s: DIP 733 deg, 155 deg even with solimp 0.9999 and solref 0.01),
    and without the barrier the optimal flexing leans on the limit (MCP 109.5
    deg against its 90). Noise: motor noise in the commands,
    ``u + (s u + a) xi`` per step, i.e. noise columns ``dt / tau (s u + a)``
    on the activations (``F = sqrt(dt) / tau diag(s u + a)``).

    Args:
        movement: ``"flex"`` or ``"tap"``.
        moment_arms: ``"A"``, ``"B"`` or a 3x7 matrix [mm].
        max_forces: optional 7 maximal forces [N].
        gravity: gravity along -z (off in the thesis's planar model).
        joint_limits: physiological joint ranges (MJX's constraint solver).
        damping, tau, timestep: joint damping, eq. 8.10 time constant, dt.
        duration: movement time [s]; default the thesis's (0.4 / 0.3 s).
        control_weight, terminal_weight, terminal_velocity_weight: r, w_T, w_v.
        limit_weight: w_L of the joint-range barrier (used with
            ``joint_limits``; 0 turns it off).
        noise_scale, additive_noise: s and a of the motor noise.
    """
    if movement not in POSTURES:
        raise ValueError(f"unknown finger movement {movement!r}; valid: flex, tap")
    start, target, thesis_duration, offset = POSTURES[movement]
    duration = thesis_duration if duration is None else float(duration)
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be finite and > 0, got {duration}")
    _validate.cost_weights(
        control_weight,
        {"noise_scale": noise_scale, "additive_noise": additive_noise},
        terminal_weight=terminal_weight,
        terminal_velocity_weight=terminal_velocity_weight,
        limit_weight=limit_weight,
    )
    if not (timestep > 0 and tau > 0):
        raise ValueError(f"timestep and tau must be > 0, got {timestep}, {tau}")
    if not limit_weight >= 0:
        raise ValueError(f"limit_weight must be >= 0, got {limit_weight}")
    mj_model = load_finger(
        moment_arms=moment_arms,
        max_forces=max_forces,
        gravity=gravity,
        joint_limits=joint_limits,
        damping=damping,
        tau=tau,
        timestep=timestep,
    )
    M, fmax, name = moment_arm_matrix(moment_arms, max_forces)
    dt = float(mj_model.opt.timestep)
    horizon = max(1, int(round(duration / dt)))
    q0 = np.asarray(start) - np.array([offset, 0.0, 0.0])
    qT = np.asarray(target) - np.array([offset, 0.0, 0.0])
    x0 = np.concatenate([q0, np.zeros(3 + 7)])
    goal = np.concatenate([qT, np.zeros(3 + 7)])
    q_goal = jnp.asarray(qT)
    c = np.sqrt(dt) / tau

    lo, hi = joint_ranges(joint_limits)

    def barrier(x, p):  # 1/2 w_L |e(q)|^2, e: the angles beyond the ranges
        e = limit_excess(x[:3], lo, hi)
        return 0.5 * p["w_L"] * e @ e

    def cost(x, u, t, p):
        return 0.5 * p["r"] * u @ u + barrier(x, p)

    def terminal_cost(x, p):
        e = x[:3] - q_goal
        posture = 0.5 * (p["w_T"] * e @ e + p["w_v"] * x[3:6] @ x[3:6])
        return posture + barrier(x, p)

    def noise(x, u, t, p):
        return jnp.zeros((13, 7), x.dtype).at[6:].set(c * jnp.diag(p["s"] * u + p["a"]))

    params = cost_params(
        r=control_weight,
        w_T=terminal_weight,
        w_v=terminal_velocity_weight,
        w_L=limit_weight,
        s=noise_scale,
        a=additive_noise,
    )
    # bounds in units of each tendon's maximal force: tendons only pull
    problem = mjx_problem(
        mj_model, cost, terminal_cost, noise, horizon, bounds=((0.0,) * 7, (1.0,) * 7)
    )
    state_names = tuple(f"{j} [rad]" for j in JOINTS)
    state_names += tuple(f"{j} vel [rad/s]" for j in JOINTS)
    state_names += tuple(f"{t} act" for t in TENDONS)
    return FingerTask(
        name=f"finger_{movement}",
        problem=problem,
        params=params,
        x0=x0,
        goal=goal,
        state_names=state_names,
        control_names=tuple(f"u {t}" for t in TENDONS),
        moment_arms=M,
        max_forces=fmax,
        model_name=name,
        first_angle_offset=offset,
        mj_model=mj_model,
    )


def finger_flex(**kw) -> FingerTask:
    """Flexing: ``(0, 0, pi/10) -> (0, pi/2, pi/12)`` in 400 ms (thesis 8.4.1)."""
    return finger("flex", **kw)


def finger_tap(**kw) -> FingerTask:
    """Tapping: ``(5pi/6, pi/2, pi/10) -> (7pi/6, pi/4, pi/12)`` in 300 ms (8.4.2)."""
    return finger("tap", **kw)


def write_asset(path=ASSETS / "finger.xml") -> None:
    """Write model A's MJCF (the default) to ``envs/assets/finger.xml``."""
    path.write_text(finger_xml())


# ----------------------------------------------------------------------------
# Closed loop under motor noise


def noisy_rollouts(task: FingerTask, X, U, K, key, n: int = 100, feedback=True):
    """``n`` rollouts of ``u = U + K (x - X)`` (or open-loop ``U``) under motor noise.

    The command sent to each tendon is ``clip(u + (s u + a) xi, 0, 1)`` with
    ``xi ~ N(0, I)`` per step (the task's noise model, ``params["s"]`` and
    ``params["a"]``; the same columns iLQG plans with). Rollouts are batched
    with ``vmap`` over keys.

    Args:
        task: a finger task.
        X: nominal states ``[T+1, 13]``; U: nominal controls ``[T, 7]``;
        K: feedback gains ``[T, 7, 13]``.
        key: PRNG key.
        n: number of rollouts.
        feedback: use the gains (closed loop) or not (open loop).

    Returns:
        ``(Xs [n, T+1, 13], Us [n, T, 7])``: states and applied commands.
    """
    problem, params = task.problem, task.params
    lower, upper = problem.bounds(X.dtype)
    gain = jnp.asarray(feedback, X.dtype)  # traced: one compile for both modes

    def one(k):
        xi = jax.random.normal(k, U.shape, X.dtype)

        def body(x, inp):
            t, xb, ub, Kt, e = inp
            u = jnp.clip(ub + gain * Kt @ (x - xb), lower, upper)
            u = jnp.clip(u + (params["s"] * u + params["a"]) * e, lower, upper)
            x_next = problem.dynamics(x, u, t, params)
            return x_next, (x_next, u)

        ts = jnp.arange(U.shape[0])
        _, (Xn, Un) = jax.lax.scan(body, X[0], (ts, X[:-1], U, K, xi))
        return jnp.concatenate([X[:1], Xn]), Un

    return jax.vmap(one)(jax.random.split(key, n))


def closed_loop_study(task: FingerTask, result, key, n: int = 100) -> dict:
    """Terminal posture errors of closed- vs open-loop noisy rollouts.

    Both use the same noise draws (common random numbers).

    Returns:
        ``{"closed_loop": stats, "open_loop": stats}`` with, per mode, the
        ``errors [n]`` (Euclidean, rad), ``joint_rms [3]``, ``mean``, ``std``,
        ``median``, ``p95``, ``max`` and ``min_control`` of the applied commands.
    """
    X, U, K = result.X, result.U, result.K
    run = jax.jit(noisy_rollouts, static_argnums=(0, 5))
    out = {}
    for name, fb in (("closed_loop", True), ("open_loop", False)):
        Xs, Us = jax.block_until_ready(run(task, X, U, K, key, n, fb))
        e = np.asarray(Xs[:, -1, :3]) - task.goal[:3]
        err = np.linalg.norm(e, axis=1)
        out[name] = {
            "errors": err,
            "joint_rms": np.sqrt(np.mean(e**2, axis=0)),
            "mean": float(err.mean()),
            "std": float(err.std()),
            "median": float(np.median(err)),
            "p95": float(np.percentile(err, 95)),
            "max": float(err.max()),
            "min_control": float(np.min(Us)),
        }
    return out
