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
# # Your own dynamics: iLQR checked against a Riccati solution
#
# A `pijax.trajopt.Problem` is four plain JAX functions and a few static
# numbers. Here the dynamics are linear and the costs quadratic, so the exact
# answer is the discrete-time Riccati recursion, written by hand below, and
# iLQR must reproduce it: the controls, the feedback gains, the value
# Hessians and the optimal cost.
#
# System: two unit masses on a line, joined to each other and to a wall by
# springs (k = 4, 2) with light damping, a force on each; state
# `x = [p1, p2, v1, v2]`, 100 steps of 0.05 s.

# %%
import jax
import jax.numpy as jnp
import matplotlib.pyplot as plt
import numpy as np

from pijax.trajopt import (
    STATUS_NAMES,
    Problem,
    SolverConfig,
    make_solver,
    solver_params,
)

jax.config.update("jax_enable_x64", True)  # the DDP family runs in float64

n, m, T, dt = 4, 2, 100, 0.05
stiff = jnp.array([[-6.0, 2.0], [2.0, -2.0]])  # springs 4 (wall) and 2 (between)
Ac = jnp.block([[jnp.zeros((2, 2)), jnp.eye(2)], [stiff, -0.1 * jnp.eye(2)]])
Bc = jnp.vstack([jnp.zeros((2, 2)), jnp.eye(2)])
# exact zero-order-hold discretisation: expm of the augmented matrix
M = jax.scipy.linalg.expm(jnp.block([[Ac, Bc], [jnp.zeros((m, n + m))]]) * dt)
A, B = M[:n, :n], M[:n, n:]

Q = jnp.diag(jnp.array([10.0, 10.0, 1.0, 1.0]))  # running state weight
R = 0.1 * jnp.eye(m)
Qf = 100.0 * jnp.eye(n)
x0 = jnp.array([1.0, -0.5, 0.0, 0.0])

# %% [markdown]
# ## The problem
#
# The signatures are fixed: `dynamics(x, u, t, params)`,
# `cost(x, u, t, params)`, `terminal_cost(x, params)`; `params` is any pytree
# you pass to the solver (here the matrices). With `discrete=True` the
# dynamics return the next state. **The running cost is always multiplied by
# `dt`** (thesis 8.2: `cost` is a rate), also with `discrete=True`, so the
# stage cost the solver minimises is `dt (x^T Q x + u^T R u)`. The costs carry
# no `1/2`: the value function is `V_t(x) = x^T P_t x`, and the solver's value
# Hessian `Vxx` is `2 P_t`.


# %%
def dynamics(x, u, t, p):
    return p["A"] @ x + p["B"] @ u


def cost(x, u, t, p):  # a rate: the solver uses dt * cost
    return x @ p["Q"] @ x + u @ p["R"] @ u


def terminal_cost(x, p):
    return x @ p["Qf"] @ x


problem = Problem(
    dynamics,
    cost,
    terminal_cost,
    n_state=n,
    n_control=m,
    horizon=T,
    dt=dt,
    discrete=True,
)
params = {"A": A, "B": B, "Q": Q, "R": R, "Qf": Qf}
solver = make_solver(problem, SolverConfig(variant="ilqr"))  # jit-compiled
res = solver(x0, jnp.zeros((T, m)), params, solver_params())
print(
    "status:",
    STATUS_NAMES[int(res.status)],
    "after",
    int(res.iterations),
    "iterations; cost",
    float(res.cost),
)
print(
    "certificate: expected reduction",
    float(res.expected_reduction),
    "max |Q_u|",
    float(res.grad),
)

# %% [markdown]
# `status` is one of `converged` (the certificate holds at minimal
# regularisation: the expected reduction of a full step is at most
# `tol_fun |J|` and `max |Q_u|` at most `tol_grad`), `max_iterations`,
# `stalled`, `diverged` or `infeasible_box`; the solver never raises inside
# `jit`. On an LQ problem the first Gauss-Newton step is exact: the check
# before the next step certifies it (`iterations` counts the steps taken).
#
# ## The Riccati recursion, by hand
#
# With stage cost `dt (x^T Q x + u^T R u)` and `V_{t+1}(x) = x^T P_{t+1} x`:
#
# `P_T = Qf`,
# `G_t = -(dt R + B^T P_{t+1} B)^{-1} B^T P_{t+1} A`,
# `P_t = dt Q + A^T P_{t+1} (A + B G_t)`,
#
# and the optimal policy is `u_t = G_t x_t`, with cost `x_0^T P_0 x_0`.

# %%
P = [None] * (T + 1)
G = [None] * T
P[T] = np.asarray(Qf)
An, Bn, Qn, Rn = (np.asarray(a) for a in (A, B, Q, R))
for t in reversed(range(T)):
    G[t] = -np.linalg.solve(dt * Rn + Bn.T @ P[t + 1] @ Bn, Bn.T @ P[t + 1] @ An)
    P[t] = dt * Qn + An.T @ P[t + 1] @ (An + Bn @ G[t])
    P[t] = 0.5 * (P[t] + P[t].T)
P, G = np.stack(P), np.stack(G)

x, X_ric, U_ric = np.asarray(x0), [np.asarray(x0)], []
for t in range(T):
    u = G[t] @ x
    x = An @ x + Bn @ u
    U_ric.append(u)
    X_ric.append(x)
X_ric, U_ric = np.stack(X_ric), np.stack(U_ric)

# %%
diffs = {
    "controls U": np.max(np.abs(np.asarray(res.U) - U_ric)),
    "states X": np.max(np.abs(np.asarray(res.X) - X_ric)),
    "gains K vs G": np.max(np.abs(np.asarray(res.K) - G)),
    "Vxx vs 2P": np.max(np.abs(np.asarray(res.Vxx) - 2 * P)) / np.max(np.abs(2 * P)),
    "cost vs x0^T P_0 x0": abs(float(res.cost) - x0 @ P[0] @ x0) / float(res.cost),
}
for name, d in diffs.items():
    print(f"max difference, {name:22s} {d:.1e}")
assert STATUS_NAMES[int(res.status)] == "converged"
assert max(diffs.values()) < 1e-8

# %%
time = np.arange(T + 1) * dt
fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
ax[0].plot(time, res.X[:, :2], lw=2, label=["p1 (iLQR)", "p2 (iLQR)"])
ax[0].plot(time, X_ric[:, :2], "k:", label=["Riccati", None])
ax[0].set(xlabel="t [s]", ylabel="position", title="states")
ax[0].legend()
ax[1].plot(time[:-1], res.U, lw=2, label=["u1 (iLQR)", "u2 (iLQR)"])
ax[1].plot(time[:-1], U_ric, "k:", label=["Riccati", None])
ax[1].set(xlabel="t [s]", ylabel="force", title="controls")
ax[1].legend()
plt.tight_layout()
plt.show()
