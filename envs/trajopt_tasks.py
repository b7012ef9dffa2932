"""Trajectory-optimisation tasks: pendulum and cart-pole swing-up and the
cart-double-pendulum balance (MJX), unicycle.

Each task is a :class:`TrajOptTask`: a :class:`pijax.trajopt.Problem` plus its
cost-weight ``params`` pytree, start state and goal. The MJX tasks wrap one
``mjx.step`` of a real MJCF model (``envs/assets/*.xml``) as discrete dynamics
on ``x = [qpos, qvel]``, with control bounds from the actuator ``ctrlrange``.
The pendulum also has a pure-JAX twin with exactly the same step
(``dynamics="jax"``), which the derivative-provider tests compare against.
"""

from __future__ import annotations

import dataclasses
import pathlib
from typing import Any

import jax.numpy as jnp
import numpy as np

from pijax import _validate
from pijax.trajopt.problem import Problem

ASSETS = pathlib.Path(__file__).parent / "assets"


@dataclasses.dataclass(frozen=True, eq=False)
class TrajOptTask:
    """A solver-ready task.

    Attributes:
        name: registry name.
        problem: the optimal-control problem (static).
        params: cost / noise weights (pytree of arrays).
        x0: start state ``[n]``.
        goal: goal state ``[n]``.
        state_names: ``n`` labels for plots.
        control_names: ``m`` labels for plots.
        state_guess: the task's initial state trajectory ``[T+1, n]`` for the
            shooting solvers (``fddp``), or None (the roll-out of the initial
            controls).
    """

    name: str
    problem: Problem
    params: Any
    x0: np.ndarray
    goal: np.ndarray
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]
    state_guess: np.ndarray | None = None

    kind = "trajopt"

    def initial_controls(self, dtype=None) -> jnp.ndarray:
        """Zero controls ``[T, m]``."""
        return jnp.zeros((self.problem.horizon, self.problem.n_control), dtype)

    def terminal_error(self, X) -> float:
        """Euclidean distance of ``X[-1]`` from the goal."""
        return float(np.linalg.norm(np.asarray(X[-1]) - self.goal))

    def metrics(self, result) -> dict[str, Any]:
        """The task's numbers of a solution (``result.X [T+1, n]``, ``result.U``):
        terminal error per named state (in its units) and the largest control."""
        X, U = np.asarray(result.X), np.asarray(result.U)
        errors = X[-1] - self.goal
        return {
            "terminal_state_error": self.terminal_error(X),
            "terminal_errors": dict(
                zip(self.state_names, errors.tolist(), strict=True)
            ),
            "terminal_state": X[-1].tolist(),
            "goal": self.goal.tolist(),
            "max_abs_control": float(np.max(np.abs(U))),
        }


def load_model(name: str):
    """Load ``envs/assets/<name>.xml`` with actuator clamping switched off.

    The ``ctrlrange`` stays in the model (it gives the solver's box bounds) but
    MuJoCo / MJX no longer clamp ``ctrl``: a clamp inside the dynamics makes the
    autodiff derivative at the bound half the slope (``jnp.clip`` splits ties)
    while ``mjd_transitionFD`` differentiates one-sided, so the providers would
    disagree exactly where bounded solutions sit. The solver keeps ``u`` inside
    the bounds instead.
    """
    import mujoco  # lazy: the analytic tasks (unicycle, RK4) need no MuJoCo

    model = mujoco.MjModel.from_xml_path(str(ASSETS / f"{name}.xml"))
    model.actuator_ctrllimited[:] = 0
    return model


def mjx_dynamics(mj_model):
    """One ``mjx.step`` as discrete dynamics ``x_next = step(x, u)`` on
    ``x = [qpos, qvel, act]`` (:func:`pijax.mjcf.dynamics`; ``nq == nv``)."""
    from pijax import mjcf  # lazy: the analytic tasks need no MuJoCo

    return mjcf.dynamics(mj_model)


