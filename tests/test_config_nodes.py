"""One statement per default: a walk over every config node (issue 32).

Every algorithm and task node is built on a base file generated from the
library (:mod:`pijax.runner.schema`: config dataclasses, params builders, task
constructors). The walk:

- a base file (``configs/{algo,task}/_<base>.yaml``) holds exactly the
  library's defaults (read here from the signatures and dataclasses, not from
  the renderer) plus the runner's keys of its family;
- an algorithm or task file states a base key only where its value differs
  (a deviation), and each deviation carries a comment on its line or right
  above it saying why; a key that is not in the base is one of
  :data:`OWN_KEYS` (with its reason) or a task's run length;
- a tuned file (``configs/tuned/<algo>_<task>.yaml``, deviations by nature)
  states no key equal to what it overrides (the base and the algorithm file);
- a sweep file states no root key equal to the root config's.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re

import pytest
from omegaconf import OmegaConf
from pijax.runner import schema

import pijax

C = schema.CONFIGS
KEY_LINE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*):")

# Keys an algorithm file states that no library object has a default for, each
# with its reason: the file is their one statement.
OWN_KEYS = {
    ("mppi", "noise"): "mppi_params(noise) has no default: the std is the task's scale",
    ("pi_control", "lam"): "pi_control_params(lam) has no default: with R it sets the "
    "exploration (lambda R^-1 = Sigma)",
    (
        "fddp",
        "init_states",
    ): "the runner's initial state trajectory (runner/trajopt.py)",
}
# The runner's keys of every task file: the thesis's run length of that task.
TASK_RUNNER_KEYS = {"name", "updates"}


def _load(path) -> dict:
    return OmegaConf.to_container(OmegaConf.load(path))


def _same(a, b) -> bool:
    """Equal as config values: numbers by value (``10`` restates ``10.0``),
    booleans and strings by type and value, lists element by element."""
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if _num(a) and _num(b):
        return a == b
    return type(a) is type(b) and a == b


def _num(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _commented(path, key: str) -> bool:
    """``key``'s line in ``path`` has a comment, or a comment line is right above."""
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        m = KEY_LINE.match(line)
        if m and m.group(1) == key:
            above = lines[i - 1].lstrip() if i else ""
            return "#" in line or above.startswith("#")
    raise AssertionError(f"{path}: no line for {key}")


# ------------------------------------------------------- the library's values


def _library_value(value):
    if isinstance(value, tuple):
        return [_library_value(v) for v in value]
    if isinstance(value, float) and math.isinf(value):
        return None  # written as null (no bound)
    return value


def _from_library(base: str) -> dict:
    """The base's defaults read from the library objects directly."""
    sources, skip, overlay = schema._sources(base)
    out = {}
    for src in sources:
        if inspect.ismodule(src):
            out["iterations"] = src.ITERATIONS
            continue
        if dataclasses.is_dataclass(src):
            obj = src if not isinstance(src, type) else None
            pairs = [
                (f.name, getattr(obj, f.name) if obj else f.default)
                for f in dataclasses.fields(src)
            ]
        else:
            pairs = [
                (n, p.default)
                for n, p in inspect.signature(src).parameters.items()
                if p.default is not inspect.Parameter.empty
            ]
        for name, value in pairs:
            if name not in skip:
                key = (
                    schema.RENAMES.get(name, name)
                    if not base.startswith("task/")
                    else name
                )
                out[key] = _library_value(overlay.get(name, value))
    return out


@pytest.mark.parametrize("base", schema.BASES)
def test_base_files_hold_the_library_defaults_and_the_runner_keys(base):
    text = _load(schema.path(base))
    lib = _from_library(base)
    runner = schema.RUNNER_KEYS.get(base, {})
    assert set(text) == set(lib) | set(runner), base
    for key, value in lib.items():
        if key in runner:  # PI2's `updates`: the run's length, not the library's
            continue
        assert _same(text[key], value), f"{schema.path(base).name}: {key}"
    for key, value in runner.items():
        assert text[key] == value


def test_every_registered_algorithm_and_task_has_a_generated_base():
    from pijax.runner.registry import ALGORITHMS

    from pijax import envs

    assert set(schema.ALGO_BASES) == set(ALGORITHMS)
    assert set(schema.TASK_BASES) == set(envs.TASKS)
    assert set(schema.LEARNER_BASES) == set(pijax.LEARNERS)
    assert schema.stale() == [], "run: python -m pijax.runner.schema"


