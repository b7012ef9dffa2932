"""``python -m pijax.experiments.finger``: the finger study's command line
(:mod:`pijax.experiments.finger`)."""

from __future__ import annotations

import argparse
import pathlib
import sys
import time

import jax
import numpy as np
from pijax.envs.finger import closed_loop_study
from pijax.experiments import finger
from pijax.experiments.finger.figures import (
    plot_closed_loop,
    plot_excursions,
    plot_postures,
    plot_tensions,
    plot_torques,
)
from pijax.experiments.finger.report import (
    _write_text,
    comparison_markdown,
    multistart_markdown,
)
from pijax.experiments.finger.study import (
    BEST_START,
    MODEL_LABEL,
    MODELS,
    TASK_NAMES,
    best_start,
    multistart,
    solve_case,
)
from pijax.runner.io import with_provenance, write_json


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m pijax.experiments.finger",
        description=finger.__doc__.split("\n")[0],
    )
    ap.add_argument("--out", default="results/finger")
    ap.add_argument("--tasks", nargs="+", default=list(TASK_NAMES))
    ap.add_argument("--models", nargs="+", default=list(MODELS))
    ap.add_argument(
        "--derivatives", default="native_fd", choices=("native_fd", "autodiff")
    )
    ap.add_argument("--compare", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument("--rollouts", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--starts", type=int, default=0, help="multi-start study first")
    ap.add_argument("--algos", nargs="+", default=["ilqg"], help="of the study")
    ap.add_argument(
        "--start-ids", nargs="+", type=int, default=None, help="instead of --starts"
    )
    ap.add_argument("--precision", default="float64", choices=("float64", "float32"))
    ap.add_argument("--figures", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument(
        "--init", default="zero", choices=("zero", "best"), help="figures' start"
    )
    args = ap.parse_args(argv)

    jax.config.update("jax_enable_x64", args.precision == "float64")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.starts > 0 or args.start_ids:
        multistart(
            args.tasks,
            args.models,
            args.starts,
            args.derivatives,
            out,
            args.algos,
            args.start_ids,
        )
    if not args.figures:
        readme = out / "README.md"
        if readme.exists():  # refresh the study's section, keep the figures' part
            head = readme.read_text().split("## Several starts")[0].rstrip("\n")
            _write_text(readme, head + "\n\n" + multistart_markdown(out))
        return 0
    if args.precision != "float64":
        raise SystemExit("the figures are float64 (--precision float64)")
    other = "autodiff" if args.derivatives == "native_fd" else "native_fd"
    t_start = time.perf_counter()
    cases, studies, compare = {}, {}, {}
    for task_name in args.tasks:
        cases[task_name], studies[task_name], compare[task_name] = {}, {}, {}
        for model in args.models:
            U0 = best_start(out, task_name, model)[1] if args.init == "best" else None
            task, res, info = solve_case(task_name, model, args.derivatives, U0)
            info["start"] = BEST_START if U0 is not None else 0
            print(
                f"{task_name} / {model} / {args.derivatives}: {info['iterations']} it "
                f"({info['status']}), {1e3 * info['time_per_iteration_s']:.1f} ms/it, "
                f"errors {info['joint_errors_rad']}",
                flush=True,
            )
            cases[task_name][model] = (task, res, info)
            title = f"{task_name}, {MODEL_LABEL[model]}"
            stem = out / f"{task_name}_{model}"
            plot_postures(f"{stem}_postures.png", task, res.X, title)
            plot_excursions(f"{stem}_excursions.png", task, res.X, title)
            plot_tensions(f"{stem}_tensions.png", task, res.X, title)
            plot_torques(f"{stem}_torques.png", task, res.X, title)
            key = jax.random.PRNGKey(args.seed)
            studies[task_name][model] = closed_loop_study(task, res, key, args.rollouts)
            if args.compare:
                _, _, info2 = solve_case(task_name, model, other, U0)
                compare[task_name][model] = info2
                print(
                    f"  {other}: {info2['iterations']} it ({info2['status']}), "
                    f"{1e3 * info2['time_per_iteration_s']:.1f} ms/it, "
                    f"errors {info2['joint_errors_rad']}",
                    flush=True,
                )
        plot_closed_loop(
            out / f"{task_name}_closed_loop.png", studies[task_name], task_name
        )
    wall = time.perf_counter() - t_start
    metrics = {
        task_name: {
            model: {
                **info,
                "second_provider": compare[task_name].get(model),
                "closed_loop": {
                    mode: {k: v for k, v in s.items() if k != "errors"}
                    | {"joint_rms": np.asarray(s["joint_rms"]).tolist()}
                    for mode, s in studies[task_name][model].items()
                },
            }
            for model, (_, _, info) in cases[task_name].items()
        }
        for task_name in cases
    }
    metrics["wall_time_s"] = wall
    write_json(out / "metrics.json", with_provenance(metrics))
    md = comparison_markdown(
        cases, studies, compare if args.compare else {}, wall, args.rollouts
    )
    md = md + "\n" + multistart_markdown(out)
    _write_text(out / "README.md", md)
    print(f"wrote {out} in {wall:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