def _bounds(mj_model):
    lo, hi = mj_model.actuator_ctrlrange.T
    return tuple(float(v) for v in lo), tuple(float(v) for v in hi)


def cost_params(**weights) -> dict[str, Any]:
    """Cost / noise weights as arrays of the default float dtype (a params pytree)."""
    return {k: jnp.asarray(v, jnp.result_type(float)) for k, v in weights.items()}


def mjx_problem(
    mj_model,
    cost,
    terminal_cost,
    noise,
    horizon: int,
    *,
    dynamics=None,
    native: bool = True,
    bounds: tuple[tuple[float, ...], tuple[float, ...]] | None = None,
) -> Problem:
    """A discrete :class:`Problem` stepping ``mj_model`` (one ``mjx.step`` unless
    ``dynamics`` is given), state ``[qpos, qvel, act]``, controls ``ctrl``, step
    ``opt.timestep``, box bounds from ``ctrlrange`` unless ``bounds`` is given
    (also where :func:`load_model` switched the clamping off), and the native
    model for ``native_fd`` linearisation when ``native``:
    :func:`pijax.mjcf.problem`."""
    from pijax import mjcf  # lazy: the analytic tasks need no MuJoCo

    return mjcf.problem(
        mj_model,
        horizon,
        cost=(cost, terminal_cost),
        noise=noise,
        dynamics_fn=dynamics,
        native=native,
        bounds=_bounds(mj_model) if bounds is None else bounds,
    )


# ----------------------------------------------------------------------------
# Pendulum swing-up

PEND_M, PEND_L, PEND_G = 1.0, 0.5, 9.81
PEND_I = PEND_M * PEND_L**2 + 1e-4  # matches envs/assets/pendulum.xml


def pendulum_jax_dynamics(dt: float):
    """Pure-JAX step identical to MuJoCo's semi-implicit Euler for the MJCF."""

    def dynamics(x, u, t, params):
        q, qd = x[0], x[1]
        qacc = (u[0] - PEND_M * PEND_G * PEND_L * jnp.sin(q)) / PEND_I
        qd_next = qd + dt * qacc
        return jnp.stack([q + dt * qd_next, qd_next])

    return dynamics


def pendulum(
    horizon: int = 200,
    dynamics: str = "mjx",
    control_weight: float = 0.1,
    velocity_weight: float = 0.01,
    terminal_weight: float = 100.0,
    noise_scale: float = 0.1,
    additive_noise: float = 0.0,
) -> TrajOptTask:
    """Pendulum swing-up from hanging down ``(0, 0)`` to upright ``(pi, 0)``.

    Running cost rate ``1/2 (r u^2 + w_v qd^2)``, terminal cost
    ``1/2 w_T ((q - pi)^2 + 0.1 qd^2)``; noise ``F = [0, (s u + a) / I]^T``
    (control-multiplicative with scale ``s``, additive ``a``).
    """
    _validate.cost_weights(
        control_weight,
        {"noise_scale": noise_scale, "additive_noise": additive_noise},
        velocity_weight=velocity_weight,
        terminal_weight=terminal_weight,
    )
    mj_model = load_model("pendulum")
    dt = float(mj_model.opt.timestep)
    if dynamics not in ("mjx", "jax"):
        raise ValueError(f"unknown pendulum dynamics {dynamics!r}; valid: mjx, jax")

    def cost(x, u, t, p):
        return 0.5 * (p["r"] * u[0] ** 2 + p["w_v"] * x[1] ** 2)

    def terminal_cost(x, p):
        return 0.5 * p["w_T"] * ((x[0] - jnp.pi) ** 2 + 0.1 * x[1] ** 2)

    def noise(x, u, t, p):
        return jnp.stack([jnp.zeros(()), (p["s"] * u[0] + p["a"]) / PEND_I])[:, None]

    params = cost_params(
        r=control_weight,
        w_v=velocity_weight,
        w_T=terminal_weight,
        s=noise_scale,
        a=additive_noise,
    )
    jax_twin = pendulum_jax_dynamics(dt) if dynamics == "jax" else None
    problem = mjx_problem(
        mj_model,
        cost,
        terminal_cost,
        noise,
        horizon,
        dynamics=jax_twin,
        native=dynamics == "mjx",
    )
    return TrajOptTask(
        "pendulum",
        problem,
        params,
        np.zeros(2),
        np.array([np.pi, 0.0]),
        ("angle [rad]", "angular velocity [rad/s]"),
        ("torque [Nm]",),
    )


