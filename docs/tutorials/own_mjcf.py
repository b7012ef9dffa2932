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
# # Your own MuJoCo model: iLQG, MPPI and MPC
#
# `pijax.mjcf` turns an MJCF model into a `pijax.trajopt.Problem`: the state is
# `x = [qpos, qvel, act]`, the control is `ctrl`, one `mjx.step` of
# `opt.timestep` is one discrete step, and the control bounds are the
# actuators' `ctrlrange`. Costs read site and body positions through MJX
# forward kinematics. This tutorial writes a small 2-link arm, asks its hand
# to reach a point with iLQG, then controls it in closed loop with MPPI and
# with receding-horizon iLQG (`pijax.trajopt.make_mpc`).
#
# The same model runs from the command line (the model saved to a file):
#
# ```
# pijax-run task=mjcf task.model=/abs/path/arm.xml \
#   '+task.site_targets.hand=[0.3,0,0.1]' algo=ilqg
# ```

# %%
import time

import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import mujoco
import numpy as np

from pijax import mjcf, mppi, trajopt

jax.config.update("jax_enable_x64", True)  # the solvers' tolerances are float64's
t_start = time.perf_counter()

# %% [markdown]
# ## The model
#
# A planar arm in the vertical x-z plane: a 0.3 m upper arm and a 0.2 m
# forearm hanging down at `qpos = 0`, two torque motors limited to 4 N m, a
# site `hand` at the forearm's end. Semi-implicit Euler: MuJoCo's own finite
# differences (`mjd_transitionFD`, the solvers' default derivatives on a CPU)
# support it; they refuse RK4 (`mjcf.problem` says so at construction; load
# an RK4 model with `mjcf.load(..., integrator="euler")` or choose
# `derivatives="mjx_autodiff"`).

# %%
ARM_XML = """
<mujoco model="tutorial_arm">
  <option timestep="0.01" gravity="0 0 -9.81" integrator="Euler"/>
  <default>
    <joint type="hinge" axis="0 1 0" damping="0.05" armature="0.005"/>
    <geom type="capsule" size="0.015" contype="0" conaffinity="0" density="800"/>
    <motor ctrlrange="-4 4" gear="1"/>
  </default>
  <worldbody>
    <body name="upper_arm">
      <joint name="shoulder"/>
      <geom fromto="0 0 0 0 0 -0.3"/>
      <body name="forearm" pos="0 0 -0.3">
        <joint name="elbow"/>
        <geom fromto="0 0 0 0 0 -0.2"/>
        <site name="hand" pos="0 0 -0.2"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="shoulder" joint="shoulder"/>
    <motor name="elbow" joint="elbow"/>
  </actuator>
</mujoco>
"""
model = mjcf.load(mujoco.MjSpec.from_string(ARM_XML))  # or a path, or an MjModel
print(f"nq={model.nq} nv={model.nv} nu={model.nu} dt={model.opt.timestep}")
print("control bounds:", mjcf.control_bounds(model))
print("sites:", mjcf.names(model, "site"), "joints:", mjcf.names(model, "joint"))

# %% [markdown]
# ## The cost
#
# `mjcf.cost` builds `l = 1/2 (w_e e(x) + r |u|^2 + w_v |qvel|^2)` and
# `h = 1/2 w_T (e(x) + w_tv |qvel|^2)` where `e(x)` is the squared distance of
# the targeted sites from their targets. The running cost is charged as
# `dt * l` per step (thesis eq. 8.2), even for this discrete step. With the
# default `target_weight=0` the hand must be at the target at the end only:
# the running term then reads no kinematics, and the solvers below expand the
# kinematics' second derivatives for the terminal term only (most of their
# compile time otherwise). A name the model does not have is refused in one
# line that lists the valid ones:

# %%
TARGET = np.array([0.3, 0.0, 0.1])  # to the side and above the shoulder
cost = mjcf.cost(model, site_targets={"hand": TARGET}, control_weight=1e-2)
try:
    mjcf.cost(model, site_targets={"fingertip": TARGET})
except ValueError as e:
    print("refused:", e)

# %% [markdown]
# Your own cost terms read the same kinematics: `mjcf.kinematics(model, x)`
# gives an `mjx.Data` with the frames filled in, and `site_pos`, `site_xmat`,
# `body_pos`, `body_xmat` pick one by name. Jit them (as a cost is, inside the
# solvers): op by op, MJX's kinematics take seconds.

# %%
hand_pos = jax.jit(lambda q: mjcf.site_pos(model, mjcf.kinematics(model, q), "hand"))
print("hand at rest:", np.asarray(hand_pos(jnp.zeros(model.nq))))

