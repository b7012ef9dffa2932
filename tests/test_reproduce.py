"""Smoke run of the section 6.4 reproduction code (few updates, tiny runs)."""

from __future__ import annotations

import numpy as np
import pytest
from pijax.experiments.kit import configs, metrics
from pijax.experiments.repro import study, tuning


@pytest.mark.slow
def test_fig6_1_writes_figures_tables_and_both_pi2_rows(tmp_path):
    res = study.fig6_1(tmp_path, runs=2, updates=3, algos=("pi2", "pi2_literal"))
    out = tmp_path / "fig6_1"
    for name in ("fig6_1ab.png", "fig6_1c.png", "fig6_1d.png", "summary.md"):
        assert (out / name).stat().st_size > 0
    text = (out / "summary.md").read_text()
    assert "to 10 %" in text and "within 2x best" in text
    assert "PI2 (literal: constant noise, no reuse)" in text
    assert set(res["results"]) == {"pi2", "pi2_literal"}
    assert res["results"]["pi2"].curve.shape == (2, 4)
    assert res["results"]["pi2"].rollouts[-1] == 3 * 10  # 10 new (+ 5 reused)
    assert res["results"]["pi2_literal"].rollouts[-1] == 3 * 15
    two = study._load_curves(out / "curves_2rollouts.npz")
    assert two["pi2"].rollouts[-1] == 3 * 2


@pytest.mark.slow
def test_fig6_3_table_lists_thesis_numbers_beside_ours(tmp_path):
    res = study.fig6_3(tmp_path, runs=2, updates=2, dofs=(2,), algos=("pi2", "gpomdp"))
    text = (tmp_path / "fig6_3" / "summary.md").read_text()
    assert "98000 ± 5000" in text and "128000 ± 2000" in text
    from pijax.experiments.kit import report

    got = res["by_dof"][2]["gpomdp"].final
    assert report.fmt(got.mean(), got.std()) in text
    assert (tmp_path / "fig6_3" / "fig6_3_2dof.png").stat().st_size < 250_000


def test_rollouts_to_a_fraction_of_the_initial_cost():
    curve = np.array([[10.0, 5.0, 0.9, 0.05], [10.0, 5.0, 1.1, 0.25]])
    x = np.arange(4) * 15
    assert metrics.rollouts_to_fraction(curve, x, 0.1) == 30  # mean 1.0 <= 1.0
    assert metrics.rollouts_to_fraction(curve, x, 0.01) == float("inf")
    assert metrics.ratio(float("inf"), 30.0) == float("inf")


def test_one_grid_source_for_hydra_and_the_tuner():
    pts = configs.grid("reinforce")
    from omegaconf import OmegaConf

    sweep = OmegaConf.load(configs.CONFIGS / "sweep" / "tune_viapoint.yaml")
    n_noise = len(str(sweep.hydra.sweeper.params["algo.noise"]).split(","))
    n_lr = len(str(sweep.hydra.sweeper.params["algo.lr"]).split(","))
    assert len(pts) == n_noise * n_lr and set(pts[0]) == {"noise", "lr"}


def test_rollouts_to_settle_is_the_last_entry_below_the_level():
    curve = np.array([[10.0, 1.0, 3.0, 1.5, 1.2], [10.0, 1.0, 3.0, 1.5, 0.8]])
    x = np.arange(5) * 10
    # mean: 10, 1, 3, 1.5, 1.0: first below 2 at 10 roll-outs, stays from 30
    assert metrics.rollouts_to(curve, x, 2.0) == 10
    assert metrics.rollouts_to_settle(curve, x, 2.0) == 30
    assert metrics.rollouts_to_settle(curve, x, 0.5) == float("inf")
    assert metrics.rollouts_to_settle(curve, x, 100.0) == 0
    # final cost: mean over runs of the last 10 % of 4 updates (rounded: 1)
    assert metrics.final_cost(curve, 0.1) == 1.0
    assert metrics.final_cost(curve, 0.5) == np.mean(curve[:, -2:])


def test_tuning_rule_breaks_ties_by_settling_and_widens_edges():
    x = np.arange(4) * 10.0
    mean = {
        1.0: [900, 900, 900, 100.0],
        2.0: [900, 100, 100, 103.0],
        3.0: [900, 100, 100, 90.0],
        4.0: [900, 300, 250, 200.0],
    }
    score = {1.0: 100.0, 2.0: 103.0, 3.0: 90.0, 4.0: 200.0}
    rows = [
        {"noise": n, "score": score[n], "stable": n != 3.0, "_mean": np.array(m)}
        for n, m in mean.items()
    ]
    for r in rows:  # an unstable point has no score
        r["score"] = r["score"] if r["stable"] else np.inf
    ranked = tuning.rank(rows, x)
    # 2.0 is within 5 % of 1.0's score and settles first (10 vs 30 roll-outs)
    assert [r["noise"] for r in ranked] == [2.0, 1.0, 4.0, 3.0]
    pts = [{"noise": n, "lr": lr} for n in (0.1, 1.0) for lr in (1e-3, 1e-2, 1e-1)]
    new = tuning._widened(pts, {"noise": 1.0, "lr": 1e-2})
    assert {(p["noise"], p["lr"]) for p in new} == {
        (10.0, 1e-3),
        (10.0, 1e-2),
        (10.0, 1e-1),
    }


