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
- :func:`lq_problem`, :func:`riccati`, :data:`ONE_D`: the linear-quadratic
  problem of the path-integral tests (``test_pi_control``, ``test_mppi``) and
  its exact discrete Riccati plan; :func:`discrete_riccati`, the recursion
  itself (also the solver tests' reference, ``test_trajopt_solver``).
"""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import jax.numpy as jnp
import numpy as np
from pijax.experiments.kit.configs import composed, load

from pijax.trajopt.problem import Problem

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
CLI = ("-m", "pijax.runner.run")
LQ_DT, LQ_T = 0.02, 50  # the LQ problem's step and horizon unless given

__all__ = [
    "CLI",
    "CONFIGS",
    "LQ_DT",
    "LQ_T",
    "ONE_D",
    "ROOT",
    "cli_env",
    "composed",
    "discrete_riccati",
    "load",
    "lq_problem",
    "riccati",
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


ONE_D = dict(A=[[0.5]], G=[[1.0]], Q=[[1.0]], R=[[1.0]], Qf=[[1.0]])


def lq_problem(A, G, Q, R, Qf, noise=None, bounds=None, horizon=LQ_T, dt=LQ_DT):
    """``dx/dt = A x + G u``, cost rate ``(x^T Q x + u^T R u) / 2``, terminal
    cost ``x^T Qf x / 2`` (``bounds``: ``(lower, upper)`` of the controls)."""
    A, G, Q, R, Qf = (jnp.asarray(v, float) for v in (A, G, Q, R, Qf))
    lower, upper = (None, None) if bounds is None else bounds
    return Problem(
        dynamics=lambda x, u, t, p: A @ x + G @ u,
        cost=lambda x, u, t, p: 0.5 * x @ Q @ x + 0.5 * u @ R @ u,
        terminal_cost=lambda x, p: 0.5 * x @ Qf @ x,
        n_state=A.shape[0],
        n_control=G.shape[1],
        horizon=horizon,
        dt=dt,
        noise=noise,
        lower=lower,
        upper=upper,
    )


def discrete_riccati(F, B, Q, R, Qf, horizon, extra_uu=None):
    """Finite-horizon Riccati recursion of ``x' = F x + B u`` with stage cost
    ``(x^T Q x + u^T R u) / 2`` and terminal cost ``x^T Qf x / 2``:
    ``(K, P)``, the gains ``K_t`` of ``u = -K_t x`` (``t = 0 .. T-1``) and the
    value Hessians ``P_t`` (``t = 0 .. T``, ``P_T = Qf``). ``extra_uu(P)`` is
    added to ``R + B^T P B`` (the control-dependent noise of iLQG)."""
    P, Ks, Ps = Qf, [], [Qf]
    for _ in range(horizon):
        Huu = R + B.T @ P @ B
        if extra_uu is not None:
            Huu = Huu + extra_uu(P)
        K = np.linalg.pinv(Huu) @ B.T @ P @ F
        P = Q + F.T @ P @ (F - B @ K)
        Ks.append(K)
        Ps.append(P)
    return Ks[::-1], Ps[::-1]


def riccati(A, G, Q, R, Qf, x0, R_drift=None, horizon=LQ_T, dt=LQ_DT):
    """Discrete Riccati over the plan: ``(U*: [T, m], X*: [T+1, n], K, P)``.

    ``R_drift`` replaces ``R`` as the cost of the drift (risk sensitivity)."""
    A, G, Q, R, Qf = (np.asarray(v, float) for v in (A, G, Q, R, Qf))
    Rd = R if R_drift is None else np.asarray(R_drift, float)
    F, B = np.eye(A.shape[0]) + A * dt, G * dt
    Ks, Ps = discrete_riccati(F, B, Q * dt, Rd * dt, Qf, horizon)
    X, U = [np.asarray(x0, float)], []
    for K in Ks:
        U.append(-K @ X[-1])
        X.append(F @ X[-1] + B @ U[-1])
    return np.array(U), np.array(X), Ks, Ps
