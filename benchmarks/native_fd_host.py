"""``native_fd`` 's host function: one reused ``MjData`` against a new one per call.

The host callback behind ``derivatives="native_fd"`` evaluates
``mujoco.mjd_transitionFD`` at every point of a trajectory, once per solver
iteration. It now keeps its ``MjData`` from call to call and resets it at each
(``mj_resetData``); the reference, in this process, is what it did before: a
new ``MjData`` per call and the state written through ``data.qpos`` etc. at
every point. Both give the same Jacobians bit for bit (checked here, on models
with and without constraint rows); printed last, the reused host's time per
call over the reference's, for each task's default horizon.

Usage: ``python benchmarks/native_fd_host.py [--tasks pendulum finger_flex]
[--calls 200] [--repeats 5]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def reference_host(model, eps):
    """The host function as it was: a new ``MjData`` per call."""
    import mujoco

    def host(X, U):
        N, n, m = X.shape[0], X.shape[1], U.shape[1]
        A, B = np.zeros((N, n, n)), np.zeros((N, n, m))
        data = mujoco.MjData(model)
        for i in range(N):
            data.qpos[:] = X[i, : model.nq]
            data.qvel[:] = X[i, model.nq : model.nq + model.nv]
            if model.na:
                data.act[:] = X[i, model.nq + model.nv :]
            data.ctrl[:] = U[i]
            mujoco.mjd_transitionFD(model, data, eps, True, A[i], B[i], None, None)
        return A, B

    return host


def best_per_call(host, X, U, calls: int, repeats: int) -> float:
    """The fastest of ``repeats`` means over ``calls`` calls (seconds)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            host(X, U)
        times.append((time.perf_counter() - t0) / calls)
    return min(times)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", nargs="+", default=["pendulum", "finger_flex"])
    parser.add_argument("--calls", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=5)
    a = parser.parse_args(argv)

    from pijax import envs
    from pijax.trajopt import derivatives

    rng = np.random.default_rng(0)
    ratios = []
    for name in a.tasks:
        task = envs.make_task(name)
        p, model = task.problem, task.problem.native.model
        T = p.horizon
        X = np.asarray(task.x0) + 0.3 * rng.standard_normal((T, p.n_state))
        U = rng.standard_normal((T, p.n_control))
        new = derivatives._native_fd_host(model, derivatives.FD_EPS)
        old = reference_host(model, derivatives.FD_EPS)
        same = all(
            np.array_equal(x, y)
            for _ in range(3)  # repeated calls: nothing carries between them
            for x, y in zip(new(X, U), old(X, U), strict=True)
        )
        calls = max(1, a.calls * 200 // (T * model.nv))
        t_new = best_per_call(new, X, U, calls, a.repeats)
        t_old = best_per_call(old, X, U, calls, a.repeats)
        ratios.append(t_new / t_old)
        print(
            f"{name}: T={T}, nv={model.nv}: reused {t_new * 1e3:.3f} ms/call, "
            f"new MjData per call {t_old * 1e3:.3f} ms/call, bitwise equal: {same}"
        )
    text = ", ".join(f"{n} {r:.2f}" for n, r in zip(a.tasks, ratios, strict=True))
    print(f"ratio reused / new-MjData-per-call (same process): {text}")


if __name__ == "__main__":
    main()
