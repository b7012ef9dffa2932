"""A 16-point sweep of PI2's exploration noise: one vmapped ``+grid`` call
against the equivalent Hydra multirun (``-m``, one job per point), from the
CLI, in fresh processes, with the same per-point outputs.

The multirun compiles and runs each point on its own; the grid compiles once
and runs all points in one call (:mod:`pijax.runner.grid`). Both write
``metrics.json`` and plots per point; the final costs are checked to agree.
Writing the per-point outputs (two PNG plots each) costs the same in both and
bounds the end-to-end speed-up, so the sweep itself is also timed in-process:
one :func:`pijax.engine.run_batched` call with ``grid=True`` against one call
per point with a freshly built learner (what each multirun job compiles).

The last line is the end-to-end speed-up, multirun wall time / grid wall time.

Usage: ``python benchmarks/grid_sweep.py [--points 16] [--task reach_1dof]
[--runs 4] [--updates 100]``
"""

from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np


def cli(args: list[str]) -> float:
    t = time.perf_counter()
    r = subprocess.run(
        [sys.executable, "-m", "pijax.runner.run", *args],
        capture_output=True,
        text=True,
    )
    if r.returncode != 0:
        raise SystemExit(r.stderr)
    return time.perf_counter() - t


def engine_only(args, noise: list[float]) -> tuple[float, float]:
    """Seconds for one engine call per point vs one grid call (compiles included)."""
    from pijax import engine, envs
    from pijax.pi2 import PI2Config, make_pi2, pi2_params

    task = envs.make_task(args.task)
    kw = dict(seed=0, runs=args.runs, updates=args.updates)
    t = time.perf_counter()
    for v in noise:  # a multirun job builds (and so compiles) its own learner
        engine.run_batched(make_pi2(PI2Config(), task), task, pi2_params(v), **kw)
    sep_s = time.perf_counter() - t
    t = time.perf_counter()
    stacked = engine.stack_params([pi2_params(v) for v in noise])
    engine.run_batched(make_pi2(PI2Config(), task), task, stacked, grid=True, **kw)
    return sep_s, time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=16)
    ap.add_argument("--task", default="reach_1dof")
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--updates", type=int, default=100)
    ap.add_argument("--skip-engine", action="store_true")
    args = ap.parse_args()

    noise = [float(f"{v:.4g}") for v in np.geomspace(0.003, 0.3, args.points)]
    values = ",".join(str(v) for v in noise)
    common = [
        f"task={args.task}",
        f"runs={args.runs}",
        f"updates={args.updates}",
        "progress=false",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        grid_s = cli(
            [*common, f"+grid.algo.noise=[{values}]", f"hydra.run.dir={tmp / 'g'}"]
        )
        multi_s = cli(
            ["-m", *common, f"algo.noise={values}", f"hydra.sweep.dir={tmp / 'm'}"]
        )
        worst = 0.0
        dirs = json.loads((tmp / "g" / "grid.json").read_text())["dirs"]
        for name in dirs:
            a = json.loads((tmp / "g" / name / "metrics.json").read_text())
            # a multirun's job folder: <sweep dir>/<task>/<algo>/<overrides>
            job = tmp / "m" / args.task / "pi2" / name
            b = json.loads((job / "metrics.json").read_text())
            rel = abs(a["final_cost_mean"] / b["final_cost_mean"] - 1.0)
            worst = max(worst, rel)
    print(
        f"{args.points} points of algo.noise on {args.task}, {args.runs} runs x "
        f"{args.updates} updates each (float32), fresh processes"
    )
    print(f"max relative difference of the final costs: {worst:.1e}")
    assert worst < 1e-3, "grid and multirun disagree"
    if not args.skip_engine:
        sep_s, grid_call_s = engine_only(args, noise)
        print(
            f"sweep only, in-process: {args.points} run_batched calls "
            f"{sep_s:.1f} s, one grid call {grid_call_s:.1f} s: "
            f"{sep_s / grid_call_s:.1f}x"
        )
    print(f"multirun (-m, {args.points} jobs): {multi_s:7.1f} s")
    print(f"vmapped grid (+grid, 1 call)   : {grid_s:7.1f} s")
    print(f"speed-up multirun / grid = {multi_s / grid_s:.1f}x")


if __name__ == "__main__":
    main()
