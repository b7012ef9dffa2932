"""Path-integral control (thesis ch. 4) against iLQG on the same MJX problems.

1. Pendulum and cart-pole swing-up from the same start: final cost, rollouts
   used (iLQG: one forward pass per line-search step size per iteration) and
   wall time, for ``pi_control`` (iterative, 4.6) and ``ilqg`` (Table 8.1),
   with the configs in ``configs/``.
2. Passive-dynamics sampling (Table 4.1) against iterative sampling (4.6) on
   the pendulum: cost after the same number of rollouts.
3. Risk sensitivity (4.7): the first control of a 1-D LQ problem against the
   risk-sensitive Riccati answer as gamma varies, and the refusal of a gamma
   that violates eq. 4.58.

Printed last, for both swing-ups, measured in this run: the acceptance numbers
of pi_control against iLQG (cost ratio, terminal error, final effective sample
size, wall-time ratio of the compiled solves).

The cart-pole's exploration covariance is adapted to the weighted samples
(``configs/tuned/pi_control_cartpole.yaml``); ``--seeds 0,1,2`` adds the final
cost of every seed (and, on the cart-pole, of the fixed isotropic covariance
with the same settings). The setting was chosen by rules fixed before the
numbers. Round 1: screen on seeds 0-2; admissible if every seed is within the
cost limit with terminal error < 0.05 and ESS >= 10 and the same setting keeps
the pendulum within its limit (else per task); among those the fewest samples x
iterations, then the lowest mean cost; report fresh seeds 3-5 as they are (two
of three were above 1.5x). Round 2: the lowest worst cost over seeds 0-5 among
five variants of that setting, confirmed on fresh seeds 6-8.

Usage: ``python benchmarks/pi_control_vs_ilqg.py [--samples K] [--iterations N]
[--seeds 0,1,2]`` (default: ``configs/algo/pi_control.yaml`` and the tuned
files)
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import numpy as np
from pijax.experiments.kit.configs import composed as _cfg
from pijax.runner import pi_control as pic_runner
from pijax.runner import trajopt as trajopt_runner

import pijax  # noqa: F401  (XLA flags)
from pijax import envs
from pijax import pi_control as pc
from pijax.trajopt.problem import Problem, rollout


def timed(fn, *args, repeats=1):
    """``(result, seconds of the fastest of ``repeats`` compiled calls)`` (the
    first call compiles; more repeats damp a shared machine's load)."""
    out, _, wall = trajopt_runner.timed(fn, *args)
    for _ in range(repeats - 1):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(*args))
        wall = min(wall, time.perf_counter() - t0)
    return out, wall


def compare(task_name, samples=None, iterations=None, seeds=()):
    cfg = _cfg([f"task={task_name}", "algo=ilqg"])
    task = envs.make_task(task_name, **cfg["task"])
    x0, U0 = jnp.asarray(task.x0, float), task.initial_controls(jnp.result_type(float))
    solver, sp = trajopt_runner.build(cfg["algo"], task)
    res, t_ilqg = timed(solver, x0, U0, task.params, sp, repeats=3)
    n_alpha = int(np.shape(sp.alphas)[0])  # rollouts: at most one per step size
    it = int(res.iterations)
    print(
        f"{task_name:9s} ilqg      : cost {float(res.cost):10.4f}  terminal error "
        f"{task.terminal_error(np.asarray(res.X)):.4f}  iterations {it:4d}  rollouts "
        f"{it * n_alpha:7d}  wall {t_ilqg:7.2f} s"
    )
    over = [f"task={task_name}", "algo=pi_control"]
    over += [] if samples is None else [f"algo.samples={samples}"]
    over += [] if iterations is None else [f"algo.iterations={iterations}"]
    pcfg = _cfg(over)
    samples, iterations = pcfg["algo"]["samples"], pcfg["algo"]["iterations"]
    ctl, params = pic_runner.build(pcfg["algo"], task)
    # params as an argument, as the runner calls it (constants folded into the
    # compiled solve round differently in float32, and the swing-ups amplify
    # rounding: the same seed then ends elsewhere in the valley)
    solve = jax.jit(lambda k, p: ctl.solve(k, x0, U0, p, iterations))
    (state, info), t_pi = timed(solve, jax.random.PRNGKey(0), params, repeats=3)
    X = np.asarray(rollout(task.problem, x0, state.U, task.params))
    err = task.terminal_error(X)
    print(
        f"{task_name:9s} pi_control: cost {float(info.cost[-1]):10.4f}  terminal error "
        f"{err:.4f}  iterations {iterations:4d}  rollouts "
        f"{iterations * samples:7d}  wall {t_pi:7.2f} s  final ESS "
        f"{float(info.ess[-1]):.1f}"
    )
    variants = [("", pcfg["algo"])]
    if pcfg["algo"].get("covariance", "fixed") != "fixed":
        variants.append(("fixed covariance ", dict(pcfg["algo"], covariance="fixed")))
    for label, acfg in variants if seeds else ():
        c, p_ = pic_runner.build(acfg, task)
        f = jax.jit(lambda k, p, c=c: c.solve(k, x0, U0, p, iterations)[1].cost)
        costs = [float(f(jax.random.PRNGKey(s), p_)[-1]) for s in seeds]
        ratios = np.round(np.divide(costs, float(res.cost)), 3).tolist()
        print(
            f"{task_name:9s} pi_control {label}seeds {list(seeds)}: final cost "
            f"{np.round(costs, 4).tolist()} ({ratios}x iLQG)"
        )
    cost_ratio = float(info.cost[-1]) / float(res.cost)
    rollout_ratio = iterations * samples / max(it * n_alpha, 1)
    print(
        f"{task_name:9s} ratio pi_control / ilqg: cost {cost_ratio:.2f}x, "
        f"wall {t_pi / t_ilqg:.2f}x, rollouts {rollout_ratio:.0f}x"
    )
    return {
        "cost": cost_ratio,
        "error": err,
        "ess": float(info.ess[-1]),
        "wall": t_pi / t_ilqg,
    }


