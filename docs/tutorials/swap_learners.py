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
# # Swap learners by name
#
# A custom 2-DOF via-point task built from DMPs, learned with PI2, then with
# every other learner of pijax by changing one name:
# `pijax.make_learner(name, task)` and `pijax.default_params(name, task)`.
# Small budgets (60 updates, a few seconds per learner on a laptop core).

# %%
import time

import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

import pijax

jax.config.update("jax_enable_x64", True)

# %% [markdown]
# ## The task
#
# Two DOF move from 0 to 1 in 0.5 s (50 steps of 10 ms, 10 basis functions
# each). The cost of step `i` is charged on `y[i]` (time `i dt`): a via-point
# `(0.6, 0.3)` at step 20 (200 ms) and small forcing terms; the control cost
# `1/2 R theta^T theta` is the learner's, from `control_weight`.

# %%
VIA_STEP, VIA = 20, jnp.array([0.6, 0.3])


def cost(traj):
    """``(q [N], phi [])`` of one noiseless DMP trajectory."""
    q = 1e-9 * jnp.sum(traj.f**2, axis=-1)
    q = q.at[VIA_STEP].add(1e3 * jnp.sum((traj.y[VIA_STEP] - VIA) ** 2))
    return q, jnp.zeros(())


cfg = pijax.DMPConfig(n_dof=2, n_basis=10, duration=0.5, dt=0.01)
task = pijax.DMPTask(cfg, [0.0, 0.0], [1.0, 1.0], cost, control_weight=[1e-10] * 2)
theta0 = task.theta_min_jerk  # the minimum-jerk motion's DMP weights, [2, 10]
J0 = float(pijax.noiseless_cost(task, theta0))
print(f"cost of the minimum-jerk motion: {J0:.3g}")

# %% [markdown]
# ## The settings in the task's units, by one rule each
#
# Three settings are in the task's own units and have no meaningful library
# default (the thesis tuned them per task and learner): the exploration std
# `noise` (units of `theta`, forcing units: about 1e4 here), the gradient
# learners' `lr` and PoWER's temperature `lam` (cost units). We fix each by
# one rule, for every learner, before any run:
#
# * `noise`: one std moves each DOF's via-point position by the minimum-jerk
#   motion's error there, `|y_via - via| / |d y_via / d theta|`;
# * `lr`: the first step is a tenth of a std when the cost changes by its own
#   size `J0` over one std. The plain gradient is then `J0 / noise`, so
#   `lr = 0.1 mean(noise^2) / J0`; eNAC's direction is the natural gradient,
#   `noise^2` times the plain one, so for eNAC `lr = 0.1 / J0`;
# * `lam = 0.1 J0`;
# * and one run setting: PI2 anneals its noise over `updates`, the run's
#   length.
#
# Everything else is the library's default.

# %%
jac = jax.jacobian(lambda th: task.trajectory(th).y[VIA_STEP])(theta0)  # [D, D, B]
sensitivity = jnp.linalg.norm(jac[jnp.arange(2), jnp.arange(2)], axis=-1)  # [D]
error = jnp.abs(task.trajectory(theta0).y[VIA_STEP] - VIA)
NOISE = np.asarray(error / sensitivity)
UPDATES = 60
UNITS = {"noise": NOISE, "lr": 0.1 * np.mean(NOISE**2) / J0, "lam": 0.1 * J0}
UNITS["updates"] = UPDATES
print("noise per DOF:", NOISE.round(1), " lr:", f"{UNITS['lr']:.3g}")


def params_for(name):
    """The library's defaults, with the task-unit settings this learner has."""
    units = dict(UNITS, lr=0.1 / J0) if name == "enac" else UNITS
    mine = {k: v for k, v in units.items() if k in pijax.LEARNERS[name].overrides()}
    return pijax.default_params(name, task, **mine)


# %% [markdown]
# ## PI2
#
# `make_run` scans `UPDATES` updates (ask, batched rollouts, tell); `jit`
# compiles the whole run once.

# %%
key = jax.random.PRNGKey(0)


def learn(name):
    """``(rollouts [U], eval_cost [U], theta [D, B])`` of one run of ``name``."""
    learner = pijax.make_learner(name, task)
    params = params_for(name)
    state = learner.init(key, theta0, params)
    state, info = jax.jit(pijax.make_run(learner, task, UPDATES))(state, params)
    rollouts = learner.n_new_rollouts * np.arange(1, UPDATES + 1)
    return rollouts, np.asarray(info.eval_cost), state.theta


start = time.perf_counter()
curves = {"pi2": learn("pi2")}
took = {"pi2": time.perf_counter() - start}
x, y, theta_pi2 = curves["pi2"]
print(f"pi2: cost {J0:.3g} -> {y[-1]:.3g} after {x[-1]} rollouts")

# %% [markdown]
# ## Every learner, by name
#
# The same loop for all learners of `pijax.LEARNERS`. Expect the PI2 family
# and the black-box learners to fall within the budget; how far the gradient
# learners get depends on `lr`, which the thesis tuned per learner (ours is
# the one rule above).

# %%
for name in pijax.LEARNERS:
    if name not in curves:
        start = time.perf_counter()
        curves[name] = learn(name)
        took[name] = time.perf_counter() - start
    final = curves[name][1][-1]
    print(f"{name:12s} {J0:9.3g} -> {final:9.3g}  ({took[name]:.1f} s, compiling)")

# %%
fig, ax = plt.subplots(figsize=(7, 4.5))
for name, (x, y, _) in curves.items():
    ax.plot(x, y, label=name, lw=1.5, ls="-" if name.startswith("pi") else "--")
ax.axhline(J0, color="k", lw=0.8, label="minimum jerk")
ax.set(xlabel="rollouts", ylabel="cost of the noiseless motion", yscale="log")
ax.set_title("One task, every learner, one name each")
ax.legend(ncol=2, fontsize=8)
fig.tight_layout()

# %% [markdown]
# The learned via-point motion of PI2 against the minimum-jerk start:

# %%
fig2, ax2 = plt.subplots(figsize=(4.5, 4))
for theta, label in ((theta0, "minimum jerk"), (theta_pi2, "PI2")):
    y = np.asarray(task.trajectory(theta).y)
    ax2.plot(y[:, 0], y[:, 1], label=label)
ax2.plot(*VIA, "k+", ms=12, label="via-point")
ax2.set(xlabel="DOF 1", ylabel="DOF 2", aspect="equal")
ax2.legend()
fig2.tight_layout()
