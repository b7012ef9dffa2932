"""Shared input checks of the library's constructors and params builders.

Every check runs on NumPy / Python values before anything is traced or
compiled and raises one ``ValueError`` line that names the setting and its
valid range, so the runner (``runner/run.py``) can pass it on as is.
"""

from __future__ import annotations

import math
import numbers

import numpy as np


def as_array(name: str, value) -> np.ndarray:
    """``value`` as a float array; a ragged or non-numeric list is refused.

    Raises:
        ValueError: "``name`` must be a number or a list of numbers of one
            shape" (ragged nested lists, strings, booleans).
    """
    if _has_bool_or_text(value):
        raise ValueError(
            f"{name} must be a number or a list of numbers, got {_short(value)}"
        )
    try:
        return np.asarray(value, dtype=float)
    except (ValueError, TypeError):
        raise ValueError(
            f"{name} must be a number or a list of numbers of one shape (not a "
            f"ragged list), got {_short(value)}"
        ) from None


def _has_bool_or_text(value) -> bool:
    if isinstance(value, list | tuple):
        return any(_has_bool_or_text(v) for v in value)
    return isinstance(value, bool | str | bytes | type(None) | dict)


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def finite(name: str, value, *, low=None, low_open=False, high=None) -> np.ndarray:
    """``value`` as a float array whose entries are finite and in range.

    Args:
        name: the setting (for the message).
        low, high: bounds (``None``: none); ``low_open``: ``> low`` instead of
            ``>= low``.
    """
    arr = as_array(name, value)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {_short(value)}")
    bad = False
    if low is not None:
        bad |= bool(np.any(arr <= low) if low_open else np.any(arr < low))
    if high is not None:
        bad |= bool(np.any(arr > high))
    if bad:
        lo = "" if low is None else f"{'>' if low_open else '>='} {low:g}"
        hi = "" if high is None else f"<= {high:g}"
        rng = " and ".join(x for x in (lo, hi) if x)
        raise ValueError(f"{name} must be finite and {rng}, got {_short(value)}")
    return arr


def per_block(name: str, value, n_dof: int, n_basis: int) -> np.ndarray:
    """A per-block setting (exploration noise): a scalar, ``[D]`` (one per DOF
    or block) or ``[D, B]`` (per block and basis function).

    Raises:
        ValueError: any other shape, naming the valid ones for this task.
    """
    arr = as_array(name, value)
    if arr.shape not in ((), (n_dof,), (n_dof, n_basis)):
        raise ValueError(
            f"{name} must be a number, a list of {n_dof} (one per DOF) or a "
            f"{n_dof} x {n_basis} table (per DOF and basis function) for this "
            f"task, got shape {list(arr.shape)}"
        )
    return arr


def integer(name: str, value, *, low: int = 1, high: int | None = None) -> int:
    """``value`` as an ``int`` in ``[low, high]`` (no bools, no fractions)."""
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if not ok and isinstance(value, float) and math.isfinite(value):
        ok = value.is_integer()
    if ok:
        value = int(value)
        ok = value >= low and (high is None or value <= high)
    if not ok:
        rng = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise ValueError(f"{name} must be an integer {rng}, got {_short(value)}")
    return value


def horizon(value, name: str = "horizon") -> int:
    """A horizon (control steps): an integer >= 1."""
    return integer(name, value, low=1)


def vector(name: str, value, n: int, what: str = "DOF") -> np.ndarray:
    """A finite list of ``n`` numbers (one per ``what``)."""
    arr = finite(name, value)
    if arr.shape != (n,):
        raise ValueError(
            f"{name} must be a list of {n} numbers (one per {what}), got "
            f"{_short(value)}"
        )
    return arr


def noise(value, task=None, name: str = "noise") -> np.ndarray:
    """Exploration noise: numbers of one shape; with ``task`` (an episodic task
    with a ``spec``), of a shape :func:`per_block` allows for its DOF and basis."""
    if task is None:
        return as_array(name, value)
    spec = task.spec
    return per_block(name, value, spec.n_dof, spec.n_basis)


def settings(cls, given: dict, what: str) -> dict:
    """Check the keys and values of a settings dataclass before building it.

    Unknown keys are refused (listing the valid ones); each value must fit its
    field's default: a finite number for a float, an integer for an int
    (counts, ``n_*`` and ``nthread``, >= 1), a string for a string, ``None`` or
    a count for an optional count, a finite list of the default's length for
    a tuple.

    Args:
        cls: the dataclass; given: the keys to be passed; what: the task's
            name (for the messages).

    Returns:
        ``given`` with floats for float fields and tuples for list values.
    """
    import dataclasses

    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(given) - set(fields))
    if unknown:
        raise ValueError(
            f"unknown {what} setting {unknown[0]!r}; "
            f"valid keys: {', '.join(sorted(fields))}"
        )
    out = dict(given)
    for key, value in given.items():
        default = fields[key].default
        name = f"task.{key}"  # as the runner's config names it
        count = key.startswith("n_") or key == "nthread"
        if default is None and count:
            if value is not None:
                integer(name, value, low=1, high=2**31 - 1)
        elif isinstance(default, bool):
            if not isinstance(value, bool):
                raise ValueError(f"{name} must be true or false, got {_short(value)}")
        elif isinstance(default, int):
            integer(name, value, low=1 if count else -(2**31), high=2**31 - 1)
        elif isinstance(default, float):
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ValueError(f"{name} must be a number, got {_short(value)}")
            out[key] = float(finite(name, value))  # an int would reach jit as int32
        elif isinstance(default, str):
            if not isinstance(value, str):
                raise ValueError(f"{name} must be a string, got {_short(value)}")
        elif isinstance(default, tuple):
            out[key] = tuple(vector(name, value, len(default), "coordinate").tolist())
    return out


def cost_weights(control_weight, noise=(), **weights) -> None:
    """Cost weights of a control task: ``control_weight`` finite and > 0 (the
    control Hessian must be positive definite), every other weight finite and
    >= 0; the ``noise`` values (scale, additive) finite."""
    finite("control_weight", control_weight, low=0, low_open=True)
    for name, v in weights.items():
        finite(name, v, low=0)
    for name, v in dict(noise).items():
        finite(name, v)


def concrete(*values) -> bool:
    """Whether every value is a concrete number (not a JAX tracer).

    Params builders check their values only when this holds, so that they can
    be called inside ``jax.jit`` / ``jax.vmap`` (a sweep over a setting):
    traced values are passed through unchecked.
    """
    import jax

    leaves = jax.tree.leaves(values)
    return not any(isinstance(v, jax.core.Tracer) for v in leaves)


def _shape_text(shape) -> str:
    return "a scalar (shape [])" if tuple(shape) == () else f"shape {list(shape)}"


def shape(where: str, name: str, value, expected, meaning: str = "") -> None:
    """Refuse ``value`` unless its shape is ``expected`` (works on tracers).

    Args:
        where: the function that checks (``"DMPTask"``, ``"pi2 init"``).
        name: the argument; expected: the shape (a tuple).
        meaning: what the axes are, e.g. ``"[D, B] = DOF x basis functions"``.

    Raises:
        ValueError: "``where``: ``name`` must have shape [...] (meaning), got
            shape [...]".
    """
    actual = tuple(getattr(value, "shape", np.shape(value)))
    if actual != tuple(expected):
        note = f" ({meaning})" if meaning else ""
        raise ValueError(
            f"{where}: {name} must have shape {list(expected)}{note}, got "
            f"{_shape_text(actual)}"
        )