def passive_vs_iterative(samples=None, iterations=None):
    cfg = _cfg(["task=pendulum", "algo=pi_control"])
    samples = samples or cfg["algo"]["samples"]
    iterations = iterations or cfg["algo"]["iterations"]
    task = envs.make_task("pendulum", **cfg["task"])
    x0, U0 = jnp.asarray(task.x0, float), task.initial_controls(jnp.result_type(float))
    for mode in ("passive", "iterative"):
        acfg = dict(cfg["algo"], mode=mode, samples=samples)
        ctl, params = pic_runner.build(acfg, task)
        solve = jax.jit(lambda k, c=ctl, p=params: c.solve(k, x0, U0, p, iterations))
        (_, info), wall = timed(solve, jax.random.PRNGKey(0))
        c = np.asarray(info.cost)
        marks = [0, iterations // 10, iterations // 2, iterations - 1]
        used = [(m + 1) * samples for m in marks]
        print(
            f"pendulum {mode:9s}: cost after {used} rollouts "
            f"= {np.round(c[marks], 2).tolist()}  ({wall:.2f} s)"
        )


def risk_sensitivity(samples):
    A, G, Q, R, Qf, c, dt, T = 0.5, 1.0, 1.0, 1.0, 1.0, 0.6, 0.02, 50
    prob = Problem(
        dynamics=lambda x, u, t, p: A * x + G * u,
        cost=lambda x, u, t, p: 0.5 * Q * x @ x + 0.5 * R * u @ u,
        terminal_cost=lambda x, p: 0.5 * Qf * x @ x,
        n_state=1,
        n_control=1,
        horizon=T,
        dt=dt,
        noise=lambda x, u, t, p: jnp.array([[c]]),
    )
    # Iterative form (4.6): sampling around the drift v_bar, controls R^-1 A v_bar.
    cfg = pc.PIControlConfig(
        n_samples=samples,
        mode="iterative",
        state_dependent_G=False,
        risk_sensitive=True,
    )
    ctl = pc.make_pi_control(cfg, prob, None, jnp.ones(1))
    for gamma in (1e12, 4.0, 1.0, 0.6, 0.4, 0.3):
        M = G * G / R - c * c / gamma  # eq. 2.118
        p = Qf
        h = dt / 50
        for _ in range(T * 50):  # -p' = Q + 2 A p - M p^2 (RK4)
            f = lambda v, M=M: Q + 2 * A * v - M * v * v
            k1 = f(p)
            k2 = f(p + h * k1 / 2)
            k3 = f(p + h * k2 / 2)
            k4 = f(p + h * k3)
            p += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        params = pc.pi_control_params(0.1, gamma)
        try:
            ctl.check(params)
        except ValueError as e:
            print(f"gamma {gamma:8.3g}: refused before any work: {str(e)[:90]}...")
            continue
        st, _ = jax.jit(
            lambda k, p_=params: ctl.solve(k, jnp.ones(1), jnp.zeros((T, 1)), p_, 8)
        )(jax.random.PRNGKey(0))
        u_pi = float(st.U[0, 0])
        print(
            f"gamma {gamma:8.3g}: M = {M:.3f}  u*(x0) path integral {u_pi:8.4f}"
            f"  risk-sensitive Riccati {-G * p / R:8.4f}"
        )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=None)
    ap.add_argument("--iterations", type=int, default=None)
    ap.add_argument("--seeds", default="", help="e.g. 0,1,2: final cost per seed")
    args = ap.parse_args()
    seeds = tuple(int(s) for s in args.seeds.split(",") if s)
    # issue 11's acceptance: cost ratio, terminal error [rad or state norm], ESS,
    # wall ratio
    limits = {"pendulum": 1.2, "cartpole": 1.5}
    rows = {n: compare(n, args.samples, args.iterations, seeds) for n in limits}
    passive_vs_iterative(args.samples, args.iterations)
    risk_sensitivity(16384)
    print(
        "acceptance (pi_control / ilqg, this run; limits: cost 1.2x pendulum, "
        "1.5x cart-pole, terminal error < 0.05, ESS >= 10, wall <= 5x)"
    )
    for n, r in rows.items():
        ok = (
            r["cost"] <= limits[n]
            and r["error"] < 0.05
            and r["ess"] >= 10
            and r["wall"] <= 5
        )
        print(
            f"{n:9s} cost ratio {r['cost']:.3f}x  terminal error {r['error']:.4f}  "
            f"final ESS {r['ess']:.1f}  wall ratio {r['wall']:.2f}x  "
            f"{'met' if ok else 'NOT met'}"
        )


if __name__ == "__main__":
    main()
