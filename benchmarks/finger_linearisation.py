"""Where the finger's time goes: MJX with / without joint limits, AD vs native FD.

    PYTHONPATH=. python benchmarks/finger_linearisation.py [--repeats 5]

Flexing task (model A, horizon 80, float64, CPU). For joint limits on and off
it times (i) a rollout of 80 ``mjx.step`` calls (the forward pass), (ii) one
linearisation of the trajectory with ``autodiff`` (``jacfwd`` of ``mjx.step``,
``vmap`` over time) and with ``native_fd`` (``mjd_transitionFD`` on the host);
every time is printed as a ratio to the native-FD linearisation with limits,
measured in this process (compile times are excluded: one warm-up call each).
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from pijax.envs import finger  # noqa: E402

import pijax  # noqa: F401, E402  (XLA flags before any JAX computation)
from pijax.trajopt import Expansion, linearize, rollout  # noqa: E402


def _time(fn, repeats: int) -> float:
    jax.block_until_ready(fn())  # compile / warm up
    t0 = time.perf_counter()
    for _ in range(repeats):
        jax.block_until_ready(fn())
    return (time.perf_counter() - t0) / repeats


def _measure(limits: bool, repeats: int, rng) -> dict:
    task = finger.finger_flex(joint_limits=limits)
    p, params, e = task.problem, task.params, Expansion(1, 0)
    U = jnp.asarray(rng.uniform(0.0, 0.1, (p.horizon, 7)))
    x0 = jnp.asarray(task.x0)
    roll = jax.jit(lambda x0, U: rollout(p, x0, U, params))
    X = roll(x0, U)
    tag = "limits" if limits else "no limits"
    out = {f"rollout ({tag})": _time(lambda: roll(x0, U), repeats)}
    for d in ("autodiff", "native_fd"):
        f = jax.jit(lambda X, U, d=d: linearize(p, X, U, params, e, d).fx)
        out[f"linearise {d} ({tag})"] = _time(lambda f=f: f(X, U), repeats)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    jax.config.update("jax_enable_x64", True)
    rng = np.random.default_rng(0)
    times = {}
    for limits in (True, False):
        times.update(_measure(limits, args.repeats, rng))
    ref = times["linearise native_fd (limits)"]
    print(f"{'what':38s} {'ms':>9s} {'ratio':>7s}")
    for k, v in times.items():
        print(f"{k:38s} {1e3 * v:9.2f} {v / ref:7.2f}")
    r = times["rollout (limits)"] / times["rollout (no limits)"]
    print(f"MJX rollout, limits / no limits: {r:.2f}x")
    for d in ("autodiff", "native_fd"):
        r = times[f"linearise {d} (limits)"] / times[f"linearise {d} (no limits)"]
        print(f"{d} linearisation, limits / no limits: {r:.2f}x")


if __name__ == "__main__":
    main()
