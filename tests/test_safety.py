"""The runner's failure modes (issue 13): nothing lost, nothing hidden, nothing swapped.

One test (or a few) per group of the issue: 1 results kept per job and
rejected commands writing nothing, 2 native-physics instability counted,
3 packaged models only, 4 typed settings, 5 the memory guard, 6 one-line
errors for bad checkpoints and run dirs, 7 temp files / umask / strict JSON,
8 divergence and all-NaN runs with their exit codes, 9 errors in the right
layer and MJX's import notices off stdout. Most checks run in-process on the
validation path (nothing is compiled); a few go through the CLI.
"""

import json
import os
import pathlib
import sys

import numpy as np
import pytest
from helpers import ROOT, run_python
from helpers import composed as _compose
from helpers import run_cli as _cli


def _snapshot(folder: pathlib.Path) -> dict:
    return {
        str(p.relative_to(folder)): (p.stat().st_mtime_ns, p.read_bytes())
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


class _Result:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def _main(*args, cwd, monkeypatch, capsys):
    """``pijax-run *args`` in this process (for commands refused before Hydra)."""
    from pijax.runner import run

    monkeypatch.chdir(cwd)
    monkeypatch.setattr(sys, "argv", ["pijax-run", *args])
    with pytest.raises(SystemExit) as e:
        run.main()
    out = capsys.readouterr()
    return _Result(e.value.code, out.out, out.err)


def _one_line_error(r):
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, r.stderr
    assert len(lines) == 1 and lines[0].startswith("pijax-run: error: "), r.stderr
    assert "Traceback" not in r.stdout + r.stderr
    return lines[0]


# ------------------------------------------------------ 1. nothing overwritten


def test_rejected_command_leaves_a_finished_run_untouched(
    tmp_path, monkeypatch, capsys
):
    run = tmp_path / "finished"
    (run / ".hydra").mkdir(parents=True)
    (run / ".hydra" / "config.yaml").write_text("the finished run's config\n")
    (run / "metrics.json").write_text("{}")
    before = _snapshot(run)
    r = _main(
        "algo.noise=-1",
        f"hydra.run.dir={run}",
        cwd=tmp_path,
        monkeypatch=monkeypatch,
        capsys=capsys,
    )
    assert "noise" in _one_line_error(r)
    assert _snapshot(run) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["finished"]


def test_rejected_multirun_writes_nothing_anywhere(tmp_path, monkeypatch, capsys):
    sweep = tmp_path / "sweep"
    r = _main(
        "-m",
        "task=reach_1dof",
        "algo.noise=0.1,-1",
        f"hydra.sweep.dir={sweep}",
        cwd=tmp_path,
        monkeypatch=monkeypatch,
        capsys=capsys,
    )
    assert "noise" in _one_line_error(r)
    assert not sweep.exists() and list(tmp_path.iterdir()) == []


# ---------------------------------------------- 2. native instability counted


def test_native_physics_reports_unstable_rollouts_as_nan(tmp_path, monkeypatch, capfd):
    from pijax.envs import physics

    monkeypatch.chdir(tmp_path)
    m = physics.load_model("phantom3.xml")
    ph = physics.ArmPhysics(m, [0.0, 0.3, 2.0], "native", nthread=2)
    n, J = 100, m.nu // 3
    ctrl = np.zeros((4, n, m.nu))
    ctrl[:, :, :J] = 10.0  # K_P, holding q = 0 with a sane gain
    ctrl[1, :, :J] = 1e9  # a gain that blows up at once (MuJoCo resets every step)
    ctrl[1, :, 2 * J :] = 1e12
    ctrl[3, 50:, 2 * J :] = 1e15  # fine for 50 steps, then unstable
    qpos, qvel, sens = ph.native_batch(ctrl)
    ph.close()
    ok = np.isfinite(qpos).all(axis=(1, 2))
    np.testing.assert_array_equal(ok, [True, False, True, False])
    assert np.isnan(qvel[1]).all() and np.isnan(sens[3]).all()
    # the stable roll-outs are untouched: time-stamps advance by dt every step
    assert np.isfinite(qvel[[0, 2]]).all()
    out = capfd.readouterr()
    assert "unstable" not in out.out  # MuJoCo's warnings: logged, not printed
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_resets_and_non_finite_states_mark_a_rollout_unstable():
    # a reset in the middle of a roll-out: time goes back to 0, state is finite
    from pijax.envs.physics import unstable_rollouts

    dt = 0.01
    time = np.tile((np.arange(6) + 1) * dt, (3, 1))
    time[1, 3:] = (np.arange(3) + 1) * dt  # reset after step 3
    state = np.zeros((3, 6, 2))
    state[2, 4, 1] = np.inf
    np.testing.assert_array_equal(
        unstable_rollouts(time, state, dt), [False, True, True]
    )


# --------------------------------------------------- 3. packaged models only


def test_models_load_from_the_package_not_the_working_directory(tmp_path, monkeypatch):
    from pijax.envs import physics

    (tmp_path / "phantom3.xml").write_text("<mujoco><worldbody/></mujoco>")
    monkeypatch.chdir(tmp_path)
    assert physics.model_path("phantom3.xml") == physics.ASSETS / "phantom3.xml"
    assert physics.load_model("phantom3.xml").nu == 9  # the packaged 3-joint arm
    with pytest.raises(ValueError, match="absolute path"):
        physics.model_path("./phantom3.xml")
    with pytest.raises(ValueError, match="not an existing"):
        physics.model_path(tmp_path / "missing.xml")
    assert physics.load_model(tmp_path / "phantom3.xml").nu == 0  # explicit: allowed


# ---------------------------------------------------------- 4. typed settings


@pytest.mark.parametrize(
    "override,match",
    [
        ("x64=off", "x64 must be true or false"),
        ("x64=maybe", "x64 must be true or false"),
        ("runs=1.5", "runs must be an integer"),
        ("seed=abc", "seed must be an integer"),
        ("seed=-1", "seed must be an integer in"),
        ("seed=4294967296", "seed must be an integer"),
        ("algo.rollouts=4294967296", "algo.rollouts must be an integer"),
        ("+foo=1", "unknown key 'foo'"),
        ("+algo.foo=1", "unknown key algo.foo"),
        ("+task.foo=1", "unknown key task.foo"),
        ("algo.noise=abc", "algo.noise must be a number"),
        ("algo.noise=[]", "algo.noise must be a number or a list"),
        ("task.dof=2.5", "task.dof must be an integer"),
        ("task.via=[0.5,abc]", "task.via must be a list of 2 numbers"),
        ("task.via=[0.5]", "task.via must be a list of 2 numbers"),
        ("debug.stop_after=abc", "stop_after"),
    ],
)
def test_wrong_types_and_unknown_keys_are_refused(override, match):
    from pijax.runner.run import check_config

    cfg = _compose([override])
    with pytest.raises(ValueError, match=match):
        check_config(cfg)


# ------------------------------------------------------------ 5. memory guard


def test_memory_guard_refuses_before_building_with_the_estimate():
    from pijax.runner.run import build

    cfg = _compose(["task.dof=1000000"])
    with pytest.raises(ValueError, match=r"estimated memory 1\.2e\+03 GB"):
        build(cfg)  # refused from the config alone: nothing allocated
    small = _compose(["task=reach_1dof", "runs=2", "memory_limit_gb=1e-6"])
    # 2 runs x 15 roll-outs x 50 steps x 1 DOF x 10 basis x 4 arrays x 4 bytes
    with pytest.raises(ValueError, match=r"estimated memory 0\.00024 GB"):
        build(small)
    # trajopt: pendulum n=2, m=1: 21 numbers per step x 4 x 8 bytes (the DDP
    # family runs in float64 by default), one step size at a time (sequential
    # line search, the default) or all 10 (parallel)
    long = _compose(["task=pendulum", "algo=ilqr", "task.horizon=1000000000"])
    with pytest.raises(ValueError, match=r"estimated memory 672 GB"):
        build(long)
    par = _compose(
        [
            "task=pendulum",
            "algo=ilqr",
            "task.horizon=100000000",
            "algo.line_search=parallel",
        ]
    )
    with pytest.raises(ValueError, match=r"estimated memory 672 GB"):
        build(par)


# ----------------------------------------- 6. bad checkpoints and run dirs


def _checkpoint(path, cfg):
    from pijax.runner import io, policy_search

    hashed = policy_search.hashed_config(cfg)
    io.save_pytree(
        path,
        {"theta": np.zeros((cfg["runs"], 3))},
        hash=np.asarray(io.config_hash(hashed)),
        config=np.asarray(io.config_text(hashed)),
        done=np.asarray(2),
    )


@pytest.mark.parametrize(
    "content,match",
    [
        (b"", "empty file"),
        (b"\x93NUMPY random bytes", "not a readable pijax checkpoint"),
        (os.urandom(300), "not a readable pijax checkpoint"),
        ("truncate", "not a readable pijax checkpoint"),
        ("foreign", "not a pijax checkpoint"),
    ],
)
def test_bad_checkpoints_are_one_line_errors(tmp_path, content, match):
    from pijax.runner import policy_search

    cfg = _compose(["task=reach_1dof", "runs=2", "resume=true"])
    path = tmp_path / policy_search.CHECKPOINT
    if content == "truncate":
        _checkpoint(path, cfg)
        path.write_bytes(path.read_bytes()[:200])
    elif content == "foreign":
        np.savez(path, weights=np.ones(3))
    else:
        path.write_bytes(content)
    with pytest.raises(ValueError, match=match) as e:
        policy_search.check_resume(cfg, tmp_path)
    assert str(path) in str(e.value) and "\n" not in str(e.value)


def test_resume_with_another_config_names_the_differences(tmp_path):
    from pijax.runner import policy_search

    cfg = _compose(["task=reach_1dof", "runs=2", "updates=6", "resume=true"])
    _checkpoint(tmp_path / policy_search.CHECKPOINT, cfg)
    assert policy_search.check_resume(cfg, tmp_path)["done"] == 2
    other = _compose(["task=reach_1dof", "runs=3", "updates=6", "resume=true"])
    with pytest.raises(ValueError, match=r"differs in runs: 2 -> 3"):
        policy_search.check_resume(other, tmp_path)


def test_run_dir_must_be_a_writable_directory(tmp_path, monkeypatch):
    from pijax.runner.run import check_out_dir

    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="not a directory"):
        check_out_dir(tmp_path / "file")
    with pytest.raises(ValueError, match="is a file"):
        check_out_dir(tmp_path / "file" / "sub")
    check_out_dir(tmp_path / "new" / "sub")  # creatable
    assert not (tmp_path / "new").exists()  # and not created
    monkeypatch.setattr(os, "access", lambda *a: False)  # read-only (root ignores)
    with pytest.raises(ValueError, match="not writable"):
        check_out_dir(tmp_path)


