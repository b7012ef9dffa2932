"""Runner for the model-based family (ilqr, ilqg, ddp, sddp, fddp) on trajopt tasks.

``fddp`` also takes ``algo.init_states`` (:data:`INIT_STATES`): the initial
state trajectory of its multiple shooting.

``pijax.runner.run`` calls :func:`run` for algorithms of kind ``"trajopt"``; it
writes ``metrics.json`` (atomically), ``trajectories.png``, ``cost.png`` and
``result.npz`` into the run dir and returns the metrics.
"""

from __future__ import annotations

import logging
import pathlib
import time

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from pijax.envs import metrics as task_metrics
from pijax.runner.io import with_provenance, write_json, write_npz

import pijax  # noqa: F401  (sets XLA_FLAGS before any JAX computation)
import pijax._xla  # noqa: F401
from pijax import envs, runner
from pijax.trajopt import STATUS_NAMES, SolverConfig, make_solver, solver_params
from pijax.trajopt.solver import SHOOTING_VARIANTS

log = logging.getLogger("pijax")

_NUMBERS = ("mu_init", "mu_min", "mu_max", "mu_factor", "eig_lambda")
_NUMBERS += ("alphas", "accept_ratio", "tol_fun", "tol_grad")
_STATIC = ("derivatives", "box", "max_iterations", "eig_fix", "boxqp_iterations")
_STATIC += ("mjx_batch_size", "unroll", "line_search")


def float64(cfg: dict) -> bool:
    """Precision of a model-based solve: float64 when the root ``x64`` or the
    algorithm's ``x64`` (default true in ``configs/algo/``) says so."""
    return bool(cfg.get("x64", False) or (cfg.get("algo") or {}).get("x64", False))


# algo.init_states of fddp: where its initial state trajectory comes from
INIT_STATES = {
    "task": "the task's guess (TrajOptTask.state_guess), else the roll-out",
    "rollout": "the roll-out of the initial controls (single shooting's start)",
    "start": "the start state x0 at every node",
    "goal": "the goal state at every node",
}


def initial_states(cfg: dict, task, dtype):
    """The ``X0: [T+1, n]`` (or None: the roll-out) of ``algo.init_states``."""
    choice = cfg.get("init_states")
    if choice is None:
        return None
    T = task.problem.horizon
    if choice == "task":
        guess = getattr(task, "state_guess", None)
        return None if guess is None else jnp.asarray(guess, dtype)
    if choice == "start":
        return jnp.tile(jnp.asarray(task.x0, dtype), (T + 1, 1))
    if choice == "goal":
        return jnp.tile(jnp.asarray(task.goal, dtype), (T + 1, 1))
    return None  # rollout


def _check_init_states(cfg: dict) -> None:
    choice = cfg.get("init_states")
    if choice is None:
        return
    if choice not in INIT_STATES:
        raise ValueError(
            f"algo.init_states must be one of {', '.join(INIT_STATES)} (got {choice!r})"
        )
    if cfg["name"] not in SHOOTING_VARIANTS:
        raise ValueError(f"algo.init_states is a setting of algo=fddp only "
                         f"(algo={cfg['name']})")  # fmt: skip


def _xla_cache_events():
    """Start counting JAX's persistent-cache hits and misses; returns
    ``(counts, stop)``."""
    counts = {"xla_cache_hits": 0, "xla_cache_misses": 0}
    names = {
        "/jax/compilation_cache/cache_hits": "xla_cache_hits",
        "/jax/compilation_cache/cache_misses": "xla_cache_misses",
    }

    def listener(event, **kw):
        if event in names:
            counts[names[event]] += 1

    jax.monitoring.register_event_listener(listener)
    return counts, lambda: jax.monitoring.unregister_event_listener(listener)


