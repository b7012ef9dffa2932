"""The config checker reads the library's annotations (issue 32).

:mod:`pijax.runner.check` takes each key's type from the annotation of the
library parameter or field the key's base node is generated from
(:mod:`pijax.runner.schema`); the root keys' from
:class:`pijax.runner.check.RootConfig`. These tests show that a changed
annotation changes what is accepted, that every setting the schema reads has
one, and the rule where OmegaConf's typed nodes are looser (bool vs int,
int32, finiteness, unions, list lengths). Nothing is compiled.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np
import pytest
from helpers import CONFIGS, composed
from omegaconf import OmegaConf
from pijax.runner import check, schema
from pijax.runner.run import check_config

import pijax.pi2


@pytest.mark.parametrize("base", schema.BASES)
def test_every_setting_the_schema_reads_has_a_type(base):
    assert check.unannotated(base) == []
    types = check.key_types(base)
    assert set(schema.node(base)) <= set(types)  # every generated key is typed


def test_a_new_unannotated_setting_is_found(monkeypatch):
    monkeypatch.delitem(pijax.pi2.pi2_params.__annotations__, "h")
    assert check.unannotated("pi2") == ["pi2_params.h"]
    with pytest.raises(TypeError, match="h of .* has no type annotation"):
        check.key_types("pi2")


def test_a_changed_library_annotation_changes_what_is_accepted(monkeypatch):
    cfg = composed(["task=reach_1dof", "algo.h=2.5"])
    assert check_config(cfg)["algo"]["h"] == 2.5
    as_int = composed(["task=reach_1dof", "algo.h=3"])
    h = check_config(as_int)["algo"]["h"]
    assert h == 3.0 and isinstance(h, float)  # float: an int becomes a float
    monkeypatch.setitem(pijax.pi2.pi2_params.__annotations__, "h", "int")
    with pytest.raises(ValueError, match=r"algo\.h must be an integer .* got 2\.5"):
        check_config(cfg)
    assert isinstance(check_config(as_int)["algo"]["h"], int)


def test_types_are_strict_where_omegaconf_is_loose():
    v = check.check_value
    assert v("k", True, bool) is True
    for bad, tp in [
        ("off", bool),
        (1, bool),  # an int is not a bool
        (True, int),  # a bool is not an int
        (2**31, int),  # JAX's int32
        (-(2**31), int),
        (1.0, int),
        ("1", float),  # no coercion of strings
        (1, str),  # nor of numbers to strings
        ([], Sequence[float]),  # an empty list is no vector
        ([1.0], tuple[float, float]),
        ([1.0, 2.0, 3.0], tuple[float, float]),
        ({"a": "x"}, Mapping[str, float]),
        ([[1.0]], float | Sequence[float]),
        ([], np.ndarray),
        ([1.0, "a"], np.ndarray),
    ]:
        with pytest.raises(ValueError, match=r"k(\.a)? must be"):
            v("k", bad, tp)
    for bad in (math.nan, math.inf, [1.0, -math.inf], {"a": [math.nan]}):
        with pytest.raises(ValueError, match="k must be finite"):
            v("k", bad, float | Sequence[float] | Mapping[str, Sequence[float]])
    assert v("k", 2**31 - 1, int) == 2**31 - 1
    assert v("k", [1, 2.5], tuple[float, float]) == [1.0, 2.5]
    union = float | Sequence[float] | Sequence[Sequence[float]]
    assert v("k", 3, union) == 3.0
    assert v("k", [[1, 2], [3]], union) == [[1.0, 2.0], [3.0]]  # ragged: library
    assert v("k", [[[1]]], np.ndarray) == [[[1.0]]]  # any shape: the library's
    assert v("k", None, int | None) is None
    assert v("k", {"tip": [0, 1, 2]}, Mapping[str, tuple[float, float, float]]) == {
        "tip": [0.0, 1.0, 2.0]
    }


def test_messages_name_the_key_and_the_type():
    with pytest.raises(ValueError) as e:
        check.check_value("task.via", [0.5, "abc"], tuple[float, float])
    assert str(e.value) == "task.via must be a list of 2 numbers, got [0.5, 'abc']"
    with pytest.raises(ValueError) as e:
        check.check_value("algo.gamma", "x", float | None)
    assert str(e.value) == "algo.gamma must be a number or null, got 'x'"


def test_a_library_default_of_infinity_takes_null():
    # pi_control_params(gamma=inf) and covar_params(upper_absolute=inf)
    assert check.key_types("pi_control")["gamma"] == float | None
    assert check.key_types("pibb")["upper_absolute"] == float | None
    assert check.key_types("pi2")["h"] is float


def test_root_defaults_are_the_dataclass_defaults():
    """configs/config.yaml restates RootConfig's defaults: they must agree."""
    text = OmegaConf.to_container(OmegaConf.load(CONFIGS / "config.yaml"))
    root = {k: v for k, v in text.items() if k not in ("defaults", "hydra")}
    fields = {f.name: f for f in dataclasses.fields(check.RootConfig)}
    assert set(root) == set(fields)
    assert root["updates"] == "${task.updates}"  # the task's run length
    for name, f in fields.items():
        if f.default is dataclasses.MISSING:
            continue
        if dataclasses.is_dataclass(f.default):
            assert root[name] == dataclasses.asdict(f.default), name
        else:
            assert root[name] == f.default and type(root[name]) is type(f.default)


@pytest.mark.parametrize(
    "change,match",
    [
        ({"runs": 0}, "runs must be an integer >= 1"),
        ({"seed": 2**31}, r"seed must be an integer in \[0, 2\*\*31\)"),
        ({"memory_limit_gb": 0.0}, "memory_limit_gb must be null or a number > 0"),
        ({"divergence_ratio": 1.0}, "divergence_ratio must be > 1"),
    ],
)
def test_root_ranges_are_checked_by_the_dataclass(change, match):
    check.RootConfig(updates=5)
    with pytest.raises(ValueError, match=match):
        check.RootConfig(**{"updates": 5, **change})
    with pytest.raises(ValueError, match="debug.stop_after must be >= 1"):
        check.Debug(stop_after=0)


def test_needed_keys_cannot_be_removed_and_unknown_ones_are_refused():
    with pytest.raises(ValueError, match=r"algo\.lam cannot be removed"):
        check_config(composed(["task=pendulum", "algo=pi_control", "~algo.lam"]))
    with pytest.raises(ValueError, match=r"checkpoint_every cannot be removed"):
        check_config(composed(["~checkpoint_every"]))
    with pytest.raises(ValueError, match=r"unknown key algo\.foo; valid keys: "):
        check_config(composed(["+algo.foo=1"]))
    with pytest.raises(ValueError, match=r"unknown key task\.foo; valid keys: "):
        check_config(composed(["+task.foo=1"]))  # the task registry's refusal
