"""The Hydra runner: happy path through the CLI, bad input, determinism, resume."""

import json

import numpy as np
import pytest
from helpers import ROOT
from helpers import composed as _compose
from helpers import run_cli as _cli
from omegaconf import OmegaConf

SMALL = [
    "task=reach_1dof",
    "runs=2",
    "updates=6",
    "checkpoint_every=2",
    "progress=false",
]


def test_cli_happy_path_writes_metrics_and_plots(tmp_path):
    out = tmp_path / "run"
    r = _cli(*SMALL, f"hydra.run.dir={out}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    m = json.loads((out / "metrics.json").read_text())
    for key in (
        "task",
        "algo",
        "seed",
        "runs",
        "rollouts_per_update",
        "learning_curve",
        "learning_curve_std",
        "final_cost_mean",
        "final_cost_std",
        "nan_rollouts",
        "wall_time_s",
        "config",
    ):
        assert key in m
    assert m["task"] == "reach_1dof" and m["algo"] == "pi2" and m["runs"] == 2
    # PI2 as the lab runs it: 10 new (+ 5 reused) roll-outs per update
    assert len(m["learning_curve"]) == 7 and m["rollouts"][-1] == 6 * 10
    assert m["learning_curve"][-1] < m["learning_curve"][0]
    tuned = OmegaConf.load(ROOT / "configs/tuned/pi2_reach_1dof.yaml").noise
    assert m["config"]["algo"]["noise"] == tuned  # the per-task tuned default
    for png in ("learning_curve.png", "trajectory.png"):
        assert (out / png).stat().st_size > 1000
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temp files


@pytest.mark.parametrize(
    "override,valid",
    [("task=nosuchtask", "viapoint_ndof"), ("algo=nosuchalgo", "pi2")],
)
def test_unknown_names_list_valid_choices_without_traceback(tmp_path, override, valid):
    r = _cli(override, f"hydra.run.dir={tmp_path / 'x'}", cwd=tmp_path)
    assert r.returncode != 0
    text = r.stdout + r.stderr
    assert valid in text and "Traceback" not in text


@pytest.mark.parametrize(
    "override,match",
    [
        ("algo.noise=-0.5", "noise"),
        ("algo.rollouts=1", "at least 2"),
        ("task.dof=0", "dof"),
        ("runs=0", "runs"),
    ],
)
def test_impossible_settings_fail_before_any_work(tmp_path, override, match):
    out = tmp_path / "bad"
    r = _cli("task=viapoint_ndof", override, f"hydra.run.dir={out}", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert match in r.stderr and "Traceback" not in r.stderr
    assert not (out / "checkpoint.npz").exists()


def test_registry_lookup_errors_list_names():
    from pijax.runner.registry import get_algorithm

    from pijax import envs

    with pytest.raises(ValueError, match="reach_1dof"):
        envs.get_task_entry("nope")
    with pytest.raises(ValueError, match="pi2"):
        get_algorithm("nope")


def _run_inprocess(overrides, out_dir):
    from pijax.runner import policy_search
    from pijax.runner.run import build

    cfg = _compose(overrides)
    family, task, learner, params = build(cfg)
    assert family == "policy_search"
    out_dir.mkdir(parents=True, exist_ok=True)
    return policy_search.run(cfg, out_dir, task, learner, params)


def test_same_seed_gives_identical_metrics_and_resume_continues_exactly(tmp_path):
    from pijax.runner.policy_search import Interrupted

    full = _run_inprocess(SMALL, tmp_path / "a")
    again = _run_inprocess(SMALL, tmp_path / "b")
    np.testing.assert_array_equal(full["learning_curve"], again["learning_curve"])
    other = _run_inprocess(SMALL + ["seed=1"], tmp_path / "c")
    assert not np.allclose(other["learning_curve"], full["learning_curve"])

    with pytest.raises(Interrupted):
        _run_inprocess(SMALL + ["debug.stop_after=4"], tmp_path / "d")
    assert (tmp_path / "d" / "checkpoint.npz").exists()
    assert not (tmp_path / "d" / "metrics.json").exists()
    resumed = _run_inprocess(SMALL + ["resume=true"], tmp_path / "d")
    np.testing.assert_array_equal(resumed["learning_curve"], full["learning_curve"])
    np.testing.assert_array_equal(resumed["final_costs"], full["final_costs"])

    # a checkpoint of another configuration is refused, not silently mixed in
    with pytest.raises(ValueError, match="different configuration"):
        _run_inprocess(SMALL + ["resume=true", "algo.noise=0.2"], tmp_path / "d")


@pytest.mark.slow
def test_multirun_of_three_algorithms_keeps_every_job_in_its_own_folder(tmp_path):
    # task and algo are excluded from override_dirname, so they must be part of
    # the job folder or the three jobs would overwrite one another's results
    sweep = tmp_path / "sweep"
    r = _cli(
        "-m",
        "task=reach_1dof",
        "runs=1",
        "updates=2",
        "progress=false",
        "algo=pi2,power,reinforce",
        f"hydra.sweep.dir={sweep}",
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    metrics = sorted(sweep.rglob("metrics.json"))
    assert len(metrics) == 3
    algos = {json.loads(p.read_text())["algo"]: p.parent for p in metrics}
    assert sorted(algos) == ["pi2", "power", "reinforce"]
    for algo, folder in algos.items():
        assert folder.relative_to(sweep).parts[:2] == ("reach_1dof", algo)
        assert (folder / ".hydra" / "config.yaml").exists()
        assert (folder / "learning_curve.png").exists()


def test_a_mismatched_mujoco_mjx_install_is_refused_in_one_line(tmp_path):
    """Issue 28: mujoco 4.2 beside mujoco-mjx 3.17 failed deep in mjx.put_model
    with an AttributeError. A distribution record of mjx 3.17 ahead on the path
    (what importlib.metadata reads first) must give exit 2, one line naming both
    versions and the fix, and no run dir."""
    import importlib.metadata as md

    fake = tmp_path / "site"
    info = fake / "mujoco_mjx-3.17.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: mujoco-mjx\nVersion: 3.17.0\n"
    )
    out = tmp_path / "run"
    r = _cli(
        "task=pendulum",
        "algo=ilqr",
        f"hydra.run.dir={out}",
        cwd=tmp_path,
        env={"PYTHONPATH": str(fake)},
    )
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert md.version("mujoco") in lines[0] and "3.17.0" in lines[0]
    assert "pip install" in lines[0]
    assert not out.exists()
