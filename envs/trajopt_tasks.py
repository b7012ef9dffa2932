"""Trajectory-optimisation tasks: pendulum and cart-pole swing-up (MJX), unicycle.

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
from pijax.trajopt.problem import NativeModel, Problem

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
    """

    name: str
    problem: Problem
    params: Any
    x0: np.ndarray
    goal: np.ndarray
    state_names: tuple[str, ...]
    control_names: tuple[str, ...]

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
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(ASSETS / f"{name}.xml"))
    model.actuator_ctrllimited[:] = 0
    return model


def mjx_dynamics(mj_model):
    """One ``mjx.step`` as discrete dynamics ``x_next = step(x, u)``.

    The state is ``x = [qpos, qvel, act]``; ``nq == nv`` is required (hinge and
    slide joints) so that ``mjd_transitionFD`` uses the same coordinates.
    """
    from mujoco import mjx

    if mj_model.nq != mj_model.nv:
        raise ValueError("mjx_dynamics needs nq == nv (no free or ball joints)")
    mx = mjx.put_model(mj_model)
    nq, nv = mj_model.nq, mj_model.nv

    def dynamics(x, u, t, params):
        d = mjx.make_data(mx)
        d = d.replace(
            qpos=x[:nq].astype(d.qpos.dtype),
            qvel=x[nq : nq + nv].astype(d.qvel.dtype),
            act=x[nq + nv :].astype(d.act.dtype),
            ctrl=u.astype(d.ctrl.dtype),
        )
        d = mjx.step(mx, d)
        return jnp.concatenate([d.qpos, d.qvel, d.act]).astype(x.dtype)

    return dynamics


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
    ``opt.timestep``, box bounds from ``ctrlrange`` unless ``bounds`` is given,
    and the native model for ``native_fd`` linearisation when ``native``."""
    lower, upper = _bounds(mj_model) if bounds is None else bounds
    return Problem(
        dynamics=mjx_dynamics(mj_model) if dynamics is None else dynamics,
        cost=cost,
        terminal_cost=terminal_cost,
        n_state=mj_model.nq + mj_model.nv + mj_model.na,
        n_control=mj_model.nu,
        horizon=int(horizon),
        dt=float(mj_model.opt.timestep),
        noise=noise,
        discrete=True,
        lower=lower,
        upper=upper,
        native=NativeModel(mj_model) if native else None,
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