def test_cli_refuses_a_truncated_checkpoint_in_one_line(tmp_path, monkeypatch, capsys):
    from pijax.runner import policy_search

    run = tmp_path / "run"
    run.mkdir()
    (run / policy_search.CHECKPOINT).write_bytes(b"PK\x03\x04 truncated")
    r = _main(
        "task=reach_1dof",
        "resume=true",
        f"hydra.run.dir={run}",
        cwd=tmp_path,
        monkeypatch=monkeypatch,
        capsys=capsys,
    )
    assert "checkpoint.npz" in _one_line_error(r)
    assert sorted(p.name for p in run.iterdir()) == ["checkpoint.npz"]


# ------------------------------------- 7. temp files, umask, strict JSON


def test_orphaned_temp_files_are_removed(tmp_path):
    from pijax.runner import io

    orphans = [".checkpoint.npz.k3j_x9.tmp", ".metrics.json.abc123.tmp"]
    keep = ["metrics.json", ".hydra", "notes.tmp"]
    for name in orphans + keep:
        (tmp_path / name).write_text("x")
    removed = io.clean_orphans(tmp_path)
    assert sorted(p.name for p in removed) == sorted(orphans)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(keep)


@pytest.mark.parametrize("umask,mode", [(0o022, 0o644), (0o077, 0o600), (0, 0o666)])
def test_files_honour_the_umask(tmp_path, umask, mode):
    from pijax.runner import io

    old = os.umask(umask)
    try:
        io.write_json(tmp_path / "m.json", {"a": 1})
        io.write_npz(tmp_path / "r.npz", x=np.ones(2))
    finally:
        os.umask(old)
    for name in ("m.json", "r.npz"):
        assert (tmp_path / name).stat().st_mode & 0o777 == mode


