"""Smoke run of the section 6.4 reproduction code (few updates, tiny runs)."""

from __future__ import annotations

import numpy as np

from experiments import reproduce


def test_fig6_1_writes_figures_and_omits_enac_with_the_reason(tmp_path):
    res = reproduce.fig6_1(tmp_path, runs=2, updates=3, algos=("pi2", "enac"))
    out = tmp_path / "fig6_1"
    for name in ("fig6_1ab.png", "fig6_1c.png", "fig6_1d.png", "summary.md"):
        assert (out / name).stat().st_size > 0
    text = (out / "summary.md").read_text()
    assert "eNAC left out" in text and "at least 11 rollouts" in text
    assert set(res["c"]) == {"pi2", "enac"} and set(res["d"]) == {"pi2"}
    assert res["c"]["pi2"].curve.shape == (2, 4)
    assert res["d"]["pi2"].rollouts[-1] == 3 * 2


def test_fig6_3_table_lists_thesis_numbers_beside_ours(tmp_path):
    res = reproduce.fig6_3(
        tmp_path, runs=2, updates=2, dofs=(2,), algos=("pi2", "gpomdp")
    )
    text = (tmp_path / "fig6_3" / "summary.md").read_text()
    assert "98000 ± 5000" in text and "128000 ± 2000" in text
    got = res["by_dof"][2]["gpomdp"].final
    assert reproduce._fmt(got.mean(), got.std()) in text
    rows = reproduce.speedup_figure(tmp_path, {"t": res["by_dof"][2]})
    assert (tmp_path / "rollouts_to_threshold.png").exists() and len(rows) == 3
    assert (tmp_path / "fig6_3" / "fig6_3_2dof.png").stat().st_size < 200_000


def test_rollouts_to_threshold():
    r = reproduce.RunResult(
        curve=np.array([[10.0, 5.0, 2.0, 1.0]]),
        rollouts=np.arange(4) * 15,
        theta0=np.zeros((1, 1, 1)),
        theta=np.zeros((1, 1, 1)),
        nan_rollouts=0,
        wall_s=0.0,
    )
    assert reproduce.rollouts_to_threshold(r, 2.2) == 30
    assert reproduce.rollouts_to_threshold(r, 0.5) == float("inf")


def test_tuning_ranks_a_stable_grid_point_first():
    rows = reproduce.tune("reach_1dof", "pi2", runs=1, updates=3)
    assert len(rows) == len(reproduce.NOISE_GRID)
    scores = [r["score"] for r in rows]
    assert scores == sorted(scores) and np.isfinite(scores[0])
