"""Config fuzz test: any bad override either passes validation or is one line, exit 2.

Random overrides are drawn from every key of every task and algorithm config
(and the runner's own keys) with wrong types, out-of-range and non-finite
values, and go through :func:`pijax.runner.run.preflight`: the whole check
that ``pijax-run`` makes before Hydra writes anything (keys and types against
``configs/``, the library's constructors, the memory guard, the run dir).
Nothing is compiled, so each example takes well under a second. The outcome
must be 0 (valid) or :data:`~pijax.runner.run.EXIT_BAD_INPUT` with exactly one
line on stderr, never another exception.

Beyond single scalar overrides (issue 33): list-valued and nested values,
removals (``~key``), extra task keys (``+task.<key>=``), and the states of the
run dir (empty, finished, interrupted, a directory where a result file
belongs, a stale lock) with and without ``resume`` / ``overwrite``: a refusal
leaves the folder byte for byte as it was, and a folder holding a result is
never accepted without one of the two.
"""

import contextlib
import io
import os
import pathlib

import pytest
from helpers import CONFIGS
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf


def _pairs():
    from pijax.runner.registry import ALGORITHMS, TASK_KIND_FOR_FAMILY

    from pijax import envs

    out = []
    for t, te in sorted(envs.TASKS.items()):
        for a, ae in sorted(ALGORITHMS.items()):
            if TASK_KIND_FOR_FAMILY[ae.kind] != te.kind:
                continue
            if not (CONFIGS / "task" / f"{t}.yaml").is_file():
                continue
            # pi_control's eq. 4.58 check differentiates an MJX model op by op
            # (minutes): correct, but not for a fuzz test; the pendulum has an
            # identical pure-JAX step (task.dynamics=jax, see EXTRA)
            if a == "pi_control" and t != "pendulum":
                continue
            out.append((t, a))
    return out


PAIRS = _pairs()
EXTRA = {("pendulum", "pi_control"): ["task.dynamics=jax"]}
ROOT_KEYS = [
    "seed",
    "runs",
    "updates",
    "resume",
    "checkpoint_every",
    "x64",
    "memory_limit_gb",
    "divergence_ratio",
    "debug.stop_after",
]


def _leaves(prefix: str, node) -> list[str]:
    if isinstance(node, dict):
        out = []
        for k, v in node.items():
            if k in ("name", "per_dof"):
                continue
            out += _leaves(f"{prefix}.{k}", v)
        return out
    return [prefix]


def _keys(group: str, name: str) -> list[str]:
    from pijax.runner.run import _group_file

    # the file with the base nodes its defaults list names (configs/algo/_*.yaml)
    raw = OmegaConf.to_container(_group_file(CONFIGS / group / f"{name}.yaml"))
    return _leaves(group, raw)


BAD_VALUES = [
    "abc",
    "true",
    "false",
    "null",
    "1.5",
    "0",
    "-1",
    "-0.5",
    "1e30",
    "-1e30",
    "4294967296",
    "nan",
    "inf",
    "-inf",
    "[]",
    "[1,abc]",
    "[nan,1]",
    "[-1.0,2.0]",
    "[1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20]",
    "{a: 1}",
    "''",
    "[0.1,0.2,0.3]",
    "[[0.1,0.2],[0.3]]",
    "[[1,2],[3,4]]",
    "[[[0.1]]]",
    "[true,false]",
    "{a: {b: 1}}",
    "[{a: 1}]",
]
EXTRA_KEYS = ["foo", "n_basis", "nthread", "via", "duration", "horizon", "dof"]


@st.composite
def bad_override(draw):
    task, algo = draw(st.sampled_from(PAIRS))
    keys = ROOT_KEYS + _keys("task", task) + _keys("algo", algo)
    key = draw(st.sampled_from(keys))
    value = draw(st.sampled_from(BAD_VALUES))
    kind = draw(st.sampled_from(["set", "set", "set", "remove", "extra"]))
    if kind == "remove":
        change = f"~{key}"
    elif kind == "extra":  # a key the task's config does not list
        change = f"++task.{draw(st.sampled_from(EXTRA_KEYS))}={value}"
    else:
        change = f"{key}={value}"
    return [f"task={task}", f"algo={algo}", *EXTRA.get((task, algo), []), change]


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz") / "run"


@settings(
    max_examples=int(os.environ.get("PIJAX_FUZZ_EXAMPLES", 20)),
    deadline=None,
    derandomize=True,  # the same examples in every CI run
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(overrides=bad_override())
def test_any_bad_override_passes_or_is_one_line_exit_2(overrides, out_dir):
    from pijax.runner import run

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = run.preflight([*overrides, f"hydra.run.dir={out_dir}"])
    run._BUILT.clear()
    lines = err.getvalue().strip().splitlines()
    if code == 0:
        assert lines == [], (overrides, lines)
    else:
        assert code == run.EXIT_BAD_INPUT, (overrides, code)
        assert len(lines) == 1 and lines[0].startswith("pijax-run: error: "), (
            overrides,
            lines,
        )
    assert not os.path.exists(out_dir)  # validation writes nothing


def _snapshot(folder: pathlib.Path) -> dict:
    if not folder.exists():
        return {}
    return {
        str(p.relative_to(folder)): p.read_bytes() if p.is_file() else "dir"
        for p in sorted(folder.rglob("*"))
    }


def _make_state(folder: pathlib.Path, state: str) -> None:
    import json

    from pijax.runner.rundir import LOCK_NAME

    if state == "absent":
        return
    folder.mkdir(parents=True)
    if state == "finished":
        (folder / "metrics.json").write_text(json.dumps({"config": {"seed": 9}}))
    elif state == "interrupted":
        (folder / "checkpoint.npz").write_bytes(b"PK\x03\x04 not a checkpoint")
    elif state == "dir_for_metrics":
        (folder / "metrics.json").mkdir()
    elif state == "stale_lock":  # a lock file whose process is gone
        (folder / LOCK_NAME).write_text('{"pid": 999999999, "host": "elsewhere"}')


STATES = ["absent", "empty", "finished", "interrupted", "dir_for_metrics", "stale_lock"]
_COUNT = [0]


@settings(
    max_examples=int(os.environ.get("PIJAX_FUZZ_EXAMPLES", 20)),
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    state=st.sampled_from(STATES),
    flags=st.sampled_from([[], ["resume=true"], ["overwrite=true"]]),
    change=st.sampled_from([[], ["seed=3"], ["algo.noise=[0.1,0.2]"], ["~runs"]]),
)
def test_run_dir_states_are_refused_or_kept_intact(state, flags, change, out_dir):
    from pijax.runner import run

    _COUNT[0] += 1
    folder = out_dir.parent / f"state{_COUNT[0]}"
    _make_state(folder, state)
    before = _snapshot(folder)
    args = ["task=reach_1dof", "runs=1", *flags, *change, f"hydra.run.dir={folder}"]
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = run.preflight(args)
    run._BUILT.clear()
    lines = err.getvalue().strip().splitlines()
    assert _snapshot(folder) == before, args  # preflight writes nothing
    if code:
        assert code == run.EXIT_BAD_INPUT, (args, code)
        assert len(lines) == 1 and lines[0].startswith("pijax-run: error: "), lines
    else:
        assert lines == [], lines
    holds_result = state in ("finished", "interrupted")
    if holds_result and not flags or state == "dir_for_metrics":
        assert code == run.EXIT_BAD_INPUT, (args, lines)  # never silently replaced
    if holds_result and flags == ["resume=true"]:
        assert code == run.EXIT_BAD_INPUT, (args, lines)  # another config / damaged
