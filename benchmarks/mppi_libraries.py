"""pijax's MPPI against pytorch-mppi on the same pendulum swing-up.

Same dynamics (the pendulum's semi-implicit Euler step, identical to one
``mjx.step`` of ``envs/assets/pendulum.xml``: pijax runs its pure-JAX twin,
pytorch-mppi the same formula in torch), same cost (the task's running cost
``dt (r u^2 + w_v qd^2) / 2`` and terminal cost at the end of each planning
window), same planning horizon, samples, noise, temperature, torque box, zero
initial plan and closed-loop length; both in float32 on the CPU. The closed-loop
cost of each executed trajectory is evaluated by the same function (the task's
``trajectory_cost`` over the whole closed loop).

pytorch-mppi (UM-ARM-Lab, ``pip install pytorch-mppi``; torch CPU) implements
Williams et al. 2017 Alg. 2 with the path cost ``sum c(x, v) + phi + lambda
sum U^T Sigma^-1 eps`` and white noise; pijax's uses the task's cost of the
sampled controls (its control cost included). Rows: pytorch-mppi; pijax at the
same fixed temperature and white noise (the same algorithm); pijax with the
temperature set per step for an effective sample size of 10 % of the samples;
and that with smooth exploration (knots every 10 steps, configs/algo/mppi.yaml's
default). The last line compares the last row with pytorch-mppi (and, in
brackets, the same-algorithm row).

Install the peer with ``pip install -e ".[mppi]"``. Usage:
``python benchmarks/mppi_libraries.py [--samples 256] [--horizon 50]
[--steps 200] [--lam 1.0] [--noise 1.0] [--seeds 3]``. The last line prints the
ratios pijax / pytorch-mppi of closed-loop cost and of wall-clock per MPC step
(and the roll-out steps per second), measured in this run.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import jax
import jax.numpy as jnp
import numpy as np
from pijax.envs.trajopt_tasks import PEND_G, PEND_I, PEND_L, PEND_M

import pijax  # noqa: F401  (XLA flags)
from pijax import (
    envs,
    mppi,
)
from pijax.trajopt.problem import trajectory_cost


def pijax_run(task, args, ess, knots, seed):
    """Closed loop with pijax's MPPI; ``(X, U, seconds per MPC step)``."""
    planner = dataclasses.replace(task.problem, horizon=args.horizon)
    config = mppi.MPPIConfig(n_samples=args.samples, knot_spacing=knots)
    ctl = mppi.make_mppi(config, planner)
    params = mppi.mppi_params(args.noise, args.lam, ess)
    x0 = jnp.asarray(task.x0, jnp.float32)
    U0 = jnp.zeros((args.horizon, 1), jnp.float32)
    run = jax.jit(lambda k: ctl.mpc(k, x0, U0, params, task.params, args.steps))
    key = jax.random.PRNGKey(seed)
    jax.block_until_ready(run(key))  # compile
    t0 = time.perf_counter()
    res = jax.block_until_ready(run(key))
    return np.asarray(res.X), np.asarray(res.U), (time.perf_counter() - t0) / args.steps


