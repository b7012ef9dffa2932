"""The config checker: every value against the type the library states for it.

Each config node comes from library objects (:mod:`pijax.runner.schema` names
them: ``algo`` from the algorithm's config dataclass and params builder,
``task`` from the task's constructor and settings dataclass); the root keys
are the runner's own, :class:`RootConfig`. A key's type is the annotation of
its parameter or field there (``typing.get_type_hints``), so the library
states each type once, next to its default; no type is inferred from a
default value. The rule, stricter than OmegaConf's typed nodes:

- a key must be a parameter of the node's library objects or one of the
  runner's keys (:data:`NODE_KEYS`, :data:`pijax.runner.schema.RUNNER_KEYS`);
- ``bool`` is ``true`` / ``false`` only (no ``1``, no ``off``), ``int`` is an
  integer below ``2**31`` in size (JAX holds counts as int32), ``float`` is any
  finite number (an integer is turned into a float, so ``task.alpha_z=25``
  reaches JAX as ``25.0``), ``str`` is a string;
- no value holds NaN or infinity anywhere (a library default of infinity is
  written ``null``, so such a key also takes ``null``);
- ``X | None`` is ``null`` or an ``X``; a union takes the first member that
  fits; ``Sequence[X]`` is a non-empty list of ``X``; ``tuple[X, Y]`` a list
  of exactly that many; ``np.ndarray`` a number or a non-empty nested list of
  numbers of any shape (the library checks the shape against the task);
  ``Mapping[str, X]`` a mapping of names to ``X``; ``Any`` anything;
- a ``task`` key that no annotation names is left to the task registry and
  the constructor (:func:`pijax.envs.check_task_keys`, the settings' own
  check), which refuse it naming the task's valid keys;
- a key the node needs cannot be removed (``~key``).

Ranges stay in the library's constructors and params builders (and in
:class:`RootConfig`'s ``__post_init__`` for the runner's keys): this module
checks types only.
"""

from __future__ import annotations

import collections.abc as cabc
import dataclasses
import math
import types
import typing
from typing import Any

import numpy as np
from pijax.runner import schema

INT32 = 2**31  # JAX's default integers: counts and sizes below this


@dataclasses.dataclass(frozen=True)
class Debug:
    """``debug.*``: testing aids."""

    stop_after: int | None = None  # stop after this many updates as if killed

    def __post_init__(self):
        if self.stop_after is not None and self.stop_after < 1:
            raise ValueError(f"debug.stop_after must be >= 1, got {self.stop_after}")


@dataclasses.dataclass(frozen=True)
class RootConfig:
    """The runner's root keys, their types and defaults (``configs/config.yaml``
    restates the defaults with comments; ``tests/test_check.py`` checks that
    they agree). ``updates`` has no default here: the root config takes the
    task's (``${task.updates}``)."""

    updates: int
    seed: int = 0
    runs: int = 10
    resume: bool = False
    overwrite: bool = False
    checkpoint_every: int = 50
    x64: bool = False
    progress: bool = True
    memory_limit_gb: float | None = None  # null: half the RAM
    compile_cache: str | None = "auto"  # auto, a folder, or null (pijax._xla)
    divergence_ratio: float = 1000.0
    debug: Debug = Debug()

    def __post_init__(self):
        if not 0 <= self.seed < INT32:
            raise ValueError(f"seed must be an integer in [0, 2**31), got {self.seed}")
        for key in ("runs", "updates", "checkpoint_every"):
            if getattr(self, key) < 1:
                raise ValueError(
                    f"{key} must be an integer >= 1, got {getattr(self, key)}"
                )
        limit = self.memory_limit_gb
        if limit is not None and not limit > 0:
            raise ValueError(
                f"memory_limit_gb must be null or a number > 0, got {limit}"
            )
        if not self.divergence_ratio > 1:
            raise ValueError(
                f"divergence_ratio must be > 1, got {self.divergence_ratio}"
            )


