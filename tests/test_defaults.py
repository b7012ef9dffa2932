"""Every advertised default works: each registered task with each algorithm the
registry marks compatible, configured by the config files alone.

Fast checks (always run): every pair passes the runner's whole pre-flight (the
config checks and the library's constructors: what ``pijax-run task=T algo=A``
does before it compiles anything; the two finger x pi_control pairs, whose
pre-flight alone takes 13-16 s, only in the full check), every task's own
default algorithm is one that can solve it, and the model-based defaults of
the issue's acceptance
(``task=unicycle``, ``task=pendulum``, ``task=cartpole``, all with their
default algorithm iLQR / iLQG) run through the CLI to ``converged``.

The full check runs every pair through the CLI with defaults only and judges
the outcome (exit 0, and ``converged`` for the model-based solvers on the
swing-ups and the unicycle, a lower final than initial cost for the learners,
path-integral control and MPPI, and the finger solves). It takes hours on two
cores, so it is opt-in::

    PIJAX_FULL_DEFAULTS=1 .venv/bin/python -m pytest tests/test_defaults.py -k full -n 2

Pick pairs with ``-k`` (``-k "full and gap_jump"``).
"""

from __future__ import annotations

import json
import os
import pathlib

import jax
import pytest
from helpers import composed, run_cli
from pijax.runner import run as runner
from pijax.runner.registry import ALGORITHMS, TASK_KIND_FOR_FAMILY

from pijax import envs

PAIRS = [
    (task, algo)
    for task, t_entry in sorted(envs.TASKS.items())
    for algo, a_entry in sorted(ALGORITHMS.items())
    if TASK_KIND_FOR_FAMILY[a_entry.kind] == t_entry.kind
]
# pi_control's pre-flight checks eq. 4.58 by differentiating the finger's MJX
# model op by op (13-16 s a task, the same in the CLI): left to the full check.
# The same for task=mjcf's default arm (73 s under load: the MJX step and the
# kinematics of its site cost, op by op).
SLOW_PREFLIGHT = {("finger_flex", "pi_control"), ("finger_tap", "pi_control")}
SLOW_PREFLIGHT.add(("mjcf", "pi_control"))
# Pairs the runner refuses in pre-flight (exit 2, one line), by design:
# path-integral control needs control-affine dynamics (eq. 4.2), which an RK4
# step is not.
REFUSED = {("cart_double_pendulum", "pi_control"): "not control-affine"}
FAST_PAIRS = [p for p in PAIRS if p not in SLOW_PREFLIGHT and p not in REFUSED]
# Model-based solvers whose job is a certified optimum on these tasks.
SOLVERS = ("ilqr", "ilqg", "ddp", "sddp", "fddp")
CERTIFIED_TASKS = ("pendulum", "cartpole", "unicycle")


def test_every_registered_task_and_algorithm_is_covered():
    tasks = {t for t, _ in PAIRS}
    algos = {a for _, a in PAIRS}
    assert tasks == set(envs.TASKS) and algos == set(ALGORITHMS)
    assert len(PAIRS) >= 90  # 8 episodic tasks x 9 learners + 5 trajopt x 6


def _composed_with_choices(overrides):
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    with initialize_config_dir(str(runner.CONFIGS), version_base=None):
        cfg = compose("config", list(overrides), return_hydra_config=True)
        choices = OmegaConf.to_container(cfg.hydra.runtime.choices)
        return runner._plain(cfg), choices


@pytest.fixture
def keep_precision():
    x64 = bool(jax.config.jax_enable_x64)
    yield
    jax.config.update("jax_enable_x64", x64)


@pytest.mark.parametrize(
    "task,algo", FAST_PAIRS, ids=[f"{t}-{a}" for t, a in FAST_PAIRS]
)
def test_every_pair_passes_preflight_with_defaults(
    task, algo, tmp_path, keep_precision
):
    plain, choices = _composed_with_choices([f"task={task}", f"algo={algo}"])
    assert plain["task"]["name"] == task and plain["algo"]["name"] == algo
    family, built_task, obj, params = runner.validate_job(
        plain, tmp_path / "o", choices
    )
    assert TASK_KIND_FOR_FAMILY[family] == envs.TASKS[task].kind
    assert obj is not None and params is not None
    assert not (tmp_path / "o").exists()  # pre-flight writes nothing


@pytest.mark.parametrize("task", sorted(envs.TASKS))
def test_every_task_alone_picks_an_algorithm_that_solves_it(task, keep_precision):
    plain, choices = _composed_with_choices([f"task={task}"])
    algo = plain["algo"]["name"]
    assert TASK_KIND_FOR_FAMILY[ALGORITHMS[algo].kind] == envs.TASKS[task].kind
    assert choices["algo"] == algo  # the tuned file follows the chosen algorithm
    if envs.TASKS[task].kind == "trajopt":
        expected = {"unicycle": "ilqr", "cart_double_pendulum": "fddp"}
        assert algo == expected.get(task, "ilqg")