def torch_run(task, args, seed):
    """Closed loop with pytorch-mppi; ``(X, U, seconds per MPC step)``."""
    import torch
    from pytorch_mppi import MPPI

    torch.manual_seed(seed)
    p = {k: float(v) for k, v in task.params.items()}
    dt = task.problem.dt
    f32 = torch.float32

    def dynamics(x, u):  # the same semi-implicit Euler step as the MJCF
        q, qd = x[:, 0], x[:, 1]
        qacc = (u[:, 0] - PEND_M * PEND_G * PEND_L * torch.sin(q)) / PEND_I
        qd_next = qd + dt * qacc
        return torch.stack([q + dt * qd_next, qd_next], 1)

    def running_cost(x, u):
        return dt * 0.5 * (p["r"] * u[:, 0] ** 2 + p["w_v"] * x[:, 1] ** 2)

    def terminal_cost(states, actions):
        x = states[..., -1, :]
        return 0.5 * p["w_T"] * ((x[..., 0] - np.pi) ** 2 + 0.1 * x[..., 1] ** 2)

    ctl = MPPI(
        dynamics,
        running_cost,
        2,
        torch.tensor([[args.noise**2]], dtype=f32),
        num_samples=args.samples,
        horizon=args.horizon,
        lambda_=args.lam,
        terminal_state_cost=terminal_cost,
        u_min=torch.tensor([task.problem.lower[0]], dtype=f32),
        u_max=torch.tensor([task.problem.upper[0]], dtype=f32),
        U_init=torch.zeros(args.horizon, 1, dtype=f32),
    )
    x = torch.tensor(task.x0, dtype=f32)
    X, U = [x.numpy().copy()], []
    with torch.no_grad():
        t0 = time.perf_counter()
        for _ in range(args.steps):
            u = ctl.command(x).reshape(1)
            x = dynamics(x[None], u[None])[0]
            U.append(u.numpy().copy())
            X.append(x.numpy().copy())
        wall = time.perf_counter() - t0
    return np.array(X), np.array(U), wall / args.steps


def closed_loop_cost(task, X, U):
    full = dataclasses.replace(task.problem, horizon=U.shape[0])
    return float(trajectory_cost(full, jnp.asarray(X), jnp.asarray(U), task.params))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--horizon", type=int, default=50)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--lam", type=float, default=1.0)
    ap.add_argument("--noise", type=float, default=1.0)
    ap.add_argument("--seeds", type=int, default=3)
    args = ap.parse_args()
    task = envs.make_task("pendulum", dynamics="jax")  # the MJX step's JAX twin
    rows = {
        "pytorch-mppi": lambda s: torch_run(task, args, s),
        f"pijax lambda={args.lam:g}": lambda s: pijax_run(task, args, 0.0, 0, s),
        "pijax ess=0.1": lambda s: pijax_run(task, args, 0.1, 0, s),
        "pijax ess=0.1 knots": lambda s: pijax_run(task, args, 0.1, 10, s),
    }
    steps_per_call = args.samples * args.horizon
    print(
        f"pendulum swing-up, K={args.samples}, horizon {args.horizon}, "
        f"{args.steps} MPC steps, noise {args.noise}, {args.seeds} seeds"
    )
    print(
        f"{'':20s} {'closed-loop cost':>18s} {'terminal err':>13s} "
        f"{'ms / MPC step':>14s} {'M rollout-steps/s':>18s}"
    )
    out = {}
    for name, fn in rows.items():
        costs, errs, walls = [], [], []
        for s in range(args.seeds):
            X, U, wall = fn(s)
            costs.append(closed_loop_cost(task, X, U))
            errs.append(task.terminal_error(X))
            walls.append(wall)
        out[name] = (np.mean(costs), np.median(walls))
        print(
            f"{name:20s} {np.mean(costs):9.4f} +- {np.std(costs):6.4f} "
            f"{np.mean(errs):13.4f} {1e3 * np.median(walls):14.2f} "
            f"{steps_per_call / np.median(walls) / 1e6:18.2f}"
        )
    ref_cost, ref_wall = out["pytorch-mppi"]
    same_cost, same_wall = out[f"pijax lambda={args.lam:g}"]
    cfg_cost, cfg_wall = out["pijax ess=0.1 knots"]
    print(
        f"ratio pijax / pytorch-mppi: closed-loop cost {cfg_cost / ref_cost:.3f} "
        f"(same algorithm, lambda={args.lam:g}: {same_cost / ref_cost:.3f}), wall "
        f"per MPC step {cfg_wall / ref_wall:.3f} ({same_wall / ref_wall:.3f}), "
        f"roll-out steps per second {ref_wall / cfg_wall:.1f}x "
        f"({ref_wall / same_wall:.1f}x)"
    )


if __name__ == "__main__":
    main()