# Root keys checked by the feature that reads them (a ``+grid.<key>=[...]``
# vmapped sweep: pijax.runner.grid).
FREE_ROOT_KEYS = {"grid"}

# The runner's keys of every node beside the library's: the config name, a
# tuned file's table by task.dof that its values interpolate from
# (configs/tuned/*_viapoint_ndof.yaml), a task's run length (pijax.envs).
NODE_KEYS = {
    "algo": {"name": str, "per_dof": dict[str, dict[str, float | list[float]]]},
    "task": {"name": str, "updates": int},
}


# ------------------------------------------------------------ the key types


def unannotated(base: str) -> list[str]:
    """Settings of ``base``'s library objects that state no type."""
    return [
        f"{getattr(s.source, '__qualname__', type(s.source).__qualname__)}.{s.name}"
        for s in schema.base_settings(base)
        if s.annotation is None
    ]


def key_types(base: str) -> dict[str, object]:
    """``{config key: type}`` of base node ``base`` (``solver``,
    ``task/pendulum``...): the library's annotations, ``| None`` where the
    library's default is infinity (written ``null``), and the runner's keys of
    the family (:data:`pijax.runner.schema.RUNNER_TYPES`)."""
    out: dict[str, object] = {}
    for s in schema.base_settings(base):
        if s.annotation is None:
            raise TypeError(f"{s.name} of {s.source!r} has no type annotation")
        tp = s.annotation
        if isinstance(s.default, float) and math.isinf(s.default):
            tp = tp | None
        out[s.key] = tp
    runner = schema.RUNNER_TYPES.get(base)
    if runner is not None:
        out.update(typing.get_type_hints(runner))
    return out


def required(base: str) -> set[str]:
    """Keys a ``base`` node must hold: its generated defaults and the library's
    settings without a default (``lam``, ``noise``: its file gives them)."""
    keys = set(schema.node(base))
    keys |= {s.key for s in schema.base_settings(base) if schema.no_default(s.default)}
    return keys


# ------------------------------------------------------------ one value


def _describe(tp) -> str:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        parts = sorted(args, key=lambda a: a is type(None))
        return " or ".join(_describe(a) for a in parts)
    if tp is type(None):
        return "null"
    if tp is bool:
        return "true or false"
    if tp is int:
        return "an integer (below 2**31)"
    if tp is float:
        return "a number"
    if tp is str:
        return "a string"
    if tp is np.ndarray:
        return "a list of numbers of any shape"
    if origin is tuple and args and args[-1] is not Ellipsis:
        return f"a list of {len(args)} {_plural(args[0])}"
    if origin in (tuple, list, cabc.Sequence):
        return f"a list of {_plural(args[0] if args else Any)}"
    if origin in (dict, cabc.Mapping):
        return f"a mapping of names to {_plural(args[1] if args else Any)}"
    if dataclasses.is_dataclass(tp):
        keys = ", ".join(f.name for f in dataclasses.fields(tp))
        return f"a mapping with the keys {keys}"
    return "any value"


def _plural(tp) -> str:
    one = _describe(tp)
    words = {"a number": "numbers", "an integer (below 2**31)": "integers"}
    words |= {"a string": "strings", "true or false": "true/false values"}
    if one in words:
        return words[one]
    if one.startswith("a list of "):
        return "lists of " + one.removeprefix("a list of ")
    return f"({one}) values"