def test_metrics_are_strict_json_with_non_finite_flagged(tmp_path):
    from pijax.runner import io

    io.write_json(
        tmp_path / "m.json",
        {"a": float("nan"), "curve": np.array([1.0, np.inf]), "b": {"c": -np.inf}},
    )

    def refuse(name):
        raise AssertionError(f"non-standard JSON constant {name}")

    m = json.loads((tmp_path / "m.json").read_text(), parse_constant=refuse)
    assert m["a"] is None and m["curve"] == [1.0, None] and m["b"]["c"] is None
    assert m["non_finite"] == {"a": "nan", "curve[1]": "inf", "b.c": "-inf"}


# --------------------------------------------- 8. divergence and all-NaN runs


class _NanTask:
    """A task whose every roll-out has a NaN cost (a diverging simulator)."""

    def __init__(self, task):
        self._task = task

    def __getattr__(self, name):
        return getattr(self._task, name)

    def rollout(self, theta_t):
        res = self._task.rollout(theta_t)
        return res._replace(q=res.q * np.nan)

    def rollout_forcing(self, f):  # PI2's held-noise fast path (pijax/task.py)
        res = self._task.rollout_forcing(f)
        return res._replace(q=res.q * np.nan)


def test_all_nan_and_diverged_runs_are_flagged(tmp_path):
    from pijax.runner import policy_search
    from pijax.runner.run import EXIT_ALL_NAN, EXIT_DIVERGED, build, exit_code

    cfg = _compose(SMALL_RUN)
    _, task, learner, params = build(cfg)
    m = policy_search.run(cfg, tmp_path / "nan", _NanTask(task), learner, params)
    assert m["status"] == "all_nan" and m["all_nan_runs"] == 1
    assert m["nan_rollouts"] == 2 * 15
    assert exit_code([m["status"]]) == EXIT_ALL_NAN
    assert exit_code(["ok", "diverged"]) == EXIT_DIVERGED
    assert exit_code(["ok", "ok"]) == 0


