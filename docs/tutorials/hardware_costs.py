# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Costs from outside JAX: an episodic learner on "hardware"
#
# On a robot the rollouts run outside JAX and come back as one measured cost
# each. The learners that need only each rollout's total (PI^BB, CMA-ES,
# PoWER, FD, REINFORCE, eNAC, and PI2 / PI2-CMA on total cost: every cost
# charged at the final step) learn from them through
# `pijax.tell_costs(learner, state, samples, costs, params)`:
#
# 1. `state, samples = learner.ask(state, params)` (JAX);
# 2. run `samples.parameters()` (`[K, N, D, B]`: the DMP weights of each
#    rollout at each step) on the system and measure `costs: [K]` (anything);
# 3. `state, info = pijax.tell_costs(learner, state, samples, costs, params)`.
#
# `costs` is each rollout's state and terminal cost; the learner adds the
# control cost `1/2 sum_t theta_t^T R theta_t` from the task's
# `control_weight` (zero here: the measured cost is all the cost).

# %%
import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

import pijax

jax.config.update("jax_enable_x64", True)

# %% [markdown]
# ## The task and the "robot"
#
# Two DMPs (0.5 s, 10 basis functions each) give the reference motion; the
# "robot" is NumPy: two joints that follow the reference through a
# first-order lag of 30 ms, with position sensors of 1 mm noise (a fixed
# seed). Its cost: the measured distance to a via-point at 200 ms, squared,
# plus the measured final distance to the goal. JAX never sees the plant.

# %%
VIA_STEP, VIA, GOAL = 20, np.array([0.6, 0.3]), np.array([1.0, 1.0])
cfg = pijax.DMPConfig(n_dof=2, n_basis=10, duration=0.5, dt=0.01)


def model_cost(traj):
    """The same cost on the DMP's own motion (for the task's bookkeeping)."""
    q = (
        jnp.zeros(cfg.n_steps)
        .at[VIA_STEP]
        .add(1e3 * jnp.sum((traj.y[VIA_STEP] - VIA) ** 2))
    )
    return q, 1e3 * jnp.sum((traj.y[-1] - GOAL) ** 2)


task = pijax.DMPTask(cfg, [0.0, 0.0], GOAL, model_cost, control_weight=[0.0, 0.0])
reference = jax.jit(jax.vmap(lambda th: task.trajectory(th).y))  # [K, N+1, D]
sensor = np.random.default_rng(0)


def robot(theta_t: np.ndarray) -> np.ndarray:
    """Run ``theta_t: [K, N, D, B]`` on the plant and measure ``[K]`` costs."""
    y_ref = np.asarray(reference(theta_t))
    y = np.empty_like(y_ref)
    y[:, 0] = y_ref[:, 0]
    for i in range(1, y.shape[1]):  # first-order lag, explicit Euler
        y[:, i] = y[:, i - 1] + cfg.dt / 0.03 * (y_ref[:, i - 1] - y[:, i - 1])
    y = y + sensor.normal(0.0, 1e-3, y.shape)
    via = np.sum((y[:, VIA_STEP] - VIA) ** 2, axis=-1)
    return 1e3 * (via + np.sum((y[:, -1] - GOAL) ** 2, axis=-1))


def measured(theta: np.ndarray) -> float:
    """The measured cost of the motion of ``theta: [D, B]`` (no exploration)."""
    return float(robot(np.broadcast_to(theta, (1, cfg.n_steps) + theta.shape))[0])


theta0 = np.asarray(task.theta_min_jerk)
print(f"measured cost of the minimum-jerk motion: {measured(theta0):.3g}")

# %% [markdown]
# ## The exploration, by one rule
#
# `noise` is in the units of `theta` (forcing units, about 1e4 here): one
# std moves each DOF's via-point position by the minimum-jerk motion's error
# there, from the DMP model's sensitivity (no robot run needed).

# %%
jac = jax.jacobian(lambda th: task.trajectory(th).y[VIA_STEP])(theta0)
sensitivity = np.linalg.norm(np.asarray(jac)[[0, 1], [0, 1]], axis=-1)
error = np.abs(np.asarray(task.trajectory(theta0).y[VIA_STEP]) - VIA)
NOISE = error / sensitivity
print("noise per DOF:", NOISE.round(1))

# %% [markdown]
# ## The loop: ask in JAX, run on the robot, tell the costs
#
# `ask` and `tell_costs` are jitted once; the robot is plain Python.

# %%
UPDATES = 40


def learn_on_robot(name: str, seed: int = 0) -> list[float]:
    """Measured cost of the mean motion after each update of ``name``."""
    learner = pijax.make_learner(name, task)
    params = pijax.default_params(name, task, noise=NOISE)
    state = learner.init(jax.random.PRNGKey(seed), theta0, params)
    ask = jax.jit(learner.ask)
    tell = jax.jit(lambda s, smp, c: pijax.tell_costs(learner, s, smp, c, params))
    curve = []
    for _ in range(UPDATES):
        state, samples = ask(state, params)
        costs = robot(np.asarray(samples.parameters()))  # outside JAX
        state, _ = tell(state, samples, costs)
        curve.append(measured(np.asarray(state.theta)))
    return curve


curves = {name: learn_on_robot(name) for name in ("pibb", "cmaes", "pi2", "power")}
for name, curve in curves.items():
    print(f"{name:6s} {measured(theta0):8.3g} -> {curve[-1]:8.3g}")

# %% [markdown]
# A learner that needs per-step costs says so in one line:

# %%
gpomdp = pijax.make_learner("gpomdp", task)
params = pijax.default_params("gpomdp", task, noise=NOISE)
state, samples = gpomdp.ask(gpomdp.init(jax.random.PRNGKey(0), theta0, params), params)
try:
    pijax.tell_costs(
        gpomdp, state, samples, robot(np.asarray(samples.parameters())), params
    )
except ValueError as err:
    print(err)

# %%
fig, ax = plt.subplots(figsize=(6, 4))
for name, curve in curves.items():
    ax.plot(np.arange(1, UPDATES + 1), curve, label=name)
ax.axhline(measured(theta0), color="k", lw=0.8, label="minimum jerk")
ax.set(xlabel="update", ylabel="measured cost of the mean motion", yscale="log")
ax.set_title("Learning from costs measured outside JAX")
ax.legend()
fig.tight_layout()
