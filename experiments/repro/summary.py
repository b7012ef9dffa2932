"""Thesis section 6.4's claims measured on the saved curves, and
``results/summary.md`` (``python -m pijax.experiments.repro summary``)."""

from __future__ import annotations

import pathlib

import numpy as np
from pijax.experiments.kit import figures, metrics, report
from pijax.experiments.repro.study import BASELINES, PI2_NOTE, _load_curves

# Measured explanations (issue 29), in summary.md.
NOTES: list[str] = [
    "## Measured explanations",
    "",
    "- Fig. 6.1d (2 roll-outs per update), PI2 with the noise tuned for 15",
    "  roll-outs: reach_1dof, 10 runs x 1000 updates, seed 0, mean cost over the",
    "  last 100 updates (initial 1.265e5, optimum 5382): constant noise 1.0",
    "  8.97e4 (the curve random-walks at a level set by the noise: with two",
    "  roll-outs eq. 6.27 puts almost all weight on the better one, so every",
    "  update is a full step of its noise), 0.1 1.83e4, 0.03 1.53e4; with the",
    "  lab's linear annealing, noise 1.0: 1.83e4 without reuse, 1.62e4 with the",
    "  best roll-out of the previous update reused (the thesis's remedy), 1.17e4",
    "  at noise 0.1. So the fluctuation the thesis describes is the noise level;",
    "  the committed Fig. 6.1d runs PI2 with reuse of 1 and annealing.",
    "- reach_1dof (Fig. 6.1c), the claims that fail: final costs of the 10 runs",
    "  (seed 0, 1000 updates; exact optimum 5382): PI2 9374-17230 and one run at",
    "  35439 (mean 1.48e4); REINFORCE, eNAC and FD 8900-9643 with their tuned",
    "  noise of 1e-4 to 1e-2 (near-exact gradient steps on this quadratic cost);",
    "  GPOMDP 1.8e4-3.0e4. PI2 settles near 1.2e4, 2.3x the optimum, above the",
    "  gradient methods, so 'within 2x of the best final' it settles after them.",
    "  PI^BB and CMA-ES (one weight per roll-out, no per-step projection M_t)",
    "  reach 5382 exactly on the same task (results/beyond_thesis): PI2's",
    "  remaining gap comes from its per-time-step update (eqs 6.23-6.25), not",
    "  from the exploration or the tuning. Tuning on 3 runs chose noise 1.0",
    "  (final 1.15e4 on those runs); the 10-run mean is higher by the outlier.",
    "- The learned reaches end near y(0.5 s) = 0.91-0.92, not at g = 1: the exact",
    "  optimum of eq. 6.28 under the lab2010 constants ends at 0.910 (its",
    "  1e5 (g - y_N)^2 against the acceleration and parameter costs); learning",
    "  finds that optimum (fig6_1/summary.md).",
    "- Explicit Euler (the lab's dcp.m) against pijax's semi-implicit Euler, exact",
    "  optima: reach 4439 vs 5382, 1-DOF via-point 1.140e5 vs 1.297e5, 10 DOF",
    "  8493 vs 9016, y(300 ms) 0.2529 vs 0.2533 (envs/kinematic.py); no verdict",
    "  below turns on it.",
    "- The parameter cost's dt factor (in neither the lab code nor Table 6.1):",
    "  without it the 1-DOF via-point optimum passes y(300 ms) = 0.324 instead",
    "  of 0.253 (G = 0.25; the thesis: every algorithm passes through G), so it",
    "  stays (envs/kinematic.py).",
]


def _ratio_to_pi2(sp, key, others=BASELINES) -> tuple[float, str]:
    """``(best other / PI2, best other's name)`` of roll-out count ``key``."""
    cand = {a: sp[a][key] for a in others if a in sp}
    best = min(cand, key=cand.get)
    return metrics.ratio(cand[best], sp["pi2"][key]), best


def _x(r: float) -> str:
    return f"{r:.2g}x" if np.isfinite(r) else "the baseline never settles"


def _holds(ok: bool) -> str:
    return "**holds**" if ok else "**does not hold**"


def _speed_verdict(claim, sp, need: float, key="n2x") -> str:
    r, who = _ratio_to_pi2(sp, key)
    return (
        f"- {claim}: {_holds(r >= need)}. Roll-outs to settle within "
        f"{key[1]}x of the best final cost: PI2 {report._n(sp['pi2'][key])}, "
        f"best of REINFORCE / GPOMDP / eNAC {figures.LABELS[who]} "
        f"{report._n(sp[who][key])} ({_x(r)}; claim: >= {need:g}x)."
    )


