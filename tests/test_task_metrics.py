"""Every task's own numbers (``task.metrics``) reach ``metrics.json``.

Both loops go over the task registry, so tasks added later are covered
without editing this file:

* every registered task, built from its config, reports finite numbers of its
  own for its initial motion (cheap: no learning, no solver);
* the runner, in-process as ``python -m pijax.runner.run task=X`` runs it (minus
  Hydra's run dir) with tiny settings, writes them as ``task_metrics``. By
  default for one episodic and one trajopt task
  (each kind has one code path from ``task.metrics`` to ``metrics.json``;
  the cheapest to compile of each kind);
  ``PIJAX_TEST_ALL_RUNNERS=1`` runs every registered task (about a minute of
  compilation on 2 cores, most of it the MJX solvers).
"""

import json
import math
import os
from types import SimpleNamespace

import jax
import numpy as np
import pytest
from helpers import composed
from pijax.envs import arms, kinematic
from pijax.envs import metrics as task_metrics
from pijax.envs.metrics import summarise
from pijax.runner import policy_search, trajopt
from pijax.runner.run import build

from pijax import envs

CHEAPEST = {"episodic": "reach_1dof", "trajopt": "unicycle"}  # to compile, per kind


def _one_task_per_kind() -> list[str]:
    out = []
    for kind in sorted({e.kind for e in envs.TASKS.values()}):
        names = sorted(n for n, e in envs.TASKS.items() if e.kind == kind)
        out.append(CHEAPEST[kind] if CHEAPEST.get(kind) in names else names[0])
    return out


RUNNER_TASKS = (
    sorted(envs.TASKS)
    if os.environ.get("PIJAX_TEST_ALL_RUNNERS")
    else _one_task_per_kind()
)


def _tiny_overrides(name: str) -> list[str]:
    """Smallest runner settings of ``task=name`` (algorithm by the task's kind)."""
    task_cfg = composed([f"task={name}"])["task"]
    if envs.TASKS[name].kind == "episodic":
        out = ["algo=pi2", "runs=2", "updates=1", "checkpoint_every=1"]
        out += ["progress=false", "algo.rollouts=2", "algo.reuse=0"]
    else:
        task = envs.make_task(name, **task_cfg)
        native = task.problem.native is not None
        out = ["algo=ilqr", "algo.max_iterations=1", "algo.box=none"]
        out += ["algo.alphas=[1.0]", "algo.boxqp_iterations=1"]
        out.append(f"algo.derivatives={'native_fd' if native else 'autodiff'}")
        if "horizon" in task_cfg:
            out.append("task.horizon=5")
        if "duration" in task_cfg and "timestep" in task_cfg:
            out.append(f"task.duration={5 * task_cfg['timestep']}")
        if task_cfg.get("joint_limits"):  # MJX constraint solver: slow to compile
            out.append("task.joint_limits=false")
    return [f"task={name}", *out]


def _numbers(tree) -> list[float]:
    if isinstance(tree, dict):
        return [x for v in tree.values() for x in _numbers(v)]
    if isinstance(tree, list):
        return [x for v in tree for x in _numbers(v)]
    if isinstance(tree, bool):
        return []
    return [float(tree)] if isinstance(tree, int | float) else []


@pytest.mark.slow
def test_every_registered_task_reports_numbers_of_its_own():
    for name, entry in sorted(envs.TASKS.items()):
        task = envs.make_task(name, **composed([f"task={name}"])["task"])
        if entry.kind == "episodic":
            thetas = np.stack([task.initial_theta(jax.random.PRNGKey(0))] * 2)
            tm = task_metrics.for_runs(task, thetas, [1.0, 2.0])
            assert tm["worst_run"] == 1 and tm["mean"] == tm["per_run"][0], name
        else:  # a motionless "solution": the terminal errors are x0 - goal
            T, n = task.problem.horizon, task.problem.n_state
            X = np.broadcast_to(np.asarray(task.x0, float), (T + 1, n))
            sol = SimpleNamespace(X=X, U=np.asarray(task.initial_controls()))
            tm = task_metrics.for_solution(task, sol, 1.0)
            if getattr(task, "targets", None) is not None:  # a user's MJCF model
                # its errors are named targets' distances (native kinematics):
                # recomputed here through MJX kinematics at x0
                from pijax import mjcf

                data = mjcf.kinematics(task.model, np.asarray(task.x0))
                got = tm["mean"]["terminal_target_errors"]
                for site, target in task.targets["site_targets"].items():
                    want = np.linalg.norm(
                        mjcf.site_pos(task.model, data, site) - np.asarray(target)
                    )
                    np.testing.assert_allclose(got[f"site:{site}"], want, rtol=1e-9)
            else:
                errors = list(tm["mean"]["terminal_errors"].values())
                np.testing.assert_allclose(errors, task.x0 - task.goal, err_msg=name)
        numbers = _numbers(tm["mean"])
        assert numbers and all(math.isfinite(x) for x in numbers), (name, tm)