def _own(path, base_file: str) -> dict:
    raw = _load(path)
    defaults = raw.pop("defaults", None) or []
    assert defaults[:2] == [base_file, "_self_"], f"{path.name}: {defaults}"
    return raw


@pytest.mark.parametrize("algo", sorted(schema.ALGO_BASES))
def test_algorithm_files_state_only_deviations_each_with_its_reason(algo):
    base = schema.ALGO_BASES[algo]
    path = C / "algo" / f"{algo}.yaml"
    own = _own(path, f"_{base}")
    assert own.pop("name") == algo
    inherited = schema.node(base)
    for key, value in own.items():
        if key not in inherited:
            assert (algo, key) in OWN_KEYS, f"{path.name}: {key} is in no base"
            continue
        assert not _same(value, inherited[key]), f"{path.name} restates {key}"
        assert _commented(path, key), f"{path.name}: deviation {key} has no reason"


@pytest.mark.parametrize("task", schema.TASK_BASES)
def test_task_files_state_only_deviations_each_with_its_reason(task):
    path = C / "task" / f"{task}.yaml"
    own = _own(path, f"_{task}")
    assert own.pop("name") == task
    inherited = schema.node(f"task/{task}")
    for key, value in own.items():
        if key in TASK_RUNNER_KEYS:
            continue
        assert key in inherited, f"{path.name}: {key} is in no base"
        assert not _same(value, inherited[key]), f"{path.name} restates {key}"
        assert _commented(path, key), f"{path.name}: deviation {key} has no reason"


def _algo_of(stem: str) -> str:
    for algo in sorted(schema.ALGO_BASES, key=len, reverse=True):
        if stem.startswith(f"{algo}_") and stem[len(algo) + 1 :] in schema.TASK_BASES:
            return algo
    raise AssertionError(f"configs/tuned/{stem}.yaml names no algorithm and task")


@pytest.mark.parametrize("stem", sorted(p.stem for p in (C / "tuned").glob("*.yaml")))
def test_tuned_files_restate_nothing_they_override(stem):
    algo = _algo_of(stem)
    inherited = dict(schema.node(schema.ALGO_BASES[algo]))
    algo_file = _load(C / "algo" / f"{algo}.yaml")
    algo_file.pop("defaults")
    inherited.update(algo_file)
    tuned = _load(C / "tuned" / f"{stem}.yaml")
    if not tuned:  # tuning picked the inherited values: the file says so
        assert (
            "equal to the inherited default"
            in (C / "tuned" / f"{stem}.yaml").read_text()
        )
    for key, value in tuned.items():
        if key == "per_dof":  # the tuned table the interpolations read
            continue
        assert key in inherited, f"{stem}.yaml: unknown key {key}"
        assert not _same(value, inherited[key]), f"{stem}.yaml restates {key}"


def test_sweep_files_restate_no_root_key():
    root = _load(C / "config.yaml")
    for path in sorted((C / "sweep").glob("*.yaml")):
        for key, value in _load(path).items():
            if key in ("defaults", "hydra"):
                continue
            assert key in root, f"{path.name}: {key}"
            assert not _same(value, root[key]), f"{path.name} restates {key}"


def test_a_restatement_or_an_unexplained_deviation_fails_the_walk(
    tmp_path, monkeypatch
):
    """The walk's checks can fail: a copy of configs/ with a restated default,
    an uncommented deviation and a tuned value equal to the default."""
    import shutil

    copy = tmp_path / "configs"
    shutil.copytree(C, copy)
    globals_ = globals()
    monkeypatch.setitem(globals_, "C", copy)
    walk_algo = test_algorithm_files_state_only_deviations_each_with_its_reason
    with (copy / "algo" / "pibb.yaml").open("a") as f:
        f.write("h: 10.0\n")
    with pytest.raises(AssertionError, match="restates h"):
        walk_algo("pibb")
    with (copy / "algo" / "power.yaml").open("a") as f:
        f.write("\nn_best: 12\n")
    with pytest.raises(AssertionError, match="deviation n_best has no reason"):
        walk_algo("power")
    with (copy / "tuned" / "pibb_reach_1dof.yaml").open("a") as f:
        f.write("covar_lr: 1.0\n")
    with pytest.raises(AssertionError, match="restates covar_lr"):
        test_tuned_files_restate_nothing_they_override("pibb_reach_1dof")
    assert _same(10, 10.0) and not _same(True, 1) and not _same([1.0], [1.0, 2.0])