def _lowest_verdict(claim, sp, task) -> str:
    fin = {a: sp[a]["final"] for a in ("pi2", *BASELINES) if a in sp}
    low = min(fin, key=fin.get)
    others = ", ".join(f"{figures.LABELS[a]} {report.fmt(v)}" for a, v in fin.items())
    return f"- {claim} ({task}): {_holds(low == 'pi2')}. Final costs: {others}."


def _via_verdict(claim, named_tasks) -> str:
    worst = {}
    for t, r in named_tasks.items():
        for a, c in r.items():
            for key in ("via_error", "via_error_m"):
                if key in c.task_metrics:
                    worst[(t, a)] = float(np.max(c.task_metrics[key]))
    if not worst:
        return f"- {claim}: not measured (no via-point errors saved)."
    (t, a), e = max(worst.items(), key=lambda kv: kv[1])
    ok = e <= 0.05
    return (
        f"- {claim}: {_holds(ok)}. Largest via-point miss over every run of "
        f"every algorithm: {e:.3g} ({figures.LABELS[a]}, {t}; criterion <= 0.05)."
    )


def verdicts(named: dict, two: dict | None, by_dof: dict) -> list[str]:
    """One line per thesis claim of section 6.4, measured on the curves."""
    sp = {t: report.speed(r) for t, r in named.items()}
    lines = []
    if "reach_1dof" in sp:
        lines.append(
            _speed_verdict(
                "6.4.1, Fig. 6.1c: PI2 outperforms the gradient algorithms by an order "
                "of magnitude (reach_1dof)",
                sp["reach_1dof"],
                10.0,
            )
        )
        fin = [v["final"] for a, v in sp["reach_1dof"].items() if a != "pi2_literal"]
        spread = max(fin) / min(fin)
        lines.append(
            "- 6.4.1, Fig. 6.1a,b: all algorithms reach essentially the same result: "
            f"{_holds(spread <= 1.5)}. Largest / smallest final cost {spread:.2f} "
            "(criterion <= 1.5)."
        )
    if two:
        s2 = report.speed(two)
        others = [a for a in ("reinforce", "gpomdp", "fd") if a in s2]
        cand = {a: s2[a]["n2x"] for a in others}
        who = min(cand, key=cand.get)
        r = metrics.ratio(cand[who], s2["pi2"]["n2x"])
        lines.append(
            "- 6.4.1, Fig. 6.1d: with 2 roll-outs per update PI2 continues to "
            f"converge much faster: {_holds(r >= 3)}. Within 2x of the best final "
            f"({report.fmt(s2['pi2']['best'])}): PI2 {report._n(s2['pi2']['n2x'])}, "
            f"{figures.LABELS[who]} {report._n(cand[who])} ({_x(r)}; "
            "criterion >= 3x). PI2 (literal, constant noise) "
            f"{report._n(s2['pi2_literal']['n2x']) if 'pi2_literal' in s2 else '—'}."
        )
    if "viapoint_1dof" in sp:
        s1 = sp["viapoint_1dof"]
        lines.append(
            _speed_verdict(
                "6.4.2, Fig. 6.2: PI2 outperforms the gradient algorithms by roughly "
                "an order of magnitude (viapoint_1dof)",
                s1,
                10.0,
            )
        )
        if "power" in s1:
            r = metrics.ratio(s1["power"]["n2x"], s1["pi2"]["n2x"])
            fr = s1["power"]["final"] / s1["pi2"]["final"]
            ok = 0.5 <= r <= 2 and 0.67 <= fr <= 1.5
            lines.append(
                "- 6.4.2: PoWER and PI2 have the same performance: "
                f"{_holds(ok)}. PoWER / PI2 roll-outs to settle {report._r(r)}x, "
                f"final cost {fr:.2f}x (criteria 0.5-2x, 0.67-1.5x)."
            )
        fin = {a: s1[a]["final"] for a in s1 if a != "pi2_literal"}
        two_low = sorted(fin, key=fin.get)[:2]
        lines.append(
            "- 6.4.2: PI2 and PoWER have the lowest final cost: "
            f"{_holds(set(two_low) == {'pi2', 'power'})}. Lowest two: "
            + ", ".join(f"{figures.LABELS[a]} {report.fmt(fin[a])}" for a in two_low)
            + "."
        )
    nd = {t: s for t, s in sp.items() if t.startswith("viapoint_ndof")}
    for t, s in nd.items():
        lines.append(
            _speed_verdict(
                f"6.4.3, Fig. 6.3: PI2 learns an order of magnitude faster ({t})",
                s,
                10.0,
            )
        )
        lines.append(_lowest_verdict("6.4.3: PI2 converges to the lowest cost", s, t))
    for d, r in by_dof.items():
        if "pi2" not in r or d not in report.THESIS_DOFS:
            continue
        m = float(np.mean(r["pi2"].final))
        tm = report.THESIS_TABLE["pi2"][report.THESIS_DOFS.index(d)][0]
        lines.append(
            f"- 6.4.3 table, PI2 at {d} DOF ({tm}): {_holds(0.5 <= m / tm <= 2)}. "
            f"pijax {report.fmt(m)}, {m / tm:.2f}x (criterion 0.5-2x)."
        )
    vias = {t: r for t, r in named.items() if t != "reach_1dof"}
    lines.append(
        _via_verdict("6.4.2 / 6.4.3: all algorithms pass through the via-point G", vias)
    )
    return lines