@pytest.mark.slow
@pytest.mark.parametrize("name", RUNNER_TASKS)
def test_runner_writes_task_metrics(name, tmp_path):
    cfg = composed(_tiny_overrides(name))
    family, task, obj, params = build(cfg)
    if family == "policy_search":
        policy_search.run(cfg, tmp_path, task, obj, params)
    else:
        trajopt.run(cfg, tmp_path)
    saved = json.loads((tmp_path / "metrics.json").read_text())
    tm = saved["task_metrics"]
    assert set(tm) == {"per_run", "mean", "worst", "worst_run"}
    runs = len(tm["per_run"])
    assert runs == (cfg["runs"] if family == "policy_search" else 1)
    assert tm["worst"] == tm["per_run"][tm["worst_run"]]
    numbers = _numbers(tm["mean"])
    assert numbers and all(math.isfinite(x) for x in numbers), tm["mean"]
    if family == "policy_search":
        # the numbers are the task's metrics of each run's final parameters
        theta = np.load(tmp_path / "result.npz")["theta"]
        recomputed = task.metrics(theta[1])
        assert set(recomputed) <= set(tm["mean"]) and recomputed
        np.testing.assert_allclose(
            _numbers(tm["per_run"][1]), _numbers(recomputed), rtol=1e-9
        )
        assert tm["worst_run"] == int(np.argmax(saved["final_costs"]))


def test_summarise_mean_worst_and_diverged_runs():
    per_run = [
        {"err": 1.0, "by_joint": {"a": 1.0, "b": 2.0}, "xs": [1.0, 3.0], "model": "A"},
        {"err": 3.0, "by_joint": {"a": 3.0, "b": 4.0}, "xs": [3.0, 5.0], "model": "A"},
        {"err": 9.0, "by_joint": {"a": 9.0, "b": 9.0}, "xs": [9.0, 9.0], "model": "A"},
    ]
    out = summarise(per_run, [5.0, 7.0, 6.0])
    assert out["worst_run"] == 1 and out["worst"] == per_run[1]
    assert out["mean"]["err"] == pytest.approx(13.0 / 3)
    assert out["mean"]["by_joint"] == pytest.approx({"a": 13.0 / 3, "b": 5.0})
    assert out["mean"]["xs"] == pytest.approx([13.0 / 3, 17.0 / 3])
    assert out["mean"]["model"] == "A"
    # a diverged run (non-finite cost) is the worst and is left out of the mean
    out = summarise(per_run, [5.0, 7.0, float("nan")])
    assert out["worst_run"] == 2 and out["mean"]["err"] == pytest.approx(2.0)
    with pytest.raises(ValueError, match="one cost per run"):
        summarise(per_run, [1.0, 2.0])


def _theta(task, seed=0):
    return task.initial_theta(jax.random.PRNGKey(seed))


def test_kinematic_metrics_match_the_described_motion():
    reach = kinematic.reach_1dof()
    th = _theta(reach)
    d, m = reach.describe(th), reach.metrics(th)
    assert m["final_position_error"] == pytest.approx(abs(1.0 - d["y"][-1, 0]))
    assert m["final_velocity"] == pytest.approx(abs(d["yd"][-1, 0]))

    via1 = kinematic.viapoint_1dof()
    d, m = via1.describe(th), via1.metrics(th)
    assert m["via_error"] == pytest.approx(abs(d["y"][30, 0] - 0.25))  # 300 ms

    nd = kinematic.viapoint_ndof(dof=3)
    th = _theta(nd)
    d, m = nd.describe(th), nd.metrics(th)
    dist = np.linalg.norm(d["points"][:, -1] - np.array([0.5, 0.5]), axis=-1)
    assert m["via_error_m"] == pytest.approx(dist[30])
    assert m["via_min_distance_m"] == pytest.approx(dist.min())
    assert m["via_closest_time_s"] == pytest.approx(0.01 * np.argmin(dist))
    assert m["via_min_distance_m"] < m["via_error_m"]  # min-jerk: closest elsewhere


def test_arm_metrics_read_the_simulated_motion():
    import dataclasses

    s = dataclasses.replace(arms.ArmSettings(), duration=0.3)
    arm3 = arms.arm3_waypoints(s, via_times=(0.1, 0.2, 0.27))
    th = _theta(arm3)
    d, m = arm3.describe(th), arm3.metrics(th)
    for j, (name, tv, g) in enumerate(
        zip(d["joint_names"], (0.1, 0.2, 0.27), (-0.2, 0.4, 1.5), strict=True)
    ):
        assert m["waypoint_errors_rad"][name] == pytest.approx(
            d["q"][round(tv / 0.002), j] - g
        )
    assert m["cost"]["total"] == pytest.approx(float(arm3.cost_terms(th)["total"]))
    # a 0.3 s motion has nothing after 1.6 s
    assert all(math.isnan(v) for v in m["mean_gain_after_1.6s"].values())
    # the thesis's 2 s motion with gain weights at zero: clipped to k_min throughout
    full = arms.arm3_waypoints()
    th = _theta(full).at[3:].set(0.0)
    m = full.metrics(th)
    assert set(m["frac_gain_at_min_after_1.6s"].values()) == {1.0}
    assert set(m["mean_gain_after_1.6s"].values()) == {1.0}  # k_min

    door = arms.door(s)
    th = _theta(door)
    m = door.metrics(th)
    assert m["door_angle_rad"] == pytest.approx(arms.door_angle(door, th)[-1])
    assert m["door_opened"] == (m["door_angle_rad"] >= 0.3)
    assert m["mean_gain_over_initial"] == pytest.approx(1.0)  # gains not learned yet
