"""What several test files need, in one place (``from helpers import ...``).

pytest puts ``tests/`` on ``sys.path`` (no ``__init__.py`` here, the default
``prepend`` import mode), so a test file imports this module as ``helpers``.

- :data:`ROOT`: the repository root; :data:`CONFIGS`: its ``configs/``.
- :func:`cli_env`: the environment of a child process (the parent's, with the
  repository on ``PYTHONPATH`` for a source tree that was not installed).
- :func:`run_cli`: ``python -m pijax.runner.run <args>`` in a child process,
  its output captured, bounded by a timeout (a hang fails the test).
- :func:`run_python`: ``python -c <code>`` the same way.
- :func:`composed`, :func:`load`: the resolved ``pijax-run`` config as plain
  dicts, through the studies' kit (:mod:`pijax.experiments.kit.configs`).
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

from pijax.experiments.kit.configs import composed, load

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
CLI = ("-m", "pijax.runner.run")

__all__ = [
    "CLI",
    "CONFIGS",
    "ROOT",
    "cli_env",
    "composed",
    "load",
    "run_cli",
    "run_python",
]


def cli_env(unset=(), **extra: str) -> dict[str, str]:
    """``os.environ`` less the names in ``unset``, with ``PYTHONPATH`` led by
    :data:`ROOT`, plus ``extra`` (a ``PYTHONPATH`` in it goes before ROOT)."""
    first = extra.pop("PYTHONPATH", None)
    parts = (first, str(ROOT), os.environ.get("PYTHONPATH"))
    base = {k: v for k, v in os.environ.items() if k not in unset}
    return dict(base, PYTHONPATH=os.pathsep.join(p for p in parts if p), **extra)


def _run(argv, cwd, timeout, env, unset, umask):
    old = os.umask(umask) if umask is not None else None  # the child inherits it
    try:
        return subprocess.run(
            [sys.executable, *argv],
            cwd=cwd,
            env=cli_env(unset, **(env or {})),
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    finally:
        if old is not None:
            os.umask(old)


def run_cli(
    *args: str,
    cwd,
    timeout: float = 300,
    env=None,
    unset=(),
    umask: int | None = None,
) -> subprocess.CompletedProcess:
    """``pijax-run <args>`` (as ``python -m pijax.runner.run``) in folder ``cwd``.

    Args:
        args: Hydra overrides and flags.
        cwd: the working folder (Hydra's ``outputs/`` go there).
        timeout: seconds before ``subprocess.TimeoutExpired``.
        env: variables added to :func:`cli_env`.
        unset: names of the parent's variables the child does not get.
        umask: the child's umask (``None``: the parent's).
    """
    return _run([*CLI, *args], cwd, timeout, env, unset, umask)


def run_python(
    code: str, *argv: str, cwd=ROOT, timeout: float = 300, env=None, unset=()
) -> subprocess.CompletedProcess:
    """``python -c <code> <argv>`` in folder ``cwd`` (see :func:`run_cli`)."""
    return _run(["-c", code, *argv], cwd, timeout, env, unset, None)
