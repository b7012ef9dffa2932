"""Run dirs (issue 33): one process per folder, nothing overwritten silently,
temp files of live runs kept, multirun jobs in their own folders, recorded and
all run; every bad input refused up front in one line naming the key.

Most checks call :func:`pijax.runner.run.preflight` (the whole check before
Hydra writes anything; nothing is compiled) or :mod:`pijax.runner.rundir` in
this process; two go through the CLI (two processes into one folder, a
multirun with a failing job) on the tiniest task and budget.
"""

import contextlib
import dataclasses
import io
import json
import os
import pathlib
import signal
import subprocess
import sys
import textwrap

import jax
import numpy as np
import pytest
from helpers import CLI, cli_env, composed, run_cli

TINY = ["task=reach_1dof", "runs=1", "updates=2", "progress=false"]


def _preflight(*args) -> tuple[int, list[str]]:
    from pijax.runner import run

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = run.preflight(list(args))
    run._BUILT.clear()
    return code, err.getvalue().strip().splitlines()


def _refused(*args) -> str:
    code, lines = _preflight(*args)
    assert code == 2, lines
    assert len(lines) == 1 and lines[0].startswith("pijax-run: error: "), lines
    return lines[0]


def _finished(folder: pathlib.Path, cfg_overrides=()) -> dict:
    """A folder holding a finished run's metrics.json of the config TINY (+)."""
    folder.mkdir(parents=True, exist_ok=True)
    cfg = composed([*TINY, *cfg_overrides])
    (folder / "metrics.json").write_text(json.dumps({"config": cfg}))
    return cfg


def _files(folder: pathlib.Path) -> dict:
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


# ----------------------------------------------------------------- 1. locks

HOLDER = textwrap.dedent(
    """
    import fcntl, json, os, socket, sys, time
    fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)
    os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                             "started": "2026-01-01T00:00:00+00:00"}).encode())
    print("locked", flush=True)
    time.sleep(60)
    """
)


@pytest.fixture
def held_dir(tmp_path):
    """A run dir whose lock another (plain Python) process holds."""
    from pijax.runner import rundir

    folder = tmp_path / "busy"
    folder.mkdir()
    p = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(folder / rundir.LOCK_NAME)],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert p.stdout.readline().strip() == "locked"
    yield folder, p
    p.kill()
    p.wait()


def test_a_locked_run_dir_is_refused_naming_the_holder(held_dir):
    from pijax.runner import rundir

    folder, holder = held_dir
    pid = holder.pid
    before = _files(folder)
    line = _refused(*TINY, f"hydra.run.dir={folder}")
    assert f"in use by pid {pid}" in line and "since 2026-01-01" in line
    assert "hydra.run.dir" in line
    assert _files(folder) == before  # nothing written, the lock untouched
    with pytest.raises(rundir.Busy, match=str(pid)):
        rundir.acquire(folder)


def test_a_stale_lock_of_a_killed_process_is_taken_over(held_dir, capsys):
    from pijax.runner import rundir

    folder, holder = held_dir
    pid = holder.pid
    holder.send_signal(signal.SIGKILL)  # the kernel drops its flock; the file stays
    holder.wait()
    assert (folder / rundir.LOCK_NAME).is_file()
    assert _preflight(*TINY, f"hydra.run.dir={folder}")[0] == 0
    rundir.take(folder)
    try:
        assert rundir.holds(folder)
        assert f"stale lock of {folder} left by pid {pid}" in capsys.readouterr().err
        info = json.loads((folder / rundir.LOCK_NAME).read_text())
        assert info["pid"] == os.getpid()
    finally:
        rundir.release(folder)
    assert not (folder / rundir.LOCK_NAME).exists()