@pytest.mark.parametrize("task,algo", sorted(REFUSED))
def test_refused_pairs_fail_preflight_with_one_line(
    task, algo, tmp_path, keep_precision
):
    plain, choices = _composed_with_choices([f"task={task}", f"algo={algo}"])
    with pytest.raises(ValueError, match=REFUSED[(task, algo)]):
        runner.validate_job(plain, tmp_path / "o", choices)
    assert not (tmp_path / "o").exists()


def _cli(args, out: pathlib.Path, timeout=3000):
    r = run_cli(
        *args,
        "progress=false",
        f"hydra.run.dir={out}",
        cwd=out.parent,
        timeout=timeout,
    )
    metrics = out / "metrics.json"
    return r, (json.loads(metrics.read_text()) if metrics.is_file() else None)


def _judge(task: str, algo: str, r, m) -> None:
    """Exit 0 and a status that says the method did its job."""
    assert r.returncode == 0, f"{task}/{algo}: exit {r.returncode}: {r.stderr[-2000:]}"
    assert m is not None, f"{task}/{algo}: no metrics.json"
    assert m["task"] == task and m["algo"] == algo
    if algo in SOLVERS:
        if task in CERTIFIED_TASKS:
            assert m["status"] == "converged", (task, algo, m["status"])
        assert m["final_cost"] < m["cost_history"][0], (task, algo)
    elif "learning_curve" in m:  # the episodic learners
        assert m["status"] == "ok", (task, algo, m["status"])
        curve = m["learning_curve"]
        assert curve[-1] < curve[0], (task, algo, curve[0], curve[-1])
    else:  # pi_control, and MPPI's closed loop: better than the zero controls
        assert m["final_cost"] < m["initial_cost"], (task, algo, m["initial_cost"])


@pytest.mark.slow
@pytest.mark.parametrize("task", CERTIFIED_TASKS)
def test_trajopt_task_defaults_converge_from_the_cli(task, tmp_path):
    """``pijax-run task=<task>``: its default algorithm, every setting a
    default, ends ``converged`` (a certified optimum) and records where it ran."""
    r, m = _cli([f"task={task}"], tmp_path / task)
    _judge(task, m["algo"] if m else "?", r, m)
    assert m["algo"] == ("ilqr" if task == "unicycle" else "ilqg")
    assert m["derivatives"] == ("autodiff" if task == "unicycle" else "native_fd")
    assert m["box"] == ("none" if task == "unicycle" else "boxqp")
    assert m["precision"] == "float64"
    assert m["versions"]["mujoco"] == m["versions"]["mujoco-mjx"]
    assert m["devices"]["count"] >= 1


FULL = os.environ.get("PIJAX_FULL_DEFAULTS") == "1"

# Pairs whose defaults exit 0 but do not learn, measured by this check on
# 24 December 2026 (mean cost initial -> final, 10 runs): learners with no
# tuned values for these tasks (the thesis runs them only on the kinematic
# tasks), handed to issue 29's tuning rule. Strict: a pair that starts to
# learn fails here until it is taken off the list.
KNOWN_NOT_LEARNING = {
    ("arm6_waypoint", "enac"): "959.770 -> 959.770 (lr 1e-7 moves nothing)",
    ("door", "enac"): "2577.830 -> 2577.831",
    ("door", "fd"): "2577.83 -> 2589.97",
    ("door", "gpomdp"): "2577.83 -> 2579.61",
    (
        "gap_jump",
        "enac",
    ): "1170.24 -> 1170.50 (51 roll-outs, the least eq. 5.16 admits)",
    ("gap_jump", "gpomdp"): "1170.24 -> 1171.32",
    ("gap_jump", "pi2_cma"): "1170.24 -> 1192.85",
    ("rhythmic_viapoint", "pi2_cma"): "3155 -> 26660 (runs end 269 to 131194)",
    # closed loop against the zero commands' cost (noise 0.5, half the box)
    ("finger_flex", "mppi"): "9042 against 1235",
}


def _full_param(task, algo):
    known = KNOWN_NOT_LEARNING.get((task, algo))
    marks = [pytest.mark.xfail(strict=True, reason=known)] if known else []
    return pytest.param(task, algo, id=f"{task}-{algo}", marks=marks)


@pytest.mark.skipif(not FULL, reason="hours: set PIJAX_FULL_DEFAULTS=1")
@pytest.mark.parametrize("task,algo", [_full_param(t, a) for t, a in PAIRS])
def test_full_defaults(task, algo, tmp_path):
    r, m = _cli([f"task={task}", f"algo={algo}"], tmp_path / f"{task}-{algo}")
    if (task, algo) in REFUSED:
        assert r.returncode == 2 and REFUSED[(task, algo)] in r.stderr
        return
    _judge(task, algo, r, m)


def test_known_failures_name_registered_pairs():
    assert set(KNOWN_NOT_LEARNING) <= set(PAIRS)


def test_composed_defaults_are_what_the_test_composes():
    """The helper above composes exactly as the runner's documented path."""
    plain, _ = _composed_with_choices(["task=pendulum"])
    assert plain == composed(["task=pendulum"])
