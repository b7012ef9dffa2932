"""Atomic result files, strict-JSON metrics and checkpoints that are never unpickled.

Every file is written to a temp file in the same folder
(``.<name>.p<pid>-<random>.tmp``, the writer's process id in the name) and
renamed over the target, so a killed run leaves either the old or the new
file, never half of one; :func:`clean_orphans` removes the temp files a kill
left behind, and only those: its own process's and those of processes that
are gone (a live writer's temp file is kept). Files get the permissions the
umask gives (``0o666 & ~umask``), like any file the user creates.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pathlib
import re
import tempfile
import zipfile
from typing import Any

import jax
import numpy as np

from pijax.provenance import provenance

# The temp-file names of _atomic_write: "." + target + ".p<pid>-" + random + ".tmp"
# (and, before the pid was part of it, "." + target + "." + random + ".tmp").
_TMP = re.compile(r"^\..+\.(?:p(?P<pid>\d+)-)?[A-Za-z0-9_]+\.tmp$")


def _umask() -> int:
    try:  # Linux: read it without changing it
        for line in pathlib.Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except OSError:  # pragma: no cover (not Linux)
        pass
    mask = os.umask(0o022)  # pragma: no cover
    os.umask(mask)  # pragma: no cover
    return mask  # pragma: no cover


def _atomic_write(path: pathlib.Path, write) -> None:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.p{os.getpid()}-", suffix=".tmp"
    )
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp's 0600 is not what users expect
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this host."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def clean_orphans(folder) -> list[pathlib.Path]:
    """Remove the temp files of interrupted atomic writes in ``folder``.

    Only provably stale ones: this process's own, those of a process that is
    gone, and old-style names without a pid (the caller holds the run dir's
    lock, :mod:`pijax.runner.rundir`, so no live pijax run writes them). A temp
    file of a live process is kept.

    Returns:
        The removed paths.
    """
    folder = pathlib.Path(folder)
    removed = []
    if folder.is_dir():
        for p in folder.iterdir():
            m = _TMP.match(p.name)
            if not (m and p.is_file()):
                continue
            pid = m.group("pid")
            if pid is not None and int(pid) != os.getpid() and _alive(int(pid)):
                continue
            p.unlink(missing_ok=True)
            removed.append(p)
    return removed


def _plain(obj: Any):
    """JSON-ready Python objects (lists, floats) of arrays and NumPy scalars."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray | jax.Array):
        return _plain(np.asarray(obj).tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def strict_json(obj: Any, path: str = "", found: dict | None = None):
    """Replace non-finite floats by ``None``, recording them in ``found``.

    Args:
        obj: plain data (see :func:`_plain`).
        path: where ``obj`` sits (``"learning_curve[3]"``), for ``found``.
        found: ``{path: "nan" | "inf" | "-inf"}`` filled in place.
    """
    found = {} if found is None else found
    if isinstance(obj, dict):
        return {
            k: strict_json(v, f"{path}.{k}" if path else k, found)
            for k, v in obj.items()
        }
    if isinstance(obj, list):
        return [strict_json(v, f"{path}[{i}]", found) for i, v in enumerate(obj)]
    if isinstance(obj, float) and not math.isfinite(obj):
        found[path] = str(obj)
        return None
    return obj


def write_json(path, data: dict) -> None:
    """Write ``data`` as strict JSON atomically.

    JSON has no NaN or infinity: such values are written as ``null`` and listed
    in a top-level ``"non_finite"`` object ``{"<key path>": "nan" | "inf" |
    "-inf"}`` (absent when every number is finite).
    """
    found: dict[str, str] = {}
    clean = strict_json(_plain(data), "", found)
    if found:
        clean["non_finite"] = found
    payload = json.dumps(clean, indent=2, allow_nan=False).encode()
    _atomic_write(path, lambda fh: fh.write(payload))


def with_provenance(metrics: dict, precision: str | None = None) -> dict:
    """Add ``versions``, ``devices`` and ``precision`` to ``metrics`` (in place).

    The keys of :func:`pijax.provenance.provenance` (library versions and the
    source commit, the JAX devices used, the float precision); a key that
    ``metrics`` already has is kept (trajopt's own ``precision``).

    Args:
        metrics: the dict to be written as ``metrics.json``.
        precision: ``"float32"`` / ``"float64"``; ``None``: ``metrics``'s own
            ``precision``, else JAX's current default float.

    Returns:
        ``metrics`` itself, so ``write_json(path, with_provenance(m))`` reads.
    """
    precision = precision if precision is not None else metrics.get("precision")
    for key, value in provenance(precision).items():
        metrics.setdefault(key, value)
    return metrics


def write_npz(path, **arrays) -> None:
    """Write arrays to ``.npz`` atomically."""
    _atomic_write(path, lambda fh: np.savez(fh, **arrays))


def config_hash(cfg: dict) -> str:
    """Stable hash of a resolved config (used to refuse resuming a different run)."""
    text = json.dumps(_plain(cfg), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def config_text(cfg: dict) -> str:
    """The resolved config as canonical JSON (stored in checkpoints)."""
    return json.dumps(_plain(cfg), sort_keys=True, default=str)


def config_diff(old: dict, new: dict, prefix: str = "") -> list[str]:
    """Dotted keys whose values differ between two configs (``"runs: 10 -> 2"``)."""
    out = []
    for k in sorted(set(old) | set(new)):
        key = f"{prefix}{k}"
        a, b = old.get(k, "<unset>"), new.get(k, "<unset>")
        if isinstance(a, dict) and isinstance(b, dict):
            out += config_diff(a, b, key + ".")
        elif a != b:
            out.append(f"{key}: {a} -> {b}")
    return out


def save_pytree(path, tree, **extra) -> None:
    """Checkpoint a pytree of arrays (plus extra arrays) atomically."""
    leaves = jax.tree_util.tree_leaves(tree)
    arrays = {f"leaf_{i:04d}": np.asarray(x) for i, x in enumerate(leaves)}
    arrays.update({f"extra_{k}": np.asarray(v) for k, v in extra.items()})
    write_npz(path, **arrays)


def _open_checkpoint(path):
    """``np.load`` without pickles; any unreadable file is one ``ValueError``."""
    path = pathlib.Path(path)
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        reason = "empty file" if path.stat().st_size == 0 else type(e).__name__
        raise ValueError(
            f"checkpoint {path} is not a readable pijax checkpoint ({reason}); "
            "remove it to start afresh"
        ) from None
    if not isinstance(data, np.lib.npyio.NpzFile) or "leaf_0000" not in data.files:
        raise ValueError(
            f"checkpoint {path} is not a pijax checkpoint (no saved state); "
            "remove it to start afresh"
        )
    return data


def load_extra(path) -> dict[str, np.ndarray]:
    """The extra arrays of a :func:`save_pytree` checkpoint.

    Every array is read (the state's too, then dropped), so a damaged member
    (a flipped byte fails its CRC) is found here, before anything is built.

    Raises:
        ValueError: one line naming the file when it is empty, truncated,
            random, damaged or not a pijax checkpoint.
    """
    with _open_checkpoint(path) as data:
        try:
            for k in data.files:
                data[k]
            return _extras(data)
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as e:
            raise ValueError(
                f"checkpoint {path} is damaged ({type(e).__name__}); "
                "remove it to start afresh"
            ) from None


def _extras(data) -> dict:
    """The ``extra_*`` arrays of an open checkpoint, without their prefix."""
    return {k[len("extra_") :]: data[k] for k in data.files if k.startswith("extra_")}


def load_pytree(path, like):
    """Load a :func:`save_pytree` checkpoint into the structure of ``like``.

    Raises:
        ValueError: one line naming the file for an unreadable, foreign or
            damaged file, or leaves of other shapes than ``like``'s.
    """
    leaves_like, treedef = jax.tree_util.tree_flatten(like)
    with _open_checkpoint(path) as data:
        try:
            leaves = [data[f"leaf_{i:04d}"] for i in range(len(leaves_like))]
            n_saved = sum(k.startswith("leaf_") for k in data.files)
            extra = _extras(data)
        except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as e:
            raise ValueError(
                f"checkpoint {path} is damaged or of another run ({type(e).__name__});"
                " remove it to start afresh"
            ) from None
    if n_saved != len(leaves_like):
        raise ValueError(
            f"checkpoint {path} holds {n_saved} arrays, this run needs "
            f"{len(leaves_like)}; remove it to start afresh"
        )
    for a, b in zip(leaves, leaves_like, strict=True):
        if a.shape != np.shape(b):
            raise ValueError(
                f"checkpoint {path}: leaf shape {a.shape} != expected "
                f"{np.shape(b)}; remove it to start afresh"
            )
    return jax.tree_util.tree_unflatten(
        treedef, [jax.numpy.asarray(x) for x in leaves]
    ), extra


def _jsonable(obj: Any):
    """Plain, strict-JSON data of ``obj`` (non-finite numbers become ``None``)."""
    return strict_json(_plain(obj))