def test_tuning_runs_a_grid_and_ranks_a_stable_point_first():
    rows, points = tuning.tune("reach_1dof", "pi2", runs=1, updates=3)
    assert len(rows) == len(points) >= len(configs.grid("pi2"))
    assert rows[0]["stable"] and np.isfinite(rows[0]["score"])
    best = min(r["score"] for r in rows if r["stable"])
    assert rows[0]["score"] <= tuning.TIE * best


def test_the_committed_tuned_values_are_what_the_tuning_chose():
    """configs/tuned/ of the kinematic tasks holds each results/tuning JSON's
    chosen point (tune_all --configs), as pijax-run composes it."""
    import json
    import pathlib

    root = pathlib.Path(__file__).resolve().parents[1]
    paths = sorted((root / "results" / "tuning").glob("*.json"))
    checked = 0
    for path in paths:
        data = json.loads(path.read_text())
        if "points" not in data:
            continue
        task, _, dof = data["key"].partition("_dof")
        over = [f"task.dof={dof}"] if dof else []
        _, algo_cfg = configs.load(task, data["algo"], over)
        for k in ("noise", "lr", "lam"):
            if k in data["rows"][0]:
                assert np.isclose(float(algo_cfg[k]), data["rows"][0][k], rtol=1e-5)
        checked += 1
    assert checked >= 5 * 7 or not paths


def test_reproduce_is_the_repro_command():
    """``python -m pijax.experiments.reproduce`` (the README's older name, the
    committed results' provenance lines) runs the package's own command line."""
    from pijax.experiments import reproduce
    from pijax.experiments.repro import __main__ as repro_main

    assert reproduce.main is repro_main.main


def test_tune_all_configs_write_no_value_equal_to_the_composed_default(
    tmp_path, capsys
):
    """``tune_all --configs`` writes a tuned value only where it differs from
    the composed default it overrides (``test_config_nodes`` fails a
    restatement); an equal one becomes a comment and a line of output."""
    import json

    from omegaconf import OmegaConf
    from pijax.experiments.repro import tune_all

    kept, skipped = tune_all.deviations({"noise": 0.1, "lr": 2.0}, {"noise": 0.1})
    assert kept == {"lr": 2.0} and skipped == ["noise"]
    assert tune_all.deviations({"h": 10.0}, {"h": 10}) == ({}, ["h"])  # by value
    assert tune_all.deviations({"x": 1.0}, {"x": True})[1] == []  # a bool: no number
    # the composed default is pijax-run's node without the tuned file
    assert tune_all.inherited("pi2", "reach_1dof")["noise"] == 0.1  # library's
    assert configs.load("reach_1dof", "pi2")[1]["noise"] == 1.0  # tuned

    out, tuned = tmp_path / "results", tmp_path / "tuned"
    out.mkdir(), tuned.mkdir()
    for key, algo, best in [
        ("reach_1dof", "pi2", {"noise": 0.1}),
        ("viapoint_ndof_dof2", "power", {"noise": 1.0, "lam": 10.0}),
        ("viapoint_ndof_dof10", "power", {"noise": 0.1, "lam": 10.0}),
    ]:
        data = {"key": key, "algo": algo, "rows": [best], "points": [best]}
        (out / f"{key}_{algo}.json").write_text(json.dumps(data))
    defaults = {"noise": 0.1, "lam": 10.0}
    tune_all.write_configs(out, tuned, default=lambda algo, task, dof: defaults)
    printed = capsys.readouterr().out
    assert "pi2_reach_1dof.yaml: noise not written" in printed
    assert "power_viapoint_ndof.yaml: lam not written" in printed
    assert "power_viapoint_ndof.yaml: noise" not in printed  # 1.0 at 2 DOF
    single = tuned / "pi2_reach_1dof.yaml"
    assert not OmegaConf.load(single)
    assert "# noise: 0.1 (tuned, equal to the inherited default" in single.read_text()
    table = OmegaConf.to_container(OmegaConf.load(tuned / "power_viapoint_ndof.yaml"))
    assert table["per_dof"] == {"dof2": {"noise": 1.0}, "dof10": {"noise": 0.1}}
    assert set(table) == {"per_dof", "noise"}  # lam: equal at every DOF count
