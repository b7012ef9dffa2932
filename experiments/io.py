"""Atomic result files and checkpoints."""

from __future__ import annotations

import hashlib
import json
import os
import pathlib
import tempfile
from typing import Any

import jax
import numpy as np


def _atomic_write(path: pathlib.Path, write) -> None:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _jsonable(obj: Any):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray | jax.Array):
        return _jsonable(np.asarray(obj).tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return str(obj)  # JSON has no NaN / inf
    return obj


def write_json(path, data: dict) -> None:
    """Write ``data`` as JSON atomically (temp file in the same folder + rename)."""
    payload = json.dumps(_jsonable(data), indent=2, sort_keys=False).encode()
    _atomic_write(path, lambda fh: fh.write(payload))


def write_npz(path, **arrays) -> None:
    """Write arrays to ``.npz`` atomically."""
    _atomic_write(path, lambda fh: np.savez(fh, **arrays))


def config_hash(cfg: dict) -> str:
    """Stable hash of a resolved config (used to refuse resuming a different run)."""
    text = json.dumps(_jsonable(cfg), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def save_pytree(path, tree, **extra) -> None:
    """Checkpoint a pytree of arrays (plus extra arrays) atomically."""
    leaves = jax.tree_util.tree_leaves(tree)
    arrays = {f"leaf_{i:04d}": np.asarray(x) for i, x in enumerate(leaves)}
    arrays.update({f"extra_{k}": np.asarray(v) for k, v in extra.items()})
    write_npz(path, **arrays)


def load_pytree(path, like):
    """Load a :func:`save_pytree` checkpoint into the structure of ``like``."""
    with np.load(path, allow_pickle=False) as data:
        leaves_like, treedef = jax.tree_util.tree_flatten(like)
        leaves = [data[f"leaf_{i:04d}"] for i in range(len(leaves_like))]
        for a, b in zip(leaves, leaves_like, strict=True):
            if a.shape != np.shape(b):
                raise ValueError(
                    f"checkpoint leaf shape {a.shape} != expected {np.shape(b)}"
                )
        extra = {
            k[len("extra_") :]: data[k] for k in data.files if k.startswith("extra_")
        }
    return jax.tree_util.tree_unflatten(
        treedef, [jax.numpy.asarray(x) for x in leaves]
    ), extra