SMALL_RUN = ["task=viapoint_1dof", "runs=1", "updates=2", "progress=false"]


@pytest.mark.slow
def test_cli_diverging_run_exits_4_with_strict_json_and_umask(tmp_path):
    # the case: viapoint_1dof with algo.noise=1e6, cost 2e7 -> 1e17
    run = tmp_path / "run"
    r = _cli(
        *SMALL_RUN, "algo.noise=1e6", f"hydra.run.dir={run}", cwd=tmp_path, umask=0o022
    )
    assert r.returncode == 4, r.stderr
    assert "diverged" in r.stderr and "Traceback" not in r.stderr
    m = json.loads((run / "metrics.json").read_text())
    assert m["status"] == "diverged" and m["diverged_runs"] == 1
    assert m["learning_curve"][-1] > 1e3 * m["learning_curve"][0]
    for p in run.iterdir():
        if p.is_file():
            assert p.stat().st_mode & 0o777 == 0o644, p


# -------------------------------------------------- 9. errors in the right layer


def test_make_task_refuses_unknown_keys_but_keeps_real_type_errors(monkeypatch):
    from pijax import envs

    with pytest.raises(ValueError, match="'reach_1dof': unknown key task.nope"):
        envs.make_task("reach_1dof", nope=1)

    def broken(dof: int = 2):
        return None + dof  # a bug inside a constructor: a real TypeError

    monkeypatch.setitem(envs.TASKS, "broken", envs.TaskEntry("episodic", broken, ""))
    with pytest.raises(TypeError, match="unsupported operand"):
        envs.make_task("broken", dof=3)
    with pytest.raises(ValueError, match="unknown key task.x"):
        envs.make_task("broken", x=3)


def test_mjx_import_notices_stay_off_stdout():
    code = "import pijax.envs.physics, pijax.envs.trajopt_tasks; from mujoco import mjx"
    r = run_python(code, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert r.stdout == ""