def compiled_and_timed(fn, *args, key=None):
    """Compile ``fn`` ahead of time for ``args`` and call it once:
    ``(result, compile_and_first_call_s, first_call_s, info)``, one solve (a
    function without ``.lower``, not jitted, runs twice as :func:`timed`).

    With the compile cache on, the executable is saved in its folder and
    loaded by a second process (:func:`pijax._xla.compile_cached`): under
    ``key`` (a JSON-able description of everything the traced program depends
    on) skipping tracing, lowering and compiling (``native_fd`` 's MuJoCo
    callbacks made from their recorded recipes), else under the lowered
    program skipping compiling. ``info`` has the phases' seconds
    (``trace_s``, ``lower_s``, ``load_s``, ``compile_s`` where they ran,
    ``first_call_s``), ``executable`` (hit, written, ...), ``host_callbacks``
    / ``key_fallback`` (:func:`pijax._xla.compile_cached`) and JAX's
    persistent-cache hits and misses during compilation."""
    if not hasattr(fn, "lower"):
        out, first, second = timed(fn, *args)
        return out, first, second, {}
    folder = pijax._xla.cache_folder()
    counts, stop = _xla_cache_events()
    t0 = time.perf_counter()
    try:
        compiled, info = pijax._xla.compile_cached(fn, args, folder, key)
    finally:
        stop()
    info.update(counts)
    compile_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    out = jax.block_until_ready(compiled(*args))
    info["first_call_s"] = call_s = time.perf_counter() - t0
    return out, compile_s + call_s, call_s, info


def timed(fn, *args):
    """Call ``fn(*args)`` twice (the first compiles); returns
    ``(result, first_call_s, second_call_s)``."""
    t0 = time.perf_counter()
    jax.block_until_ready(fn(*args))
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn(*args))
    return out, first, time.perf_counter() - t0


def _source_digest() -> str:
    return pijax._xla.source_digest(pijax, envs, runner)


def settings(cfg: dict):
    """Forward an ``algo`` config to the library: ``(SolverConfig, SolverParams)``.

    The library validates (:class:`~pijax.trajopt.SolverConfig`,
    :func:`~pijax.trajopt.solver_params`); a missing or null key takes the
    library's default (``derivatives`` and ``box``: ``"auto"``, chosen for the
    task's problem by :meth:`~pijax.trajopt.SolverConfig.for_problem`).

    Raises:
        ValueError: one line naming the bad key and its valid range.
    """
    _check_init_states(cfg)
    static = {k: cfg[k] for k in _STATIC if cfg.get(k) is not None}
    config = SolverConfig(variant=cfg["name"], **static)
    numbers = {k: cfg[k] for k in _NUMBERS if cfg.get(k) is not None}
    return config, solver_params(**numbers)


def build(cfg: dict, task):
    """``(jitted solver, SolverParams)`` for a trajopt ``task``."""
    problem = getattr(task, "problem", None)
    if problem is None:
        raise ValueError(f"algorithm {cfg['name']!r} needs a trajopt task")
    config, params = settings(cfg)
    config = config.for_problem(problem)
    if config.box != "none" and not problem.bounded:
        raise ValueError(
            f"algo.box={config.box!r} needs a task with control bounds "
            "(this task has none: algo.box=none or algo.box=auto)"
        )
    return make_solver(problem, config), params


def _plain(cfg) -> dict:
    # lazy: omegaconf (0.17 s) only for a DictConfig (studies pass dicts)
    from omegaconf import DictConfig, OmegaConf

    if isinstance(cfg, DictConfig):
        cfg = OmegaConf.to_container(cfg, resolve=True)
    cfg = dict(cfg)
    cfg.pop("hydra", None)
    return cfg


def plot_trajectories(path, task, res) -> None:
    # lazy: plt imports matplotlib (0.3 s), only when a figure is drawn
    from pijax.runner.plots import plt, save_figure

    X, U = np.asarray(res.X), np.asarray(res.U)
    dt = task.problem.dt
    t = np.arange(X.shape[0]) * dt
    n, m = X.shape[1], U.shape[1]
    fig, axes = plt.subplots(n + m, 1, figsize=(6, 1.8 * (n + m)), sharex=True)
    for i in range(n):
        axes[i].plot(t, X[:, i])
        axes[i].axhline(task.goal[i], color="k", ls="--", lw=0.8)
        axes[i].set_ylabel(task.state_names[i])
    for j in range(m):
        ax = axes[n + j]
        ax.step(t[:-1], U[:, j], where="post", color="C1")
        if task.problem.bounded:
            for b in (task.problem.lower[j], task.problem.upper[j]):
                ax.axhline(b, color="r", ls=":", lw=0.8)
        ax.set_ylabel(task.control_names[j])
    axes[-1].set_xlabel("time [s]")
    save_figure(fig, path)


