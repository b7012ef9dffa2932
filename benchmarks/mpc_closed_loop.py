"""Receding-horizon control measured as control: real-time factor, push recovery, cost.

    PYTHONPATH=. python benchmarks/mpc_closed_loop.py [--steps 150] [--horizon 50]
        [--systems pendulum,cartpole,cart_double_pendulum] [--planners ilqg,fddp,mppi]
        [--backend native|mjx] [--gpu]

Each system starts 0.1 rad from upright (the pendulum, the cart-pole's pole,
the double pendulum's first link) and is held there for ``--steps`` control
steps; at the middle step a push adds an angular velocity (``PUSH``: 1 rad/s
on the pole, 0.5 rad/s on the double pendulum's first link). Planners re-plan
over ``--horizon`` steps at every control step from the measured state, warm
started by the shifted plan:

* ``ilqg``: :func:`pijax.trajopt.make_mpc` with ``variant="ilqg"`` (on the
  double pendulum, which has no noise model, iLQG's terms vanish: iLQR),
* ``fddp``: ``make_mpc`` with ``variant="fddp"``, warm-started with the
  shifted plan's states too,
  both at most ``--iterations`` (10) solver iterations a step,
* ``mppi``: :func:`pijax.mppi.make_mppi`, 256 samples, one update a step,
  noise half the control box (the runner's tuned rule), knots every 10 steps,
  temperature for an effective sample size of 10 %.

Two loops per planner:

* ``native``: the plant is native MuJoCo (``mj_step`` of the task's MJCF), a
  Python loop calling the planner's jitted re-plan once per control step: the
  rate a controller of the simulated robot achieves. The push is applied to
  ``qvel``.
* ``scan``: the whole closed loop as one jitted ``lax.scan`` (``make_mpc`` /
  MPPI's ``mpc``) on the planner's own model with the same push: the rate
  without Python and host round trips.

Real-time factor = simulated time / wall time (above 1: faster than real
time), compile excluded (the first call is a warm-up). Survived: every link
within 0.1 rad of upright at the end and never beyond pi/2 after the push.
Cost: the task's running cost ``sum dt l(x, u)`` along the native loop.

``--backend native`` (default): the planners' models are each task's default
on CPU (pendulum, cart-pole: one MJX step with MuJoCo's finite-difference
derivatives ``native_fd``; the RK4 double pendulum: its exact pure-JAX twin
with autodiff). ``--backend mjx``: derivatives by autodiff through the MJX
step (``mjx_autodiff``; the double pendulum stepped by MJX too: its compile
takes minutes on a CPU). ``--gpu`` requires a GPU backend and implies
``mjx``. Timings of one machine only compare with each other (the last lines).
"""

from __future__ import annotations

import argparse
import sys
import time

import jax

import pijax  # noqa: F401  (XLA flags before any JAX computation)

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from pijax.envs import trajopt_tasks  # noqa: E402

from pijax import mppi  # noqa: E402
from pijax.trajopt import SolverConfig, make_mpc, make_solver, solver_params  # noqa: E402
from pijax.trajopt.mpc import shift  # noqa: E402
from pijax.trajopt.problem import rollout, running_cost, step  # noqa: E402

TILT = 0.1
# system -> (velocity index pushed, push [rad/s], angle rows and their upright)
PUSH = {
    "pendulum": (1, 1.0),
    "cartpole": (3, 1.0),
    "cart_double_pendulum": (4, 0.5),
}
MPPI_NOISE = {"pendulum": 1.0, "cartpole": 5.0, "cart_double_pendulum": 15.0}


def system(name: str, horizon: int, backend: str):
    """``(task, x0, angles(X) -> [N, links] errors from upright, MjModel)``."""
    if name == "pendulum":
        task = trajopt_tasks.pendulum(horizon=horizon)
        x0 = np.array([np.pi + TILT, 0.0])

        def angles(X):
            return X[:, :1] - np.pi

    elif name == "cartpole":
        task = trajopt_tasks.cartpole(horizon=horizon)
        x0 = np.array([0.0, np.pi + TILT, 0.0, 0.0])

        def angles(X):
            return X[:, 1:2] - np.pi

    elif name == "cart_double_pendulum":
        dyn = "mjx" if backend == "mjx" else "jax"
        task = trajopt_tasks.cart_double_pendulum(horizon=horizon, dynamics=dyn)
        x0 = np.array([0.0, TILT, 0.0, 0.0, 0.0, 0.0])

        def angles(X):
            return np.stack([X[:, 1], X[:, 1] + X[:, 2]], axis=1)

    else:
        raise ValueError(f"unknown system {name!r}; valid: {', '.join(PUSH)}")
    return task, x0, angles, trajopt_tasks.load_model(name)


