"""Optimal-control problems for the model-based solvers (thesis 2.3 and 8.2).

One notation everywhere in :mod:`pijax.trajopt`::

    dynamics(x, u, t, params) -> f: [n]      drift of dx = f dt + F dw (eq. 2.30),
                                             or x_next: [n] when ``discrete=True``
    cost(x, u, t, params) -> l: []           running cost rate l of eq. 2.29
    terminal_cost(x, params) -> h: []        terminal cost h(x_T)
    noise(x, u, t, params) -> F: [n, p]      diffusion; dw has covariance I dt

``t`` is the integer step index. Discretisation follows thesis 8.2:
``x_{k+1} = x_k + dt f(x_k, u_k) + sqrt(dt) F(x_k, u_k) xi_k`` with
``xi_k ~ N(0, I)`` and running cost ``dt * l``. A discrete step (one MJX
``mjx.step``) replaces ``x_k + dt f`` when ``discrete=True``. Trajectories are
``X: [T+1, n]`` and ``U: [T, m]``.
"""

from __future__ import annotations

import dataclasses
import weakref
from collections.abc import Callable
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from pijax import _validate


@dataclasses.dataclass(frozen=True, eq=False)
class Problem:
    """A finite-horizon stochastic optimal-control problem (static, hashable).

    Attributes:
        dynamics: ``dynamics(x, u, t, params)`` (see module docstring).
        cost: running cost rate ``cost(x, u, t, params) -> []``.
        terminal_cost: ``terminal_cost(x, params) -> []``.
        n_state: ``n``.
        n_control: ``m``.
        horizon: ``T`` control steps.
        dt: time step.
        noise: optional diffusion ``noise(x, u, t, params) -> [n, p]``.
        discrete: ``dynamics`` already returns the next state.
        lower: control lower bounds ``[m]`` (tuple of floats) or None.
        upper: control upper bounds ``[m]`` or None.
        native: optional :class:`NativeModel` for ``derivatives="native_fd"``.
    """

    dynamics: Callable
    cost: Callable
    terminal_cost: Callable
    n_state: int
    n_control: int
    horizon: int
    dt: float
    noise: Callable | None = None
    discrete: bool = False
    lower: tuple[float, ...] | None = None
    upper: tuple[float, ...] | None = None
    native: Any = None

    def __post_init__(self):
        _validate.horizon(self.horizon)
        _validate.integer("n_state", self.n_state, low=1)
        _validate.integer("n_control", self.n_control, low=1)
        _validate.finite("dt", self.dt, low=0, low_open=True)
        for name in ("lower", "upper"):
            b = getattr(self, name)
            if b is not None and len(b) != self.n_control:
                raise ValueError(
                    f"{name} has {len(b)} entries, expected {self.n_control}"
                )
        if (self.lower is None) != (self.upper is None):
            raise ValueError("give both lower and upper control bounds or neither")
        if self.lower is not None and np.any(np.asarray(self.lower) > self.upper):
            raise ValueError("lower control bound above upper bound")

    @property
    def bounded(self) -> bool:
        """Whether the controls have box bounds (``lower``/``upper`` given)."""
        return self.lower is not None

    def bounds(self, dtype) -> tuple[jax.Array, jax.Array]:
        """``(lower, upper)`` as arrays ``[m]`` (infinite when unbounded)."""
        if self.lower is None:
            inf = jnp.full((self.n_control,), jnp.inf, dtype)
            return -inf, inf
        return jnp.asarray(self.lower, dtype), jnp.asarray(self.upper, dtype)


@dataclasses.dataclass(frozen=True, eq=False)
class NativeModel:
    """A native MuJoCo model behind an MJX step, for finite differences on CPU.

    The state is ``x = [qpos, qvel, act]`` (so ``nq == nv`` is required).
    The live instances can be found by :attr:`digest`
    (:meth:`find`: a later process binds its host callbacks to a loaded
    executable by the models it has built, see :mod:`pijax._xla`).
    """

    model: Any  # mujoco.MjModel

    def __post_init__(self):
        _NATIVE_MODELS.add(self)

    @property
    def n_state(self) -> int:
        m = self.model
        return m.nq + m.nv + m.na

    @property
    def digest(self) -> str:
        """SHA-256 of the model's binary form (``mj_saveModel``, read afresh:
        an ``MjModel`` can be changed in place): equal for equal models, in
        any process."""
        import hashlib

        import mujoco

        buffer = np.zeros(mujoco.mj_sizeModel(self.model), np.uint8)
        mujoco.mj_saveModel(self.model, None, buffer)
        return hashlib.sha256(buffer.tobytes()).hexdigest()

    @staticmethod
    def find(digest: str):
        """A live :class:`NativeModel` whose :attr:`digest` is ``digest``, or None."""
        return next((n for n in list(_NATIVE_MODELS) if n.digest == digest), None)


_NATIVE_MODELS = weakref.WeakSet()  # every live NativeModel (NativeModel.find)


def step(problem: Problem, x, u, t, params):
    """Deterministic discrete step ``x_{k+1}`` (thesis 8.2, ``x + dt f``)."""
    if problem.discrete:
        return problem.dynamics(x, u, t, params)
    return x + problem.dt * problem.dynamics(x, u, t, params)


def noise_columns(problem: Problem, x, u, t, params):
    """Discrete noise columns ``c = sqrt(dt) F(x, u)``: ``[n, p]`` (thesis 8.2)."""
    return jnp.sqrt(problem.dt) * problem.noise(x, u, t, params)


def running_cost(problem: Problem, x, u, t, params):
    """``dt * l(x, u, t)`` (thesis eq. 8.2)."""
    return problem.dt * problem.cost(x, u, t, params)


def rollout(problem: Problem, x0, U, params):
    """Open-loop deterministic rollout.

    Args:
        x0: ``[n]``.
        U: ``[T, m]``.

    Returns:
        X: ``[T+1, n]``.
    """

    def body(x, tu):
        t, u = tu
        x_next = step(problem, x, u, t, params)
        return x_next, x_next

    ts = jnp.arange(U.shape[0])
    _, X = jax.lax.scan(body, x0, (ts, U))
    return jnp.concatenate([x0[None], X], axis=0)


def trajectory_cost(problem: Problem, X, U, params):
    """Deterministic cost ``h(x_T) + sum_k dt l(x_k, u_k)`` (eq. 2.29), ``[]``."""
    ts = jnp.arange(U.shape[0])
    run = jax.vmap(lambda x, u, t: running_cost(problem, x, u, t, params))
    return jnp.sum(run(X[:-1], U, ts)) + problem.terminal_cost(X[-1], params)
