"""Config fuzz test: any bad override either passes validation or is one line, exit 2.

Random overrides are drawn from every key of every task and algorithm config
(and the runner's own keys) with wrong types, out-of-range and non-finite
values, and go through :func:`experiments.run.preflight`: the whole check
that ``pijax-run`` makes before Hydra writes anything (keys and types against
``configs/``, the library's constructors, the memory guard, the run dir).
Nothing is compiled, so each example takes well under a second. The outcome
must be 0 (valid) or :data:`~experiments.run.EXIT_BAD_INPUT` with exactly one
line on stderr, never another exception.
"""

import contextlib
import io
import os
import pathlib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"


def _pairs():
    import envs
    from experiments.registry import ALGORITHMS, TASK_KIND_FOR_FAMILY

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
    from experiments.run import _group_file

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
]


@st.composite
def bad_override(draw):
    task, algo = draw(st.sampled_from(PAIRS))
    keys = ROOT_KEYS + _keys("task", task) + _keys("algo", algo)
    key = draw(st.sampled_from(keys))
    value = draw(st.sampled_from(BAD_VALUES))
    return [f"task={task}", f"algo={algo}", *EXTRA.get((task, algo), [])] + [
        f"{key}={value}"
    ]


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
    from experiments import run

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
