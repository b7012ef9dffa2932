"""Hydra launchers and the vmapped grid from the CLI: a two-job joblib
multirun, and the same two points as one ``+grid`` call, give the same
per-point outputs."""

import json
import pathlib

import numpy as np
import pytest
from helpers import run_cli
from pijax.runner.grid import grid_points, point_dirname

SMALL = ["task=reach_1dof", "runs=2", "updates=4", "progress=false", "x64=true"]


def _cli(*args, cwd, multirun=False):
    flags = ["-m"] if multirun else []
    return run_cli(*flags, *SMALL, *args, cwd=cwd, timeout=600)


def _metrics(folder: pathlib.Path) -> dict:
    return json.loads((folder / "metrics.json").read_text())


@pytest.mark.heavy
def test_joblib_multirun_and_vmapped_grid_write_the_same_points(tmp_path):
    sweep = tmp_path / "multirun"
    r = _cli(
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        "algo.noise=0.01,0.1",
        f"hydra.sweep.dir={sweep}",
        cwd=tmp_path,
        multirun=True,
    )
    assert r.returncode == 0, r.stderr
    assert "Joblib" in r.stdout + r.stderr  # the joblib launcher ran the jobs
    grid = tmp_path / "grid"
    r = _cli("+grid.algo.noise=[0.01,0.1]", f"hydra.run.dir={grid}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((grid / "grid.json").read_text())
    # named as the multirun names its jobs (the other overrides included)
    assert summary["dirs"] == [
        f"algo.noise={v},runs=2,updates=4,x64=True" for v in ("0.01", "0.1")
    ]
    for name in summary["dirs"]:
        job = _metrics(sweep / "reach_1dof" / "pi2" / name)  # <task>/<algo>/<job>
        point = _metrics(grid / name)
        assert point["config"]["algo"]["noise"] == job["config"]["algo"]["noise"]
        np.testing.assert_allclose(
            point["learning_curve"], job["learning_curve"], rtol=1e-10
        )
        np.testing.assert_allclose(point["final_costs"], job["final_costs"], rtol=1e-10)
        assert (grid / name / "learning_curve.png").stat().st_size > 1000
    curves = [_metrics(grid / n)["learning_curve"] for n in summary["dirs"]]
    assert curves[0][-1] != curves[1][-1]  # the points differ


def test_bad_grid_fails_with_one_line_before_compiling(tmp_path):
    r = _cli(
        "+grid.algo.rollouts=[4,8]", f"hydra.run.dir={tmp_path / 'x'}", cwd=tmp_path
    )
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "grid.algo.rollouts" in lines[0], r.stderr
    assert "-m" in lines[0]  # points to the multirun
    assert not (tmp_path / "x" / "grid.json").exists()


@pytest.mark.parametrize(
    "grid,match",
    [
        ({"task": {"dof": [2, 3]}}, "grid.task.dof"),
        ({"algo": {"noise_mode": ["constant"]}}, "numbers"),
        ({"algo": {"noise": []}}, "empty"),
    ],
)
def test_grid_points_refuse_what_cannot_be_vmapped(grid, match):
    with pytest.raises(ValueError, match=match):
        grid_points(grid)


def test_grid_points_are_the_sorted_product():
    keys, points = grid_points({"algo": {"noise": [0.1, 0.3], "h": [5, 10]}})
    assert keys == ["algo.h", "algo.noise"]
    assert points == [(5, 0.1), (5, 0.3), (10, 0.1), (10, 0.3)]
    assert point_dirname(keys, points[1], ["runs=2", "x64=true"]) == (
        "algo.h=5,algo.noise=0.3,runs=2,x64=True"
    )