def summary(out, args) -> None:
    """results/summary.md and rollouts_to_threshold.png from the curves the
    three figures saved (``curves*.npz``)."""
    out = pathlib.Path(out)
    named = {
        "reach_1dof": _load_curves(out / "fig6_1" / "curves.npz"),
        "viapoint_1dof": _load_curves(out / "fig6_2" / "curves.npz"),
    }
    two_path = out / "fig6_1" / "curves_2rollouts.npz"
    two = _load_curves(two_path) if two_path.exists() else None
    by_dof = {
        d: _load_curves(out / "fig6_3" / f"curves_{d}dof.npz")
        for d in report.THESIS_DOFS
        if (out / "fig6_3" / f"curves_{d}dof.npz").exists()
    }
    named.update({f"viapoint_ndof {d} DOF": r for d, r in by_dof.items()})
    table = {
        t: {a: s["n2x"] for a, s in report.speed(r).items()} for t, r in named.items()
    }
    budget = {t: float(next(iter(r.values())).rollouts[-1]) for t, r in named.items()}
    figures.speed_bars(out / "rollouts_to_threshold.png", table, budget)
    algos = [a for a in figures.LABELS if any(a in r for r in named.values())]
    rows = [
        "| task | " + " | ".join(figures.LABELS[a] for a in algos) + " |",
        "|---" * (1 + len(algos)) + "|",
    ]
    for t, r in named.items():
        sp = report.speed(r)
        cells = []
        for a in algos:
            if a not in sp:
                cells.append("—")
                continue
            parts = []
            for k in ("n10", "n1", "n2x", "n3x"):
                rr = metrics.ratio(sp[a][k], sp["pi2"][k])
                parts.append(f"{report._n(sp[a][k])} ({report._r(rr)}x)")
            cells.append(" / ".join(parts))
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    ndof_algos = list(next(iter(by_dof.values()))) if by_dof else []
    lines = [
        "# Thesis section 6.4 reproduced with pijax",
        "",
        f"`python -m pijax.experiments.repro all --runs {args.runs} --updates "
        f"{args.updates}` (or each figure, then `summary`). Task constants: "
        "preset `lab2010`, the CLMC lab's (envs/kinematic.py); tuned values: "
        "[results/tuning](tuning/README.md) (every method at every task and DOF "
        "count, scored on the final cost).",
        "",
        "## The thesis's claims, measured",
        "",
        *verdicts(named, two, by_dof),
        "",
        "## Multi-DOF table (final cost, mean ± std over runs)",
        "",
        *report.ndof_table(by_dof, ndof_algos),
        "",
        "## Roll-outs to 10 % / 1 % of the initial cost / to settle within 2x / 3x "
        "of the best final cost (ratio to PI2)",
        "",
        "Mean learning curve over runs. 'within 2x / 3x': roll-outs from which the",
        "mean curve stays within 2x / 3x of the lowest final cost of any method on",
        "the task (the thesis's reading of its log-x learning curves); ratio > 1:",
        "the algorithm needs more roll-outs than PI2; never: not reached / ends",
        "above. The bars: roll-outs to settle within 2x (hatched: never).",
        "",
        "![speed](rollouts_to_threshold.png)",
        "",
        *rows,
        "",
        PI2_NOTE,
        "",
        *NOTES,
        "",
        "Figures: [6.1](fig6_1/summary.md), [6.2](fig6_2/summary.md), "
        "[6.3](fig6_3/summary.md).",
    ]
    report.write(out / "summary.md", lines)