# ----------------------------------------------------------------------------
# Cart-pole swing-up


def cartpole(
    horizon: int = 200,
    control_weight: float = 0.01,
    state_weight: float = 0.0,
    terminal_weight: float = 100.0,
    noise_scale: float = 0.1,
    additive_noise: float = 0.0,
) -> TrajOptTask:
    """Cart-pole swing-up: ``x = [cart, angle, cart vel, angle vel]`` from rest
    hanging down to ``(0, pi, 0, 0)``; noise on the cart velocity
    ``F = (s u + a) / m_total``.
    """
    _validate.cost_weights(
        control_weight,
        {"noise_scale": noise_scale, "additive_noise": additive_noise},
        state_weight=state_weight,
        terminal_weight=terminal_weight,
    )
    mj_model = load_model("cartpole")
    m_total = float(np.sum(mj_model.body_mass))
    goal = jnp.array([0.0, jnp.pi, 0.0, 0.0])
    w_terminal = jnp.array([1.0, 1.0, 0.1, 0.1])

    def cost(x, u, t, p):
        e = x - goal
        return 0.5 * (p["r"] * u[0] ** 2 + p["w_x"] * e @ e)

    def terminal_cost(x, p):
        e = x - goal
        return 0.5 * p["w_T"] * (w_terminal * e) @ e

    def noise(x, u, t, p):
        z = jnp.zeros(())
        return jnp.stack([z, z, (p["s"] * u[0] + p["a"]) / m_total, z])[:, None]

    params = cost_params(
        r=control_weight,
        w_x=state_weight,
        w_T=terminal_weight,
        s=noise_scale,
        a=additive_noise,
    )
    problem = mjx_problem(mj_model, cost, terminal_cost, noise, horizon)
    return TrajOptTask(
        "cartpole",
        problem,
        params,
        np.zeros(4),
        np.asarray(goal),
        ("cart [m]", "angle [rad]", "cart vel [m/s]", "angle vel [rad/s]"),
        ("force [N]",),
    )


# ----------------------------------------------------------------------------
# Unicycle (crocoddyl's ActionModelUnicycle, for the benchmark)


def unicycle(
    horizon: int = 100,
    state_weight: float = 10.0,
    control_weight: float = 1.0,
    x0: tuple[float, float, float] = (-1.0, -1.0, 1.0),
) -> TrajOptTask:
    """crocoddyl's unicycle: ``x = [x, y, theta]``, ``u = [v, w]``, ``dt = 0.1``.

    Per-step cost ``1/2 (w_x^2 |x|^2 + w_u^2 |u|^2)`` (crocoddyl's discrete cost,
    so the rate is that divided by ``dt``), terminal ``1/2 w_x^2 |x_T|^2``.
    """
    _validate.cost_weights(control_weight, state_weight=state_weight)
    _validate.vector("x0", x0, 3, "state")
    dt = 0.1

    def dynamics(x, u, t, p):
        c, s = jnp.cos(x[2]), jnp.sin(x[2])
        return x + dt * jnp.stack([c * u[0], s * u[0], u[1]])

    def cost(x, u, t, p):
        return 0.5 * (p["w_x"] ** 2 * x @ x + p["w_u"] ** 2 * u @ u) / dt

    def terminal_cost(x, p):
        return 0.5 * p["w_x"] ** 2 * x @ x

    problem = Problem(
        dynamics=dynamics,
        cost=cost,
        terminal_cost=terminal_cost,
        n_state=3,
        n_control=2,
        horizon=int(horizon),
        dt=dt,
        discrete=True,
    )
    return TrajOptTask(
        "unicycle",
        problem,
        cost_params(w_x=state_weight, w_u=control_weight),
        np.asarray(x0, float),
        np.zeros(3),
        ("x", "y", "theta"),
        ("v", "w"),
    )