# %% [markdown]
# ## iLQG
#
# iLQG (thesis Table 8.1) takes a noise model `F(x, u)`: here a torque noise
# of 0.05 N m standard deviation on each motor, entering the joint velocities
# through the inverse inertia at rest (a sketch: held fixed). Noise that does
# not depend on the controls leaves iLQG's controls equal to iLQR's
# (certainty equivalence); `noise(x, u, ...)` proportional to `u` would make
# iLQG prefer smaller torques (on this light arm 20 % of the torque is a
# velocity noise of tens of rad/s per sqrt(s), and iLQG then trades the target
# for quiet torques).

# %%
T = 80  # 0.8 s
x0 = mjcf.initial_state(model)
nq = model.nq


rest = mujoco.MjData(model)  # the inverse inertia at rest (held fixed: a sketch)
mujoco.mj_forward(model, rest)
M = np.zeros((model.nv, model.nv))
mujoco.mj_fullM(model, rest, M)
M_inv = jnp.asarray(np.linalg.inv(M))


def noise(x, u, t, p):
    """F: [n, nu]; dw has covariance I dt (pijax.trajopt.problem)."""
    return jnp.concatenate([jnp.zeros((nq, model.nu)), 0.05 * M_inv])


problem = mjcf.problem(model, T, cost=cost, noise=noise)
solver = trajopt.make_solver(problem, trajopt.SolverConfig("ilqg"))
U0 = jnp.zeros((T, model.nu))
res = solver(jnp.asarray(x0), U0, cost.params, trajopt.solver_params())
print(
    f"iLQG: {trajopt.STATUS_NAMES[int(res.status)]} after {int(res.iterations)} "
    f"iterations, cost {float(res.cost):.4g}"
)
print(
    "hand error [m]:",
    mjcf.target_errors(model, res.X[-1], site_targets={"hand": TARGET}),
)

# %% [markdown]
# The solution's controls replayed with native MuJoCo (`mj_step`) give the
# same states:

# %%
replay = mjcf.native_rollout(model, x0, res.U)
print("max |native - solver| state difference:", np.max(np.abs(replay - res.X)))

# %% [markdown]
# ## MPPI and receding-horizon iLQG
#
# Both re-plan over a shorter horizon at every control step, apply the first
# control and shift the plan (warm start). MPPI samples control sequences and
# weights them by their cost; MPC re-solves iLQG a few iterations per step.

# %%
H, STEPS = 30, T
short = mjcf.problem(model, H, cost=cost, noise=noise)
planner = mppi.make_mppi(mppi.MPPIConfig(n_samples=128, knot_spacing=5), short)
mppi_res = planner.mpc(
    jax.random.PRNGKey(0),
    jnp.asarray(x0),
    jnp.zeros((H, model.nu)),
    mppi.mppi_params(noise=1.0, ess=0.1),
    cost.params,
    STEPS,
)
mpc = trajopt.make_mpc(short, trajopt.SolverConfig("ilqg", max_iterations=5), STEPS)
mpc_res = mpc(jnp.asarray(x0), jnp.zeros((H, model.nu)), cost.params,
              trajopt.solver_params())  # fmt: skip
for name, r in (("MPPI", mppi_res), ("MPC (iLQG)", mpc_res)):
    err = mjcf.target_errors(model, r.X[-1], site_targets={"hand": TARGET})
    print(f"{name}: final hand error {err['site:hand']:.3g} m")

# %% [markdown]
# ## Plots: the hand's path and the torques

# %%
site = model.site("hand").id


def hand_path(X):
    data = mujoco.MjData(model)
    out = []
    for x in np.asarray(X):
        data.qpos[:] = x[:nq]
        mujoco.mj_kinematics(model, data)
        out.append(data.site_xpos[site].copy())
    return np.asarray(out)


fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4))
t = np.arange(T) * model.opt.timestep
for (name, X, U), c in zip(
    [("iLQG", res.X, res.U), ("MPPI", mppi_res.X, mppi_res.U),
     ("MPC (iLQG)", mpc_res.X, mpc_res.U)],
    ("C0", "C1", "C2"), strict=True,
):  # fmt: skip
    p = hand_path(X)
    ax.plot(p[:, 0], p[:, 2], color=c, label=name)
    bx.step(t, np.asarray(U)[:, 0], color=c, where="post", label=f"{name} shoulder")
    bx.step(t, np.asarray(U)[:, 1], color=c, where="post", ls="--")
ax.plot(*TARGET[[0, 2]], "k*", ms=12, label="target")
ax.plot(0, 0, "ko", label="shoulder")
ax.set(xlabel="x [m]", ylabel="z [m]", title="hand path", aspect="equal")
ax.legend(fontsize=8)
bx.axhline(4, color="r", ls=":", lw=0.8)
bx.axhline(-4, color="r", ls=":", lw=0.8)
bx.set(xlabel="time [s]", ylabel="torque [N m] (dashed: elbow)", title="controls")
bx.legend(fontsize=8)
fig.tight_layout()
print(f"{time.perf_counter() - t_start:.0f} s in all")
plt.show()  # inline in the docs; no window (and no file) without a display