@pytest.mark.slow
def test_two_processes_into_one_folder_second_exits_2_first_as_alone(tmp_path):
    """Both started together (the issue's case: both exited 0, one's results
    lost): one runs, the other exits 2 with one line, either naming the
    running holder or, had the first finished already, its finished result."""
    from pijax.runner import policy_search, rundir
    from pijax.runner.run import _set_precision, build

    args = ["task=reach_1dof", "runs=1", "updates=20", "checkpoint_every=2"]
    folder = tmp_path / "shared"
    procs = {
        seed: subprocess.Popen(
            [sys.executable, *CLI, *args, f"seed={seed}"]
            + ["progress=false", f"hydra.run.dir={folder}"],
            cwd=tmp_path,
            env=cli_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for seed in (0, 7)
    }
    done = {}
    for seed, p in procs.items():
        err = p.communicate(timeout=300)[1]
        done[seed] = (err, p.returncode)
    codes = sorted(code for _, code in done.values())
    assert codes == [0, 2], done
    winner = next(seed for seed, (_, code) in done.items() if code == 0)
    loser_err = next(err for err, code in done.values() if code == 2)
    lines = loser_err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pijax-run: error: run dir")
    assert (
        f"in use by pid {procs[winner].pid}" in lines[0]
        or "holds a finished run" in lines[0]
    ), lines
    # the winner's results are those of the same run alone
    cfg = composed([*args, f"seed={winner}", "progress=false"])
    alone = tmp_path / "alone"
    alone.mkdir()
    x64 = bool(jax.config.jax_enable_x64)
    _set_precision(cfg)  # as the CLI does (float32 here)
    try:
        family, task, learner, params = build(cfg)
        ref = policy_search.run(cfg, alone, task, learner, params)
    finally:  # the rest of this worker's tests run in float64 (conftest)
        jax.config.update("jax_enable_x64", x64)
    got = json.loads((folder / "metrics.json").read_text())
    assert got["config"]["seed"] == winner
    np.testing.assert_array_equal(got["learning_curve"], ref["learning_curve"])
    with np.load(folder / "result.npz") as a, np.load(alone / "result.npz") as b:
        assert all(np.array_equal(a[k], b[k]) for k in b.files)
    assert not (folder / rundir.LOCK_NAME).exists()  # released at exit


# ------------------------------------------------------ 2. no silent overwrite


def test_a_finished_run_is_refused_without_resume_or_overwrite(tmp_path):
    folder = tmp_path / "done"
    _finished(folder)
    before = _files(folder)
    line = _refused(*TINY, f"hydra.run.dir={folder}")
    assert "finished run (metrics.json)" in line
    assert "resume=true" in line and "overwrite=true" in line
    assert _files(folder) == before
    assert _preflight(*TINY, "overwrite=true", f"hydra.run.dir={folder}")[0] == 0
    line = _refused(*TINY, "seed=3", "resume=true", f"hydra.run.dir={folder}")
    assert "different configuration" in line and "seed: 0 -> 3" in line
    line = _refused(*TINY, "resume=true", "overwrite=true", f"hydra.run.dir={folder}")
    assert "exclude each other" in line
    assert _files(folder) == before


def test_an_interrupted_run_is_refused_without_resume(tmp_path):
    folder = tmp_path / "half"
    folder.mkdir()
    (folder / "checkpoint.npz").write_bytes(b"x")
    line = _refused(*TINY, f"hydra.run.dir={folder}")
    assert "interrupted run (checkpoint.npz)" in line


@pytest.mark.parametrize("name", ["metrics.json", "checkpoint.npz", "result.npz"])
def test_a_folder_where_a_result_file_belongs_is_refused(tmp_path, name):
    folder = tmp_path / "run"
    (folder / name).mkdir(parents=True)
    line = _refused(*TINY, f"hydra.run.dir={folder}")
    assert f"{name} is not a regular file" in line


def test_overwrite_removes_the_old_results_under_the_lock(tmp_path):
    from pijax.runner import rundir

    folder = tmp_path / "old"
    cfg = _finished(folder)
    for name in ("result.npz", "checkpoint.npz", "learning_curve.png", "notes.txt"):
        (folder / name).write_text("old")
    state = rundir.open_run({**cfg, "overwrite": True}, folder)
    try:
        assert state == "overwrite"
        assert sorted(p.name for p in folder.iterdir()) == [
            rundir.LOCK_NAME,
            "notes.txt",  # not pijax's: kept
        ]
    finally:
        rundir.release(folder)


def test_resume_without_a_checkpoint_starts_afresh_and_says_so(tmp_path, capsys):
    from pijax.runner import rundir

    folder = tmp_path / "empty"
    assert _preflight(*TINY, "resume=true", f"hydra.run.dir={folder}")[0] == 0
    assert not folder.exists()
    state = rundir.open_run({"resume": True}, folder)
    rundir.release(folder)
    assert state == "restart"
    err = capsys.readouterr().err
    assert "resume=true but" in err and "starting afresh" in err


def test_temp_files_of_live_processes_are_kept(tmp_path):
    from pijax.runner import io as pio

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    names = {
        "own": f".metrics.json.p{os.getpid()}-abc.tmp",
        "dead": f".checkpoint.npz.p{dead.pid}-k3j_x9.tmp",
        "live": f".checkpoint.npz.p{os.getppid()}-zz9.tmp",  # our parent: alive
        "legacy": ".result.npz.q1w2e3.tmp",
    }
    for n in names.values():
        (tmp_path / n).write_text("x")
    removed = {p.name for p in pio.clean_orphans(tmp_path)}
    assert removed == {names["own"], names["dead"], names["legacy"]}
    assert (tmp_path / names["live"]).exists()
    # the atomic writer names its temp files with its pid
    seen = []
    real = os.replace
    pio.os.replace = lambda a, b: (seen.append(pathlib.Path(a).name), real(a, b))
    try:
        pio.write_json(tmp_path / "m.json", {"a": 1})
    finally:
        pio.os.replace = real
    assert seen[0].startswith(f".m.json.p{os.getpid()}-")


# ------------------------------------------------------------- 3. multiruns


@pytest.mark.parametrize(
    "sweep",
    [
        ["seed=0,0"],
        ["seed=0,1", "hydra.sweep.subdir=same"],
        ["seed=0,1", "hydra.job.config.override_dirname.exclude_keys=[seed]"],
    ],
)
def test_multirun_jobs_sharing_a_folder_are_refused_before_any_runs(tmp_path, sweep):
    line = _refused("-m", *TINY, *sweep, f"hydra.sweep.dir={tmp_path / 's'}")
    assert "would write to the same folder" in line
    assert "hydra.sweep.subdir" in line
    assert not (tmp_path / "s").exists()


def test_a_grid_with_a_point_twice_is_refused(tmp_path):
    line = _refused(*TINY, "+grid.algo.noise=[0.1,0.1]", f"hydra.run.dir={tmp_path}/g")
    assert "grid.algo.noise" in line and "differ" in line


@pytest.mark.slow
def test_a_multirun_with_a_failing_job_runs_the_others_and_summarizes(tmp_path):
    from pijax.runner import rundir

    sweep = tmp_path / "sweep"
    r = run_cli(
        "-m",
        *TINY,
        "checkpoint_every=1",
        "debug.stop_after=1,2",  # job 0 stops early (exit 3), job 1 runs on
        "hydra.sweep.subdir=${hydra.job.num}",
        f"hydra.sweep.dir={sweep}",
        cwd=tmp_path,
        timeout=400,
    )
    assert r.returncode == 3, r.stderr  # the sweep's exit code: not all succeeded
    assert "1 of 2 jobs did not succeed" in r.stderr
    jobs = json.loads((sweep / rundir.SUMMARY).read_text())["jobs"]
    by_num = {j["job"]: j for j in jobs}
    assert [by_num[i]["status"] for i in range(2)] == ["interrupted", "ok"]
    assert [by_num[i]["exit_code"] for i in range(2)] == [3, 0]
    assert "debug.stop_after=1" in by_num[0]["overrides"]
    assert (sweep / "0" / "checkpoint.npz").is_file()
    assert not (sweep / "0" / "metrics.json").exists()
    assert (sweep / "1" / "metrics.json").is_file()  # ran after job 0 failed
    assert not any((sweep / str(i) / rundir.LOCK_NAME).exists() for i in range(2))


# ------------------------------------------------------------ 4. validation


@pytest.mark.parametrize(
    "overrides,match",
    [
        (["task=viapoint_ndof", f"algo={a}", "algo.noise=[0.1,0.2,0.3]"], "10 x 10")
        for a in ("pi2", "pibb", "pi2_cma", "power", "reinforce", "gpomdp", "enac")
    ]
    + [
        (["task=viapoint_ndof", "algo=fd", "algo.noise=[0.1,0.2]"], "list of 10"),
        (["task=viapoint_ndof", "algo=cmaes", "algo.noise=[0.1,0.2]"], "list of 10"),
        (["task=viapoint_ndof", "algo=pi2", "algo.noise=[[0.1,0.2],[0.3]]"], "ragged"),
        (["task=reach_1dof", "algo=pi2", "algo.noise=[[[0.1]]]"], "1 x 10"),
        (["task=pendulum", "algo=ilqr", "task.horizon=0"], "horizon must be"),
        (["task=cartpole", "algo=ilqg", "task.horizon=-3"], "horizon must be"),
        (["task=unicycle", "algo=ilqr", "task.horizon=0"], "horizon must be"),
        (
            ["task=pendulum", "algo=pi_control", "task.dynamics=jax", "task.horizon=0"],
            "horizon must be",
        ),
        (["task=pendulum", "algo=mppi", "task.horizon=0"], "horizon must be"),
        (["task=rhythmic_viapoint", "+task.foo=1"], "unknown rhythmic_viapoint set"),
        (["task=rhythmic_viapoint", "task.n_basis=0"], "n_basis must be an integer"),
        (["task=gap_jump", "+task.foo=1"], "unknown gap_jump setting"),
        (["task=gap_jump", "+task.nthread=0"], "nthread must be"),
        (["task=gap_jump", "task.n_basis=-5"], "n_basis must be an integer"),
        (["task=arm3_waypoints", "+task.nthread=-1"], "nthread must be"),
        (["task=viapoint_ndof", "~algo.noise"], "algo.noise cannot be removed"),
        (["task=viapoint_ndof", "~seed"], "seed cannot be removed"),
        (["task=viapoint_ndof", "task.weight_norm=bogus"], "weight_norm must be"),
        (["task=viapoint_ndof", "task.n_basis=1.5"], "n_basis must be an integer"),
        (["task=viapoint_ndof", "~task.dof"], "task.dof cannot be removed"),
        (["task=reach_1dof", "~debug.stop_after"], "stop_after cannot be removed"),
        (["task=rhythmic_viapoint", "task.period=4294967296"], "steps; must be in"),
        (["task=pendulum", "algo=ilqr", "task.control_weight=0"], "control_weight"),
        (["task=finger_tap", "algo=mppi", "task.control_weight=-1"], "control_weight"),
        (["task=door", "algo=pibb", "algo.upper_absolute=false"], "upper_absolute"),
    ],
)
def test_bad_shapes_and_keys_are_one_line_refusals(tmp_path, overrides, match):
    line = _refused(*overrides, f"hydra.run.dir={tmp_path / 'x'}")
    assert match in line, line
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize(
    "override",
    ["task.formulation=thesis", "task.control_dt=true", "task.weight_norm=sum"],
)
def test_documented_options_of_null_defaults_are_accepted(tmp_path, override):
    code, lines = _preflight(
        "task=viapoint_ndof", override, f"hydra.run.dir={tmp_path}"
    )
    assert (code, lines) == (0, [])


def test_any_exception_of_a_constructor_is_a_one_line_refusal(tmp_path, monkeypatch):
    from pijax import envs

    entry = envs.TASKS["reach_1dof"]

    def broken(**kw):
        raise KeyError("missing_table")

    monkeypatch.setitem(
        envs.TASKS, "reach_1dof", dataclasses.replace(entry, make=broken)
    )
    line = _refused(*TINY, f"hydra.run.dir={tmp_path / 'x'}")
    assert "KeyError" in line and "missing_table" in line


def test_other_config_trees_and_grids_are_checked_before_hydra(tmp_path):
    extra = tmp_path / "extra_configs"
    extra.mkdir()
    line = _refused(
        "--config-dir",
        str(extra),
        *TINY,
        "algo.noise=-1",
        f"hydra.run.dir={tmp_path}/x",
    )
    assert "noise" in line
    line = _refused(*TINY, "+grid.algo.rollouts=[4,8]", f"hydra.run.dir={tmp_path}/g")
    assert "grid.algo.rollouts" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["extra_configs"]


def test_a_flipped_byte_in_a_checkpoint_is_refused_in_preflight(tmp_path):
    import zipfile

    from pijax.runner import io as pio
    from pijax.runner import policy_search

    cfg = composed([*TINY, "resume=true"])
    folder = tmp_path / "run"
    path = folder / policy_search.CHECKPOINT
    hashed = policy_search.hashed_config(cfg)
    pio.save_pytree(
        path,
        {"theta": np.arange(64.0)},
        hash=np.asarray(pio.config_hash(hashed)),
        config=np.asarray(pio.config_text(hashed)),
        done=np.asarray(1),
    )
    with zipfile.ZipFile(path) as z:
        info = z.getinfo("leaf_0000.npy")
    raw = bytearray(path.read_bytes())
    start = info.header_offset + 30 + len(info.filename)  # local header, then
    start += int.from_bytes(
        raw[info.header_offset + 28 : start - len(info.filename)], "little"
    )
    raw[start + info.compress_size - 9] ^= 0xFF  # its own extra field: the data
    path.write_bytes(bytes(raw))
    with np.load(path) as data:  # the extras still read: only the state is hit
        assert int(data["extra_done"]) == 1
    line = _refused(*TINY, "resume=true", f"hydra.run.dir={folder}")
    assert "checkpoint" in line and "damaged" in line