# ----------------------------------------------------------------------------
# Cart-double-pendulum balance (FDDP's case: unstable over a long horizon)


def _link_inertia_yy(mj_model, body: int) -> float:
    """Rotational inertia of ``body`` about the hinge axis ``y`` at its centre
    of mass (MuJoCo's principal inertia rotated back by ``body_iquat``)."""
    import mujoco  # lazy: the analytic tasks (unicycle, RK4) need no MuJoCo

    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, mj_model.body_iquat[body])
    R = R.reshape(3, 3)
    return float((R @ np.diag(mj_model.body_inertia[body]) @ R.T)[1, 1])


def cart_double_pendulum_qacc(mj_model):
    """``qacc(q: [3], qd: [3], u: [1]) -> [3]`` of ``cart_double_pendulum.xml``
    in pure JAX: Lagrange's equations of the planar cart with two links, with
    the masses, centres of mass, link inertias, link length, joint damping and
    gravity read from the MjModel, ``qacc = M^-1 (tau - bias - b qd)``."""
    cart, l1, l2 = (mj_model.body(n).id for n in ("cart", "link1", "link2"))
    m0 = float(mj_model.body_mass[cart])
    m1, m2 = float(mj_model.body_mass[l1]), float(mj_model.body_mass[l2])
    a1, a2 = float(mj_model.body_ipos[l1][2]), float(mj_model.body_ipos[l2][2])
    length = float(mj_model.body_pos[l2][2])
    i1, i2 = _link_inertia_yy(mj_model, l1), _link_inertia_yy(mj_model, l2)
    damping = jnp.asarray(mj_model.dof_damping, float)
    g = -float(mj_model.opt.gravity[2])

    mc = m1 * a1 + m2 * length
    P = jnp.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]])

    def qacc(q, qd, u):
        # Lagrange's equations in absolute link angles (s, th1, phi = th1 + th2),
        # then in the joint coordinates q = (s, th1, th2): qd_abs = P qd,
        # M = P^T M_abs P, bias = P^T bias_abs.
        th1, phi = q[1], q[1] + q[2]
        w1, wp = qd[1], qd[1] + qd[2]
        c1, s1, cp, sp = jnp.cos(th1), jnp.sin(th1), jnp.cos(phi), jnp.sin(phi)
        c1p, s1p = jnp.cos(th1 - phi), jnp.sin(th1 - phi)
        m12, m13, m23 = mc * c1, m2 * a2 * cp, m2 * length * a2 * c1p
        M = jnp.array([
            [m0 + m1 + m2, m12, m13],
            [m12, m1 * a1**2 + i1 + m2 * length**2, m23],
            [m13, m23, m2 * a2**2 + i2],
        ])  # fmt: skip
        bias = jnp.stack([
            -mc * s1 * w1**2 - m2 * a2 * sp * wp**2,
            m2 * length * a2 * s1p * wp**2 - mc * g * s1,
            -m2 * length * a2 * s1p * w1**2 - m2 * a2 * g * sp,
        ])  # fmt: skip
        tau = jnp.stack([u[0], 0.0 * u[0], 0.0 * u[0]]) - damping * qd
        return jnp.linalg.solve(P.T @ M @ P, tau - P.T @ bias)

    return qacc


