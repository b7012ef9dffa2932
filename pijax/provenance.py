"""What produced a result: library versions, source commit, JAX devices, precision.

:func:`provenance` returns three keys for a metrics file (the runner adds them
to every ``metrics.json`` through ``pijax.runner.io.with_provenance``)::

    {
      "versions": {"pijax": "0.1.0", "pijax_commit": "9ab23fc...",
                   "pijax_dirty": False, "python": "3.11.7", "jax": "0.10.2",
                   "jaxlib": "0.10.2", "mujoco": "4.2.0", "mujoco-mjx": "4.2.0",
                   "numpy": "2.4.6", "brax": "0.14.2", "evosax": "0.3.2",
                   "hydra-core": "1.3.8", "optax": "0.2.9"},
      "devices": {"count": 1, "platform": "cpu", "kinds": ["cpu"]},
      "precision": "float32",
    }

Library versions are those of the installed distributions
(``importlib.metadata``; ``"not installed"`` where one is missing). The commit
is that of the git checkout pijax is imported from, read only where the
package's parent folder is the top of a git work tree (an editable install or
a run from the source); installed from a wheel, with no ``git`` on the PATH or
a folder git refuses to read, it is ``"unknown"`` and ``pijax_dirty`` is
``None``. ``pijax_dirty`` says whether tracked files differ from that commit
(as ``git describe --dirty``; untracked files do not count). The devices are
JAX's default backend's, the ones the runner's engine shards over
(``jax.devices()``).
"""

from __future__ import annotations

import functools
import os
import pathlib
import platform
import shutil
import subprocess
from importlib import metadata
from typing import Any

from pijax._version import __version__

# Distributions whose versions are recorded, in this order (after pijax).
LIBRARIES = (
    "jax",
    "jaxlib",
    "mujoco",
    "mujoco-mjx",
    "numpy",
    "brax",
    "evosax",
    "hydra-core",
    "optax",
)

UNKNOWN = "unknown"
NOT_INSTALLED = "not installed"


def _git(root: pathlib.Path, *args: str) -> str | None:
    """Output of ``git -C root args`` (stripped); ``None`` on any failure."""
    git = shutil.which("git")
    if git is None:
        return None
    # read only: no index lock taken (a commit may run beside us)
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0", LC_ALL="C")
    try:
        out = subprocess.run(
            [git, "-C", str(root), *args],
            capture_output=True,
            text=True,
            timeout=10,
            env=env,
            stdin=subprocess.DEVNULL,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def source_commit(package_dir: pathlib.Path | None = None) -> tuple[str, bool | None]:
    """``(commit, dirty)`` of the git work tree holding pijax's source.

    Args:
        package_dir: the ``pijax`` package folder (default: this module's).

    Returns:
        The full commit hash and whether tracked files differ from it, or
        ``("unknown", None)`` where the package's parent folder is not the top
        of a git work tree (a wheel in ``site-packages``, even one inside a
        repository's ``.venv``) or git cannot be run.
    """
    package_dir = pathlib.Path(package_dir or pathlib.Path(__file__).parent).resolve()
    root = package_dir.parent
    if not (root / ".git").exists():  # a folder, or a file in a linked worktree
        return UNKNOWN, None
    top = _git(root, "rev-parse", "--show-toplevel")
    if top is None or pathlib.Path(top).resolve() != root:
        return UNKNOWN, None
    commit = _git(root, "rev-parse", "--verify", "HEAD")
    if not commit:
        return UNKNOWN, None
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    return commit, (None if status is None else bool(status))


def _dist_version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return NOT_INSTALLED


@functools.lru_cache(maxsize=1)
def versions() -> dict[str, Any]:
    """pijax's version and commit, Python's and the key libraries' versions.

    Read once per process (the installed versions do not change under it).
    """
    commit, dirty = source_commit()
    out: dict[str, Any] = {
        "pijax": __version__,
        "pijax_commit": commit,
        "pijax_dirty": dirty,
        "python": platform.python_version(),
    }
    out.update({dist: _dist_version(dist) for dist in LIBRARIES})
    return out


def devices() -> dict[str, Any]:
    """The JAX devices computations run on: count, platform and each one's kind."""
    import jax

    devs = jax.devices()
    return {
        "count": len(devs),
        "platform": jax.default_backend(),
        "kinds": [str(d.device_kind) for d in devs],
    }


def current_precision() -> str:
    """``"float64"`` when JAX's x64 mode is on, else ``"float32"``."""
    import jax.numpy as jnp

    return jnp.dtype(jnp.result_type(float)).name


def provenance(precision: str | None = None) -> dict[str, Any]:
    """``{"versions": ..., "devices": ..., "precision": ...}`` (module docstring).

    Args:
        precision: recorded as given; ``None``: JAX's current default float
            (:func:`current_precision`).
    """
    return {
        "versions": dict(versions()),
        "devices": devices(),
        "precision": precision if precision is not None else current_precision(),
    }
