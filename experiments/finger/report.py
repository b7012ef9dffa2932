"""The finger study's two Markdown reports: the comparison of the two
moment-arm models (``README.md``) and the multi-start study's section."""

from __future__ import annotations

import json
import pathlib

import numpy as np
from pijax.envs.finger import JOINTS, TENDONS
from pijax.experiments.finger.study import BEST_START, MODEL_LABEL
from pijax.runner.io import _atomic_write


def _peaks(rec, names) -> np.ndarray:
    return np.array([rec["peak_tension_N"][t] for t in names])


def _cosine(a, b) -> float:
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))


def _top(rec, k: int = 3) -> list:
    p = rec["peak_tension_N"]
    return sorted(p, key=p.get, reverse=True)[:k]


def _J(rec) -> str:
    return f"{rec['J']:.6g}" if "J" in rec else "-"


def _excess(rec) -> str:
    """The largest angle past a joint's range [deg] (``-``: not recorded)."""
    e = rec.get("limit_excess_deg")
    return "-" if e is None else f"{max(e.values()):.2g}"


def multistart_markdown(out) -> str:
    """Best and spread of the final costs per task / model / precision / algo,
    every float64 solve, and the recruitment at each model's best solution."""
    rows = []
    for path in sorted(pathlib.Path(out).glob("multistart_*.json")):
        rows += json.loads(path.read_text())
    if not rows:
        return ""
    lines = [
        "## Several starts",
        "",
        "Start 0: zero commands; start i > 0: uniform commands in [0, 0.3] "
        "(seed i). iLQG uses `native_fd`; DDP and SDDP `native_fd2` (the "
        "dynamics Hessians by differences of `mjd_transitionFD`'s Jacobians, "
        "one-sided where a perturbation crosses a joint limit; on this model "
        "f_ux = f_uu = 0: an Euler step is linear in the commands). `objective` "
        "is what each algorithm minimises: the deterministic cost J for DDP, J "
        "plus the motor-noise term 1/2 sum c' S c (eq. 8.7) for iLQG and SDDP, "
        "so only J compares across algorithms. Each precision's own numbers "
        "(float32 solves end where float32 can no longer resolve a decrease, "
        "status `stalled`); `-`: a record from before J was recorded. "
        "`past range`: the largest angle by which any joint leaves its range "
        "over the movement [deg] (the cost's joint-range barrier, "
        "`task.limit_weight`).",
        "",
        "| task | model | precision | algo | starts | best objective (start) | "
        "J there | worst objective | spread (worst/best - 1) | statuses | "
        "past range at best [deg] | FDS peak at best [N] | top three tendons "
        "at best |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    order = {"ilqr": 0, "ilqg": 1, "ddp": 2, "sddp": 3}
    keys = sorted(
        {(r["task"], r["model"], r["dtype"], r["algo"]) for r in rows},
        key=lambda k: (k[:3], order.get(k[3], 9)),
    )
    for key in keys:
        group = [
            r for r in rows if (r["task"], r["model"], r["dtype"], r["algo"]) == key
        ]
        costs = np.array([r["cost"] for r in group])
        b = group[int(np.argmin(costs))]
        statuses = ", ".join(
            f"{s} {sum(r['status'] == s for r in group)}"
            for s in sorted({r["status"] for r in group})
        )
        lines.append(
            f"| {key[0]} | {key[1]} | {key[2]} | {key[3]} | {len(group)} | "
            f"{costs.min():.6g} ({b['start']}) | {_J(b)} | {costs.max():.6g} | "
            f"{costs.max() / costs.min() - 1:.3g} | {statuses} | {_excess(b)} | "
            f"{b['peak_tension_N']['FDS']:.3g} | {' > '.join(_top(b))} |"
        )
    f64 = sorted(
        (r for r in rows if r["dtype"] == "float64"),
        key=lambda r: (r["task"], r["model"], r["start"], order.get(r["algo"], 9)),
    )
    lines += [
        "",
        "Every float64 solve (200 iterations at most; wall time on a shared "
        "2-core machine, as loaded as it was when the record was written, and "
        "the first solve of each task / model / algorithm includes its "
        "compilation):",
        "",
        "| task | model | start | algo | objective | J | iterations | status | "
        "past range [deg] | wall [s] | top three tendons |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in f64:
        lines.append(
            f"| {r['task']} | {r['model']} | {r['start']} | {r['algo']} | "
            f"{r['cost']:.6g} | {_J(r)} | {r['iterations']} | {r['status']} | "
            f"{_excess(r)} | {r['wall_s']:.0f} | {' > '.join(_top(r))} |"
        )
    lines += [
        "",
        "Recruitment at each model's lowest J over all starts and algorithms "
        "(float64):",
        "",
    ]
    scored = [r for r in f64 if "J" in r]
    for task_name in sorted({r["task"] for r in scored}):
        best, pool = {}, {}
        for model in sorted({r["model"] for r in scored if r["task"] == task_name}):
            pool[model] = [
                r for r in scored if (r["task"], r["model"]) == (task_name, model)
            ]
            best[model] = min(pool[model], key=lambda r: r["J"])
        desc = "; ".join(
            f"{m}: {b['algo']} start {b['start']}, J {b['J']:.6g}, "
            f"{' > '.join(_top(b, 4))}"
            for m, b in best.items()
        )
        line = f"- {task_name}: {desc}"
        if len(best) == 2:
            (a, b), peaks = best.values(), lambda r: _peaks(r, TENDONS)
            same = set(_top(a)) == set(_top(b))
            line += (
                f"; cosine similarity of the peak-tension vectors "
                f"{_cosine(peaks(a), peaks(b)):.2f}; the models recruit "
                f"differently: **{_top(a) != _top(b)}** (criterion: the ordered "
                f"top three differ; as sets they are "
                f"{'the same' if same else 'different'})"
            )
            for m, r in best.items():  # other near-best solutions of one model
                near = [q for q in pool[m] if q is not r and q["J"] <= 1.25 * r["J"]]
                if near:
                    cos = [_cosine(peaks(r), peaks(q)) for q in near]
                    line += (
                        f"; {m}'s {len(near)} other solutions within 25 % of its "
                        f"best J: cosine to it {min(cos):.2f}-{max(cos):.2f}"
                    )
            line += "."
        lines.append(line)
    return "\n".join(lines) + "\n"


def _direction(mm: float, tol: float = 0.05) -> str:
    if mm < -tol:
        return "shortens"
    if mm > tol:
        return "lengthens"
    return "~0"


def comparison_markdown(
    cases: dict, studies: dict, compare: dict, wall: float, rollouts: int = 100
) -> str:
    """The Markdown report of every case (see the module docstring)."""
    starts = {info["start"] for case in cases.values() for _, _, info in case.values()}
    w_L = {
        float(t.params["w_L"]) for case in cases.values() for t, _, _ in case.values()
    }
    best = starts == {BEST_START}
    lines = [
        "# Index finger (thesis ch. 8): iLQG on two moment-arm models",
        "",
        "Generated by `python -m pijax.experiments.finger"
        + (" --init best" if best else "")
        + "` "
        + (
            "(each iLQG solve starts from its case's lowest-J controls in the "
            "multi-start study below) "
            if best
            else "(each iLQG solve starts from zero commands) "
        )
        + f"(wall time {wall:.0f} s, CPU, float64). Model: `envs/finger.py` "
        "(MJX, 3 hinges with joint limits, 7 fixed tendons, eq. 8.10 tension "
        "dynamics, tau = 0.04 s, dt = 5 ms, joint damping 0.005 N m s/rad, no "
        "gravity). Cost: terminal posture (w_T = 1000) and velocity (w_v = 1) plus "
        "1/2 |u|^2 on the normalised commands u = F / F_max in [0, 1] and the "
        "joint-range barrier 1/2 w_L |e(q)|^2 at every state (e: the angles past "
        f"the ranges, w_L = {', '.join(f'{w:g}' for w in sorted(w_L))}; MuJoCo's "
        "soft limits alone let a joint through at dt = 5 ms); iLQG with box-QP, "
        "multiplicative motor noise s = 0.1.",
        "",
    ]
    for task_name in cases:
        lines += [f"## {task_name}", ""]
        lines += [
            "| model | derivatives | iterations | status | time / iteration [ms] | "
            "MCP err [rad] | PIP err [rad] | DIP err [rad] | min control | "
            "past range [deg] |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for model, (_, _, info) in cases[task_name].items():
            rows = [info] + ([compare[task_name][model]] if compare else [])
            for r in rows:
                e = r["joint_errors_rad"]
                lines.append(
                    f"| {model} | {r['derivatives']} | {r['iterations']} | "
                    f"{r['status']} | {1e3 * r['time_per_iteration_s']:.1f} | "
                    + " | ".join(f"{e[j]:+.2e}" for j in JOINTS)
                    + f" | {r['min_control']:.3g} | {_excess(r)} |"
                )
        lines += ["", "Peak tension [N] (time [ms]) and excursion at the end [mm]:", ""]
        lines += [
            "| tendon | "
            + " | ".join(
                f"{m}: peak [N] @ ms | {m}: excursion [mm]" for m in cases[task_name]
            )
            + " |",
            "|---|" + "---|---|" * len(cases[task_name]),
        ]
        for t in TENDONS:
            cells = []
            for _, _, info in cases[task_name].values():
                p, pt = info["peak_tension_N"][t], info["peak_tension_time_s"][t]
                x = info["final_excursion_mm"][t]
                cells += [f"{p:.3g} @ {1e3 * pt:.0f}", f"{x:+.2f} ({_direction(x)})"]
            lines.append(f"| {t} | " + " | ".join(cells) + " |")
        lines += ["", "Observations checked:", ""]
        for model, (_, _, info) in cases[task_name].items():
            x = info["final_excursion_mm"]
            flex_short = x["FDP"] < 0 and x["FDS"] < 0
            ext_long = x["EI"] > 0 and x["EC"] > 0
            lines.append(
                f"- {MODEL_LABEL[model]}: FDP and FDS shorten: **{flex_short}**; "
                f"EI and EC lengthen: **{ext_long}**; LUM / RI / UI: "
                + ", ".join(_direction(x[t]) for t in ("LUM", "RI", "UI"))
                + "."
            )
        if len(cases[task_name]) == 2:
            (_, _, a), (_, _, b) = cases[task_name].values()
            pa = np.array([a["peak_tension_N"][t] for t in TENDONS])
            pb = np.array([b["peak_tension_N"][t] for t in TENDONS])
            rank_a = [TENDONS[i] for i in np.argsort(-pa)]
            rank_b = [TENDONS[i] for i in np.argsort(-pb)]
            cos = float(pa @ pb / (np.linalg.norm(pa) * np.linalg.norm(pb)))
            lines.append(
                "- Recruitment (tendons by peak tension): A "
                + " > ".join(rank_a[:4])
                + "; B "
                + " > ".join(rank_b[:4])
                + f"; cosine similarity of the peak-tension vectors {cos:.2f}; "
                f"the models recruit differently: **{rank_a[:3] != rank_b[:3]}** "
                "(top three differ)."
            )
        lines += [
            "",
            f"Closed loop (u* + K (x - x*)) vs open loop (u*), {rollouts} noisy ",
        ]
        lines[-1] += "rollouts, terminal posture error [rad]:"
        lines += [
            "",
            "| model | mode | mean | std | median | p95 | max | "
            "MCP / PIP / DIP rms | min control |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for model, st in studies[task_name].items():
            for mode in ("closed_loop", "open_loop"):
                s = st[mode]
                rms = " / ".join(f"{v:.2e}" for v in s["joint_rms"])
                lines.append(
                    f"| {model} | {mode.replace('_', ' ')} | {s['mean']:.2e} | "
                    f"{s['std']:.2e} | {s['median']:.2e} | {s['p95']:.2e} | "
                    f"{s['max']:.2e} | {rms} | {s['min_control']:.3g} |"
                )
        lines.append("")
    return "\n".join(lines)


def _write_text(path, text: str) -> None:
    _atomic_write(path, lambda fh: fh.write(text.encode()))
