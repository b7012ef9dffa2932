# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A custom DMP task learned with PI2
#
# A 2-DOF point moves from `(0, 0)` to `(1, 1)` in 0.5 s and must pass through
# the via-point `G = (0.2, 0.8)` at 0.25 s. Each coordinate is one discrete DMP
# (thesis 6.1); PI2 (thesis 6.3, Table 6.1) learns their weights `theta: [D, B]`.
# Everything a user writes is the cost: `cost(traj) -> (q [N], phi [])`.
#
# Budget: 3 runs of 150 updates of 10 new + 5 reused roll-outs.

# %%
import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

import pijax
from pijax import DMPConfig, DMPTask, PI2Config, make_pi2, pi2_params, run_batched

jax.config.update("jax_enable_x64", True)

# %% [markdown]
# ## The task
#
# `DMPConfig` holds the static settings (shapes: DOF `D`, basis functions `B`,
# steps `N = duration / dt`). Here the lab's constants (thesis 6.4): time
# constant 1 s for the 0.5 s movement and the `ijspeert2013` formulation,
# whose forcing is `alpha_z beta_z (psi x / sum psi) . theta`, so `theta` is in
# position units (the minimum-jerk weights below are O(1)) and an exploration
# std of a few tenths is a visible change of the path. The `thesis`
# formulation scales the forcing by `g - y0` instead and its weights are in
# the hundreds: the same noise explores far less (see the conventions page).
#
# The state at time `t_i = i dt` is `traj.y[i]` (`N + 1` points, `y[0] = y0`);
# `q[i]` is the cost charged at step `i` (`N` entries), so the via-point term at
# 0.25 s uses `y[25]` and goes into `q[25]`. The final state `y[N]` is charged
# through `phi`. The control cost `1/2 R theta^T theta` per step is declared by
# `control_weight` and added by the learner (do not put it in `q`).

# %%
cfg = DMPConfig(
    n_dof=2,
    n_basis=10,
    duration=0.5,
    dt=0.01,
    time_constant=1.0,
    formulation="ijspeert2013",
)
via, via_step = jnp.array([0.2, 0.8]), 25  # y[25] is the state at 0.25 s


def cost(traj):
    q = 1e-3 * jnp.sum(traj.f**2, axis=-1)  # [N] acceleration-like term
    q = q.at[via_step].add(1e4 * jnp.sum((traj.y[via_step] - via) ** 2))
    phi = 1e3 * jnp.sum(traj.yd[-1] ** 2)  # come to rest at the goal
    return q, phi


task = DMPTask(
    cfg, y0=[0.0, 0.0], goal=[1.0, 1.0], cost_fn=cost, control_weight=[1e-2, 1e-2]
)
th = task.theta_min_jerk
print("theta shape", task.spec.theta_shape, "steps", task.spec.n_steps)
print(f"minimum-jerk weights span {float(th.min()):.2f} to {float(th.max()):.2f}")

# %% [markdown]
# ## One update by hand: `init`, `ask`, roll-outs, `tell`
#
# A learner is a record of pure functions built from a static config and the
# task; the numbers one might sweep (noise, `h`, the annealing) are the
# `params` pytree passed to every call. The noise 0.3 is the best of
# 0.03 / 0.1 / 0.3 / 1 on this task and budget (a grid like the one of the
# next tutorial).

# %%
UPDATES = 150
pi2 = make_pi2(PI2Config(), task)  # 10 new + 5 reused roll-outs, linear annealing
params = pi2_params(noise=0.3, updates=UPDATES, task=task)
state = pi2.init(jax.random.PRNGKey(0), task.theta_min_jerk, params)
# each call jitted, as every learner's calls may be (op by op: seconds)
state, samples = jax.jit(pi2.ask)(state, params)  # the parameters of the roll-outs
batch = jax.jit(lambda s: pijax.make_batch(task, s))(samples)  # roll-outs, costs
state, extra = jax.jit(pi2.tell)(state, params, batch)  # new theta (eqs 6.22-6.26)
print("roll-out costs", np.round(np.asarray(batch.cost[:5]), 1), "...")
print("|dtheta| after one update", float(jnp.linalg.norm(extra.dtheta)))

# %% [markdown]
# `pijax.update` is exactly these three calls plus the noiseless evaluation,
# and `run_batched` scans it over updates and vmaps it over runs in one
# compiled call. A seed fixes every draw.

# %%
res = run_batched(pi2, task, params, seed=0, runs=3, updates=UPDATES)
curve = res.curve  # [runs, updates + 1], column 0 the initial cost
print("initial cost", curve[:, 0].round(1))
print("final cost  ", curve[:, -1].round(1))

# %% [markdown]
# ## How good is that?
#
# Every term of this cost is quadratic in `theta` (the DMP is linear in its
# weights), so the noiseless cost has an exact minimiser: one Newton step from
# any point (`J` jitted: its Hessian and gradient then run compiled, not op by
# op).

# %%
J = jax.jit(lambda th: pijax.noiseless_cost(task, th))
th0 = task.theta_min_jerk
H = jax.hessian(J)(th0).reshape(th0.size, th0.size)
grad = jax.grad(J)(th0).reshape(-1)
th_opt = th0 - jnp.linalg.solve(H, grad).reshape(th0.shape)
print(
    f"exact optimum {float(J(th_opt)):.1f}; PI2 ends at",
    (curve[:, -1] / float(J(th_opt))).round(3),
    "x of it",
)

# %%
fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(10, 4))
ax0.semilogy(res.rollouts, curve.T, lw=1)
ax0.axhline(float(J(th_opt)), color="k", ls=":", label="exact optimum")
ax0.set(xlabel="roll-outs", ylabel="noiseless cost", title="PI2, 3 runs")
ax0.legend()
start = task.trajectory(th0).y
learned = task.trajectory(jnp.asarray(res.theta[0])).y
best = task.trajectory(th_opt).y
ax1.plot(start[:, 0], start[:, 1], "--", label="minimum jerk (start)")
ax1.plot(learned[:, 0], learned[:, 1], label="PI2, run 0")
ax1.plot(best[:, 0], best[:, 1], "k:", label="exact optimum")
ax1.plot(*via, "kx", ms=10, label="via-point G")
ax1.set(xlabel="y[0]", ylabel="y[1]", aspect="equal", title="path")
ax1.legend()
plt.tight_layout()
plt.show()

# %%
miss = float(jnp.linalg.norm(learned[via_step] - via))
print(
    f"run 0 passes {miss:.3f} from G at 0.25 s "
    f"(the exact optimum: {float(jnp.linalg.norm(best[via_step] - via)):.3f})"
)
assert curve[:, -1].max() < 1.5 * float(J(th_opt)), "PI2 did not approach the optimum"
