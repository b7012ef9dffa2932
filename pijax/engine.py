"""The one run engine: independent learning runs, vmapped, chunked, resumable.

Every caller that runs an episodic learner over several seeds (the CLI runner,
the reproductions, the arm studies, the tuner and the benchmarks) goes through
:func:`run_batched`. The random keys of run ``r`` are a pure function of
``(seed, r)``, so a resumed or re-chunked run gives the same numbers::

    res = run_batched(learner, task, params, seed=0, runs=10, updates=1000)
    res.curve          # [runs, updates + 1] noiseless cost; column 0 is initial

Shapes: ``R`` runs, ``U`` updates, ``G`` grid points (``grid=True``: every
leaf of ``params`` has a leading ``[G]`` axis and every grid point sees the
same initial parameters and exploration keys: common random numbers).

Devices: the runs axis (or, on a grid, whichever of the grid and runs axes
splits over more devices) is sharded over ``devices`` (default
``jax.devices()``) with a :class:`jax.sharding.NamedSharding`; the params are
replicated. Runs are independent, so every device computes its own runs and
the numbers do not depend on the device count (``tests/test_engine.py``). The
axis is split over the largest device count that divides it (``runs=10`` on 4
devices uses 2). Where that is one device (``runs=1``, or a prime count of
runs), each update's roll-outs are split over all devices instead
(:func:`rollout_sharding`); their numbers then agree with one device's to
rounding (sums over roll-outs are reduced across devices).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from pijax.learner import Learner, make_run
from pijax.task import EpisodicTask, noiseless_cost


class RunState(NamedTuple):
    """Where a batch of runs stands (what a checkpoint holds).

    Attributes:
        state: the learner state, batched ``[R, ...]`` (``[G, R, ...]`` on a grid).
        done: updates completed.
        eval_costs: ``[R, done]`` (``[G, R, done]``) noiseless cost after each update.
        nan_rollouts: same shape, non-finite roll-outs per update.
        wall_time_s: seconds spent in updates so far.
    """

    state: Any
    done: int
    eval_costs: np.ndarray
    nan_rollouts: np.ndarray
    wall_time_s: float


class RunResult(NamedTuple):
    """The outcome of :func:`run_batched`.

    Attributes:
        theta0: ``[R, D, B]`` initial parameters of each run.
        initial_cost: ``[R]`` (``[G, R]``) noiseless cost of ``theta0``.
        final: the last :class:`RunState`.
        rollouts: ``[U + 1]`` new roll-outs drawn so far (the x axis).
    """

    theta0: np.ndarray
    initial_cost: np.ndarray
    final: RunState
    rollouts: np.ndarray

    @property
    def curve(self) -> np.ndarray:
        """``[R, U + 1]`` (``[G, R, U + 1]``): initial cost, then after each update."""
        return np.concatenate(
            [self.initial_cost[..., None], self.final.eval_costs], axis=-1
        )

    @property
    def theta(self) -> np.ndarray:
        """Final parameters ``[R, D, B]`` (``[G, R, D, B]``)."""
        return np.asarray(self.final.state.theta)


def run_keys(seed: int, runs: int) -> tuple[jax.Array, jax.Array]:
    """``(init_keys [R], learn_keys [R])`` of ``runs`` runs under ``seed``."""
    k_init, k_learn = jax.random.split(jax.random.PRNGKey(int(seed)))
    return jax.random.split(k_init, runs), jax.random.split(k_learn, runs)


def init_runs(
    learner: Learner, task: EpisodicTask, params, *, seed: int, runs: int, grid=False
):
    """Initial parameters, learner states and initial costs of ``runs`` runs.

    Returns:
        ``(theta0 [R, D, B], state, initial_cost)``, batched as in the module doc.
    """
    init_keys, learn_keys = run_keys(seed, runs)
    theta0 = jax.vmap(task.initial_theta)(init_keys)

    def init(p):
        return jax.vmap(learner.init, in_axes=(0, 0, None))(learn_keys, theta0, p)

    state = jax.vmap(init)(params) if grid else init(params)
    try:
        costs = _initial_costs(task)
    except TypeError:  # an unhashable task: no cache
        costs = _initial_costs.__wrapped__(task)
    initial = np.asarray(costs(theta0))
    if grid:
        n_grid = jax.tree_util.tree_leaves(params)[0].shape[0]
        initial = np.broadcast_to(initial, (n_grid, runs)).copy()
    return np.asarray(theta0), state, initial


@functools.lru_cache(maxsize=32)
def _initial_costs(task: EpisodicTask) -> Callable:
    """Jitted ``theta0 [R, D, B] -> [R]`` noiseless costs (cached per task)."""
    return jax.jit(jax.vmap(lambda th: noiseless_cost(task, th)))


def make_chunk_runner(
    learner: Learner, task: EpisodicTask, grid: bool = False, rollout_sharding=None
):
    """``length -> jitted (state, params) -> (state, StepInfo [.., length])``.

    Compiled once per chunk length; cached per ``(learner, task, grid,
    rollout_sharding)``, so repeated :func:`run_batched` calls with the same
    objects compile once.
    """
    try:
        return _cached_chunk_runner(learner, task, bool(grid), rollout_sharding)
    except TypeError:  # an unhashable task: no cache
        return _chunk_runner(learner, task, bool(grid), rollout_sharding)


@functools.lru_cache(maxsize=32)
def _cached_chunk_runner(learner, task, grid: bool, rollout_sharding):
    return _chunk_runner(learner, task, grid, rollout_sharding)


def _chunk_runner(learner: Learner, task: EpisodicTask, grid: bool, rollouts=None):
    compiled: dict[int, Callable] = {}

    def get(length: int):
        if length not in compiled:
            run = make_run(learner, task, length, rollouts)
            body = jax.vmap(run, in_axes=(0, None))
            if grid:
                body = jax.vmap(body, in_axes=(0, 0))
            compiled[length] = jax.jit(body)
        return compiled[length]

    return get


def device_shardings(
    devices, runs: int, n_grid: int | None = None
) -> tuple[NamedSharding, NamedSharding]:
    """``(batched, replicated)`` shardings of the run state and of the params.

    Args:
        devices: devices to use (``None``: ``jax.devices()``).
        runs: ``R``; n_grid: ``G`` on a grid (state leaves ``[G, R, ...]``).

    Returns:
        The sharding of the leaves with a leading runs (grid) axis, split
        over the largest number of ``devices`` that divides that axis, and a
        replicated sharding on the same devices.
    """
    devices = list(jax.devices() if devices is None else devices)
    if not devices:
        raise ValueError("devices must name at least one device")

    def split(n: int) -> int:
        return max(k for k in range(1, len(devices) + 1) if n % k == 0)

    axis, n = 0, split(runs)
    if n_grid is not None:
        axis, n = (0, split(n_grid)) if split(n_grid) > n else (1, n)
    mesh = Mesh(np.asarray(devices[:n]), ("batch",))
    spec = PartitionSpec(*([None] * axis + ["batch"]))
    return NamedSharding(mesh, spec), NamedSharding(mesh, PartitionSpec())


def rollout_sharding(devices, runs: int, n_grid: int | None = None):
    """The sharding of a leading roll-out axis over ``devices``, or ``None``.

    Used when the runs (and grid) axis cannot be split (e.g. ``runs=1``) and
    more than one device is given: then every update's roll-outs are split
    over all of them (an uneven count is padded by XLA).
    """
    devices = list(jax.devices() if devices is None else devices)
    batched, _ = device_shardings(devices, runs, n_grid)
    if len(devices) < 2 or len(batched.mesh.devices.flat) > 1:
        return None
    return NamedSharding(
        Mesh(np.asarray(devices), ("rollouts",)), PartitionSpec("rollouts")
    )


def run_batched(
    learner: Learner,
    task: EpisodicTask,
    params,
    *,
    seed: int,
    runs: int,
    updates: int,
    chunk: int | None = None,
    resume: RunState | None = None,
    on_chunk: Callable[[RunState], None] | None = None,
    grid: bool = False,
    devices=None,
) -> RunResult:
    """Run ``runs`` independent learning runs of ``updates`` updates each.

    Args:
        learner, task, params: as for :func:`pijax.learner.update`.
        seed: fixes every random draw.
        runs, updates: ``R`` and ``U``.
        chunk: updates per compiled call (default all); ``on_chunk`` is called
            after each chunk with the current :class:`RunState` (checkpoints,
            progress). Raising from it stops the run.
        resume: a :class:`RunState` to continue from (its ``state`` must come
            from the same settings; the caller checks that).
        grid: ``params`` carries a leading grid axis (see module doc).
        devices: devices to shard the runs (or roll-outs) over (default all;
            module doc).

    Returns:
        :class:`RunResult`.
    """
    if runs < 1 or updates < 1:
        raise ValueError(f"runs and updates must be >= 1, got {runs}, {updates}")
    chunk = updates if chunk is None else max(1, min(int(chunk), updates))
    theta0, state, initial = init_runs(
        learner, task, params, seed=seed, runs=runs, grid=grid
    )
    lead = initial.shape
    if resume is None:
        current = RunState(
            state, 0, np.zeros(lead + (0,)), np.zeros(lead + (0,), np.int64), 0.0
        )
    else:
        current = resume
    n_grid = lead[0] if grid else None
    batched, replicated = device_shardings(devices, runs, n_grid)
    rollouts = rollout_sharding(devices, runs, n_grid)
    if rollouts is not None:  # the state and params live on all its devices
        batched = replicated = NamedSharding(rollouts.mesh, PartitionSpec())
    current = current._replace(state=jax.device_put(current.state, batched))
    params = jax.device_put(params, replicated)
    runner = make_chunk_runner(learner, task, grid, rollouts)
    t0 = time.perf_counter() - current.wall_time_s
    while current.done < updates:
        length = min(chunk, updates - current.done)
        state, info = runner(length)(current.state, params)
        current = RunState(
            state=state,
            done=current.done + length,
            eval_costs=np.concatenate(
                [current.eval_costs, np.asarray(info.eval_cost)], axis=-1
            ),
            nan_rollouts=np.concatenate(
                [current.nan_rollouts, np.asarray(info.nan_rollouts)], axis=-1
            ),
            wall_time_s=time.perf_counter() - t0,
        )
        if on_chunk is not None:
            on_chunk(current)
    return RunResult(
        theta0=theta0,
        initial_cost=initial,
        final=current,
        rollouts=np.arange(updates + 1) * learner.n_new_rollouts,
    )


def stack_params(params_list) -> Any:
    """Stack a list of params pytrees into one with a leading grid axis."""
    return jax.tree.map(lambda *xs: jnp.stack(xs), *params_list)
