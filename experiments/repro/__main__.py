"""``python -m pijax.experiments.repro``: thesis section 6.4 from the command
line (usage: :mod:`pijax.experiments.repro`)."""

from __future__ import annotations

import argparse
import pathlib
import sys

from pijax.experiments.repro import tuning
from pijax.experiments.repro.study import fig6_1, fig6_2, fig6_3
from pijax.experiments.repro.summary import summary


def _all(args) -> None:
    out = pathlib.Path(args.out)
    kw = {"runs": args.runs, "updates": args.updates, "seed": args.seed}
    fig6_1(out, **kw), fig6_2(out, **kw), fig6_3(out, **kw)
    summary(out, args)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m pijax.experiments.repro")
    parser.add_argument(
        "what", choices=["fig6_1", "fig6_2", "fig6_3", "all", "summary", "tune"]
    )
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--updates", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="results")
    parser.add_argument("--task", default="viapoint_1dof", help="tune: task name")
    parser.add_argument("--dof", type=int, default=None, help="tune: viapoint_ndof DOF")
    parser.add_argument("--algos", default="pi2,reinforce,gpomdp,enac,fd,power")
    args = parser.parse_args(argv)
    if args.runs < 1 or args.updates < 1:
        parser.error("--runs and --updates must be >= 1")
    kw = {"runs": args.runs, "updates": args.updates, "seed": args.seed}
    if args.what == "tune":
        overrides = [f"task.dof={args.dof}"] if args.dof is not None else []
        for a in args.algos.split(","):
            tuning.tune(args.task, a, overrides=overrides, **kw)
        return
    if args.what == "all":
        _all(args)
        return
    if args.what == "summary":
        summary(args.out, args)
        return
    {"fig6_1": fig6_1, "fig6_2": fig6_2, "fig6_3": fig6_3}[args.what](args.out, **kw)


if __name__ == "__main__":
    sys.exit(main())