def _number(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


# What each scalar type accepts (a float also takes an integer, as a float).
_SCALARS = {
    bool: lambda v: isinstance(v, bool),
    int: lambda v: _number(v) and isinstance(v, int) and abs(v) < INT32,
    float: _number,
    str: lambda v: isinstance(v, str),
    type(None): lambda v: v is None,
}


class _Mismatch(Exception):
    """``value`` is not of the type (the caller names the key)."""


def _convert(value, tp, key: str):
    """``value`` as type ``tp``; :class:`_Mismatch` if it is not one."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any or tp is object:
        return value
    if origin in (typing.Union, types.UnionType):
        for member in args:
            try:
                return _convert(value, member, key)
            except _Mismatch:
                continue
        raise _Mismatch
    if tp is np.ndarray:
        if isinstance(value, list) and value:
            return [_convert(v, float | np.ndarray, key) for v in value]
        raise _Mismatch
    if tp in _SCALARS:
        if not _SCALARS[tp](value):
            raise _Mismatch
        return float(value) if tp is float else value
    if origin in (tuple, list, cabc.Sequence):
        if not isinstance(value, list) or not value:
            raise _Mismatch
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise _Mismatch
            return [_convert(v, a, key) for v, a in zip(value, args, strict=True)]
        item = args[0] if args else Any
        return [_convert(v, item, key) for v in value]
    if origin in (dict, cabc.Mapping):
        if not isinstance(value, dict):
            raise _Mismatch
        key_tp, item = args if args else (str, Any)
        for k in value:
            _convert(k, key_tp, key)
        return {k: check_value(f"{key}.{k}", v, item) for k, v in value.items()}
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise _Mismatch
        needed = {f.name for f in dataclasses.fields(tp)}
        return check_node(key, value, typing.get_type_hints(tp), needed)
    raise TypeError(f"{key}: the checker does not know the type {tp!r}")


def _non_finite(value) -> bool:
    if isinstance(value, list):
        return any(_non_finite(v) for v in value)
    if isinstance(value, dict):
        return any(_non_finite(v) for v in value.values())
    return isinstance(value, float) and not math.isfinite(value)


def check_value(key: str, value, tp):
    """``value`` as type ``tp`` (integers turned into floats where ``tp`` says
    float), else ``ValueError``: one line naming ``key`` and what it must be."""
    if _non_finite(value):
        raise ValueError(f"{key} must be finite, got {value!r}")
    try:
        return _convert(value, tp, key)
    except _Mismatch:
        raise ValueError(f"{key} must be {_describe(tp)}, got {value!r}") from None


def check_node(
    prefix: str, node: dict, types_: dict, needed: set[str], keep_unknown=False
) -> dict:
    """Every key of ``node`` against ``types_``; ``needed`` keys must be there.

    ``prefix`` names the node in messages (``algo``, ``task``; ``""``: root);
    ``keep_unknown``: keys ``types_`` does not name are passed on as they are
    (a task's: its registry and constructor refuse them), else refused."""
    for key in sorted(needed):
        if key not in node:
            name = f"{prefix}.{key}" if prefix else key
            raise ValueError(
                f"{name} cannot be removed (~{name}): the run needs it; set it instead"
            )
    out = {}
    for key, value in node.items():
        name = f"{prefix}.{key}" if prefix else key
        if key not in types_ and keep_unknown:
            out[key] = value
            continue
        if key not in types_:
            shown = name if prefix else repr(name)
            raise ValueError(
                f"unknown key {shown}; valid keys: {', '.join(sorted(types_))}"
            )
        out[key] = check_value(name, value, types_[key])
    return out


def check_root(cfg: dict) -> dict:
    """The root keys (types, then :class:`RootConfig`'s ranges)."""
    hints = typing.get_type_hints(RootConfig)
    root = {k: v for k, v in cfg.items() if k not in ("task", "algo", *FREE_ROOT_KEYS)}
    root = check_node("", root, hints, {f.name for f in dataclasses.fields(RootConfig)})
    RootConfig(**{**root, "debug": Debug(**root["debug"])})
    return root


def group_types(group: str, base: str) -> tuple[dict, set[str]]:
    """``(key types, needed keys)`` of the ``task`` or ``algo`` node on ``base``."""
    own = NODE_KEYS[group]
    return {**key_types(base), **own}, required(base) | {"name"}