def plot_cost(path, history, title: str) -> None:
    # lazy: plt imports matplotlib (0.3 s), only when a figure is drawn
    from pijax.runner.plots import plt, save_figure

    fig, ax = plt.subplots(figsize=(6, 4))
    ax.semilogy(np.arange(len(history)), history, "o-", ms=3)
    ax.set_xlabel("iteration")
    ax.set_ylabel("cost")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    save_figure(fig, path)


def write_solution(out_dir, task, res, metrics, history=None, title="", **arrays):
    """A model-based run's files: ``result.npz`` (``res.X``, ``res.U`` and
    ``arrays``), ``trajectories.png``, ``cost.png`` (when ``history`` is
    given, titled ``title``) and ``metrics.json`` with provenance, last."""
    out_dir = pathlib.Path(out_dir)
    write_npz(
        out_dir / "result.npz", X=np.asarray(res.X), U=np.asarray(res.U), **arrays
    )
    plot_trajectories(out_dir / "trajectories.png", task, res)
    if history is not None:
        plot_cost(out_dir / "cost.png", history, title)
    write_json(out_dir / "metrics.json", with_provenance(metrics))


def run(cfg, out_dir) -> dict:
    """Solve the configured task once; write metrics and plots to ``out_dir``.

    Args:
        cfg: full resolved config (``DictConfig`` or dict) with ``task``,
            ``algo``, ``x64`` (float64 when it or ``algo.x64`` is true).
        out_dir: run directory.

    Returns:
        The metrics dict written to ``metrics.json``.
    """
    plain = _plain(cfg)
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if float64(plain):
        jax.config.update("jax_enable_x64", True)
    task_cfg, algo_cfg = dict(plain["task"]), dict(plain["algo"])
    task = envs.make_task(task_cfg["name"], **task_cfg)
    solver, sp = build(algo_cfg, task)
    resolved = settings(algo_cfg)[0].for_problem(task.problem)  # what "auto" chose
    dtype = jnp.result_type(float)
    x0 = jnp.asarray(task.x0, dtype)
    U0 = task.initial_controls(dtype)
    X0 = initial_states(algo_cfg, task, dtype)  # fddp's guess (None: roll-out)
    args = (x0, U0, task.params, sp) + (() if X0 is None else (X0,))

    # what the traced solver depends on: every setting, what "auto" chose,
    # the code and the models (pijax._xla.compile_cached adds versions,
    # devices). Only for the tasks of envs, whose code and models the digest
    # covers; a task registered from elsewhere is keyed by its lowered program
    key = None
    module = envs.get_task_entry(task_cfg["name"]).make.__module__
    if module == "pijax.envs" or module.startswith("pijax.envs."):
        key = {"config": plain, "resolved": str(resolved), "source": _source_digest()}
    res, compile_s, wall_s, phases = compiled_and_timed(solver, *args, key=key)

    iterations = int(res.iterations)
    history = np.asarray(res.cost_history)[: iterations + 1]
    status = int(res.status)
    metrics = {
        "task": task_cfg["name"],
        "algo": algo_cfg["name"],
        "final_cost": float(res.cost),
        "iterations": iterations,
        "converged": status == 0,
        "precision": jnp.dtype(dtype).name,
        "derivatives": resolved.derivatives,
        "box": resolved.box,
        "init_states": "rollout" if X0 is None else algo_cfg.get("init_states"),
        "status": STATUS_NAMES[status],
        "wall_time_s": wall_s,  # one solve (the compiled executable's first call)
        "compile_and_first_solve_s": compile_s,
        "compile_phases": phases,  # where compile_and_first_solve_s went
        "time_per_iteration_s": wall_s / max(iterations, 1),
        "final_mu": float(res.mu),
        # the stopping rule's numbers at the solution (pijax.trajopt.solver)
        "expected_reduction": float(res.expected_reduction),
        "max_abs_Qu": float(res.grad),
        "cost_history": history.tolist(),
        "task_metrics": task_metrics.for_solution(task, res, float(res.cost)),
        "config": plain,
    }
    title = f"{task_cfg['name']} / {algo_cfg['name']}"
    write_solution(out_dir, task, res, metrics, history, title, k=res.k, K=res.K)
    log.info(
        "%s / %s: cost %.6g after %d iterations (%s, %.3f s) -> %s",
        metrics["task"],
        metrics["algo"],
        metrics["final_cost"],
        iterations,
        metrics["status"],
        wall_s,
        out_dir,
    )
    return metrics