def planners(task, name: str, iterations: int, backend: str, steps: int, push):
    """``{planner: (replan(carry, x) -> (carry, u), carry0(x0), scan(x0))}``."""
    p, params = task.problem, task.params
    sp = solver_params()
    U0 = jnp.zeros((p.horizon, p.n_control))
    deriv = {"derivatives": "mjx_autodiff"} if backend == "mjx" else {}
    idx, dv = push

    def pushed(x, u, t, pp):
        x = step(p, x, u, t, pp)
        return x.at[idx].add(jnp.where(t == steps // 2 - 1, dv, 0.0))

    out = {}
    for variant in ("ilqg", "fddp"):
        config = SolverConfig(variant, max_iterations=iterations, **deriv)
        solver = make_solver(p, config)
        mpc = make_mpc(p, config, steps, plant=pushed)
        if variant == "fddp":

            @jax.jit
            def replan(c, x, solver=solver):
                res = solver(x, c[0], params, sp, c[1])
                return (shift(res.U), shift(res.X)), res.U[0]

            def carry0(x0):
                return U0, rollout(p, jnp.asarray(x0), U0, params)

        else:

            @jax.jit
            def replan(c, x, solver=solver):
                res = solver(x, c, params, sp)
                return shift(res.U), res.U[0]

            def carry0(x0):
                return U0

        def scan(x0, mpc=mpc):
            return mpc(jnp.asarray(x0), U0, params, sp).X

        out[variant] = (replan, carry0, scan)

    cfg = mppi.MPPIConfig(n_samples=256, knot_spacing=10)
    mp = mppi.make_mppi(cfg, p)
    mpar = mppi.mppi_params(MPPI_NOISE[name], ess=0.1)

    @jax.jit
    def mppi_replan(s, x):
        s, _ = mp.update(s, x, mpar, params)
        return s._replace(U=shift(s.U)), s.U[0]

    def mppi_carry0(x0):
        return mp.init(jax.random.PRNGKey(0), U0)

    mppi_scan = jax.jit(
        lambda x0: mp.mpc(
            jax.random.PRNGKey(0), x0, U0, mpar, params, steps,
            plant=lambda x, u, t: pushed(x, u, t, params),
        ).X
    )  # fmt: skip
    out["mppi"] = (mppi_replan, mppi_carry0, lambda x0: mppi_scan(jnp.asarray(x0)))
    return out


def native_loop(model, replan, carry, x0, steps, push, lo, hi):
    """The closed loop on native MuJoCo: ``(X [N+1, n], U [N, m], wall_s)``."""
    import mujoco

    data = mujoco.MjData(model)
    nq = model.nq
    data.qpos[:], data.qvel[:] = x0[:nq], x0[nq:]
    X, U = [np.array(x0, float)], []
    idx, dv = push
    t0 = time.perf_counter()
    for t in range(steps):
        x = np.r_[data.qpos, data.qvel]
        carry, u = replan(carry, jnp.asarray(x))
        u = np.clip(np.asarray(u), lo, hi)
        data.ctrl[:] = u
        mujoco.mj_step(model, data)
        if t == steps // 2 - 1:
            data.qvel[idx - nq] += dv
        X.append(np.r_[data.qpos, data.qvel])
        U.append(u)
    return np.array(X), np.array(U), time.perf_counter() - t0


def survived(err, steps) -> bool:
    after = np.abs(err[steps // 2 :])
    return bool(np.all(np.abs(err[-1]) < 0.1) and np.all(after < np.pi / 2))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--horizon", type=int, default=50)
    ap.add_argument("--iterations", type=int, default=10)
    ap.add_argument("--systems", default=",".join(PUSH))
    ap.add_argument("--planners", default="ilqg,fddp,mppi")
    ap.add_argument("--backend", choices=("native", "mjx"), default="native")
    ap.add_argument("--gpu", action="store_true", help="require a GPU (implies mjx)")
    args = ap.parse_args(argv)
    if args.gpu:
        if jax.default_backend() != "gpu":
            print(f"--gpu: JAX's backend is {jax.default_backend()}, not gpu")
            return 2
        args.backend = "mjx"
    rows = []
    for name in args.systems.split(","):
        task, x0, angles, model = system(name, args.horizon, args.backend)
        p = task.problem
        lo, hi = p.bounds(jnp.float64)
        lo, hi = np.asarray(lo), np.asarray(hi)
        dt = p.dt
        sim_s = args.steps * dt
        push = PUSH[name]
        built = planners(task, name, args.iterations, args.backend, args.steps, push)
        ts = jnp.arange(args.steps)
        cost_of = jax.jit(
            jax.vmap(lambda x, u, t, p=p, pp=task.params: running_cost(p, x, u, t, pp))
        )
        for planner in args.planners.split(","):
            replan, carry0, scan = built[planner]
            t0 = time.perf_counter()  # compile: the first call's arguments, then
            c, _ = replan(carry0(x0), jnp.asarray(x0))  # a returned carry's (its
            jax.block_until_ready(replan(c, jnp.asarray(x0)))  # own layout)
            compile_s = time.perf_counter() - t0
            X, U, wall = native_loop(
                model, replan, carry0(x0), x0, args.steps, push, lo, hi
            )
            cost = float(jnp.sum(cost_of(jnp.asarray(X[:-1]), jnp.asarray(U), ts)))
            ok = survived(angles(X), args.steps)
            jax.block_until_ready(scan(x0))  # compile
            t0 = time.perf_counter()
            Xs = np.asarray(jax.block_until_ready(scan(x0)))
            wall_scan = time.perf_counter() - t0
            ok_scan = survived(angles(Xs), args.steps)
            rows.append((name, planner, sim_s / wall, ok, cost, sim_s / wall_scan,
                         ok_scan, compile_s))  # fmt: skip
            print(
                f"{name:22s} {planner:5s} native loop: real-time factor "
                f"{sim_s / wall:7.2f} ({1e3 * wall / args.steps:.2f} ms a step, dt "
                f"{1e3 * dt:.0f} ms), push survived {ok}, cost {cost:.4f}, final "
                f"angles {np.round(angles(X)[-1], 3).tolist()}; scan: real-time "
                f"factor {sim_s / wall_scan:7.2f}, survived {ok_scan}; re-plan "
                f"compile {compile_s:.1f} s",
                flush=True,
            )
    print(f"backend {args.backend} on {jax.default_backend()}, horizon {args.horizon}, "
          f"{args.steps} steps, push at step {args.steps // 2}")  # fmt: skip
    print(
        "RESULT "
        + "; ".join(
            f"{n}/{pl}: real-time factor {r:.2f} (scan {rs:.2f}), push survived "
            f"{ok} (scan {oks}), cost {c:.4f}"
            for n, pl, r, ok, c, rs, oks, _ in rows
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
