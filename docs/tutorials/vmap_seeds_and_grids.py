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
# # jit and vmap over seeds and over a hyper-parameter
#
# A learner is pure functions over an explicit state, so a whole learning run
# is one function of a PRNG key and a params pytree. `jax.vmap` over keys runs
# independent seeds; `jax.vmap` over a stacked params pytree runs a grid of
# settings; `jax.jit` compiles either into one call. `pijax.run_batched` is the
# same construction with chunking, checkpoints and device sharding, checked
# against the hand-written version below.
#
# Task: the thesis's 10-DOF planar via-point (6.4.3, eqs 6.30-6.33,
# `envs.kinematic.viapoint_ndof`, the lab's constants); PI2 as the lab runs it.
# Budget: 8 seeds x 60 updates, then 4 noise levels x 4 seeds.

# %%
import jax
import matplotlib.pyplot as plt
import numpy as np
from pijax.envs.kinematic import viapoint_ndof

from pijax import PI2Config, make_pi2, make_run, pi2_params, run_batched, stack_params
from pijax.engine import run_keys

jax.config.update("jax_enable_x64", True)

task = viapoint_ndof(dof=10)
pi2 = make_pi2(PI2Config(), task)
UPDATES = 60
params = pi2_params(noise=0.1, updates=UPDATES, task=task)  # configs/tuned: 0.1

# %% [markdown]
# ## One run as a function, vmapped over seeds
#
# `make_run(learner, task, n)` returns `(state, params) -> (state, info)` that
# scans `n` updates. A run's initial weights come from `task.initial_theta`
# (minimum jerk plus `N(0, 0.1)` per run, thesis 6.4) and its exploration from
# `learner.init`'s key; `run_keys(seed, runs)` derives both from one seed, as
# the engine does.

# %%
run = make_run(pi2, task, UPDATES)


def one_run(init_key, learn_key, params):
    state = pi2.init(learn_key, task.initial_theta(init_key), params)
    _, info = run(state, params)
    return info.eval_cost  # [UPDATES] noiseless cost after each update


seeds = jax.jit(jax.vmap(one_run, in_axes=(0, 0, None)))
init_keys, learn_keys = run_keys(seed=0, runs=8)
costs = np.asarray(seeds(init_keys, learn_keys, params))  # [8, UPDATES]
again = np.asarray(seeds(init_keys, learn_keys, params))
print("8 seeds, final costs:", costs[:, -1].round(0))
print("the same keys again, bitwise equal:", np.array_equal(costs, again))

# %% [markdown]
# ## A grid over a hyper-parameter
#
# Numbers that do not change shapes (noise, `h`, the annealing) live in the
# params pytree. Build one params per grid point on the host (the builders
# validate their inputs there), stack them with `stack_params` (every leaf gets
# a leading `[G]` axis) and vmap over that axis. Settings that fix shapes (the
# number of roll-outs, DOF) are static: they need one compilation each.

# %%
noises = [0.03, 0.1, 0.3, 1.0]
grid = stack_params([pi2_params(noise=s, updates=UPDATES, task=task) for s in noises])
print("grid leaf shapes:", jax.tree.map(np.shape, grid))

over_grid = jax.jit(
    jax.vmap(jax.vmap(one_run, in_axes=(0, 0, None)), in_axes=(None, None, 0))
)
k_init, k_learn = run_keys(seed=1, runs=4)
final = np.asarray(over_grid(k_init, k_learn, grid))[..., -1]  # [G, 4]
for s, row in zip(noises, final, strict=True):
    print(f"noise {s:5}: final cost {row.mean():8.0f} +- {row.std():6.0f}")

# %% [markdown]
# The noise 0.1 of `configs/tuned/pi2_viapoint_ndof.yaml` was tuned for the
# thesis's 1000 updates; over this short budget the larger noises end lower
# (the output above): tune on the budget you will run.
#
# `run_batched` builds the same runs from the same keys (`run_keys`), adds the
# initial cost as column 0 of `curve`, and with `grid=True` vmaps over the
# grid axis as above (every grid point sees the same initial weights and
# exploration keys: common random numbers). It is what the CLI's
# `+grid.algo.noise=[...]` runs.

# %%
res_g = run_batched(pi2, task, grid, seed=1, runs=4, updates=UPDATES, grid=True)
print("engine grid, [G, R, U + 1]:", res_g.curve.shape)
diff = np.max(np.abs(res_g.curve[..., -1] - final) / final)
print(f"against the hand-written vmap: max relative difference {diff:.1e}")
assert diff < 1e-10

fig, ax = plt.subplots(1, 2, figsize=(10, 4))
ax[0].semilogy(np.arange(1, UPDATES + 1) * pi2.n_new_rollouts, costs.T, lw=1)
ax[0].set(xlabel="roll-outs", ylabel="noiseless cost", title="8 seeds, noise 0.1")
m = res_g.curve[..., -1]
ax[1].errorbar(noises, m.mean(1), yerr=m.std(1), marker="o", capsize=3)
ax[1].set(
    xscale="log",
    yscale="log",
    xlabel="exploration noise",
    ylabel=f"cost after {UPDATES} updates",
    title="4 seeds per point",
)
plt.tight_layout()
plt.show()