def cart_double_pendulum_jax_dynamics(mj_model):
    """Pure-JAX twin of ``cart_double_pendulum.xml``'s step:
    :func:`cart_double_pendulum_qacc` integrated by MuJoCo's classic RK4
    (``mj_RungeKutta``) over ``opt.timestep``. Equal to ``mj_step`` to
    rounding (tests/test_fddp.py)."""
    qacc = cart_double_pendulum_qacc(mj_model)
    dt = float(mj_model.opt.timestep)

    def deriv(x, u):
        return jnp.concatenate([x[3:], qacc(x[:3], x[3:], u)])

    def dynamics(x, u, t, params):
        k1 = deriv(x, u)
        k2 = deriv(x + 0.5 * dt * k1, u)
        k3 = deriv(x + 0.5 * dt * k2, u)
        k4 = deriv(x + dt * k3, u)
        return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)

    return dynamics


def cart_double_pendulum(
    horizon: int = 100,
    dynamics: str = "jax",
    tilt: float = 0.1,
    position_weight: float = 1.0,
    angle_weight: float = 10.0,
    velocity_weight: float = 0.1,
    control_weight: float = 0.01,
    terminal_weight: float = 100.0,
) -> TrajOptTask:
    """Hold a double pendulum on a cart upright (``envs/assets/
    cart_double_pendulum.xml``, RK4, ``dt = 0.02``, ``|force| <= 30``) from
    the first link tilted by ``tilt`` rad, at rest.

    ``x = [cart, angle 1, angle 2 (relative), velocities]``, goal 0. Running
    cost rate ``1/2 (w_x c^2 + w_q (q_1^2 + q_2^2) + w_v |qd|^2 + r u^2)``,
    terminal ``1/2 w_T (|q|^2 + 0.1 |qd|^2)``. From zero controls the roll-out
    falls (single shooting's start); the task's state guess for ``fddp`` is
    the start state held at every node (crocoddyl's usual ``[x0] * (T+1)``).

    ``dynamics="jax"`` (the default) steps the model's pure-JAX twin
    (:func:`cart_double_pendulum_jax_dynamics`: the MJCF's own constants, equal
    to ``mj_step`` to rounding; autodiff derivatives, compiled in seconds);
    ``"mjx"`` one ``mjx.step`` (``mjx_autodiff`` through RK4, whose
    compilation took 252 s on two loaded cores; MuJoCo's finite differences
    refuse RK4). ``load_model("cart_double_pendulum")`` replays a solution
    natively.
    """
    mj_model = load_model("cart_double_pendulum")
    if dynamics not in ("mjx", "jax"):
        raise ValueError(f"unknown cart_double_pendulum dynamics {dynamics!r}; "
                         "valid: mjx, jax")  # fmt: skip

    def cost(x, u, t, p):
        q, qd = x[:3], x[3:]
        return 0.5 * (
            p["w_x"] * q[0] ** 2
            + p["w_q"] * (q[1] ** 2 + q[2] ** 2)
            + p["w_v"] * qd @ qd
            + p["r"] * u[0] ** 2
        )

    def terminal_cost(x, p):
        return 0.5 * p["w_T"] * (x[:3] @ x[:3] + 0.1 * x[3:] @ x[3:])

    params = cost_params(
        w_x=position_weight,
        w_q=angle_weight,
        w_v=velocity_weight,
        r=control_weight,
        w_T=terminal_weight,
    )
    twin = cart_double_pendulum_jax_dynamics(mj_model) if dynamics == "jax" else None
    problem = mjx_problem(
        mj_model, cost, terminal_cost, None, horizon, dynamics=twin, native=twin is None
    )
    x0 = np.array([0.0, float(tilt), 0.0, 0.0, 0.0, 0.0])
    return TrajOptTask(
        "cart_double_pendulum",
        problem,
        params,
        x0,
        np.zeros(6),
        (
            "cart [m]",
            "angle 1 [rad]",
            "angle 2 [rad]",
            "cart vel [m/s]",
            "angle 1 vel [rad/s]",
            "angle 2 vel [rad/s]",
        ),  # fmt: skip
        ("force [N]",),
        state_guess=np.tile(x0, (int(horizon) + 1, 1)),
    )
