"""The pijax experiment runner (Hydra app).

Usage::

    pijax-run task=viapoint_ndof task.dof=10 algo=pi2 runs=10 updates=300 seed=0
    python -m pijax.runner.run task=reach_1dof algo=pi2 hydra.run.dir=out/reach
    pijax-run -m task.dof=2,10,50          # a sweep (Hydra multirun)

Results go to Hydra's run dir (``outputs/<task>/<algo>/<overrides>`` unless
``hydra.run.dir=`` says otherwise; a multirun's jobs to
``<sweep dir>/<task>/<algo>/<overrides>``): ``metrics.json``, plots,
``result.npz`` and ``checkpoint.npz`` (for ``resume=true``). The runner knows
only the task and algorithm interfaces; registries map config names to them.

This module is the Hydra entry only: the command line, its jobs, their locks
and exit codes. A job's checked objects are built by :mod:`pijax.runner.job`
(which :mod:`pijax.runner.grid` imports too; neither imports this module).

Every job of a command is checked before Hydra writes anything (its
``.hydra/`` folder, its log, the run dir itself): config keys and types
against the config files, the library's own settings (by building the task and
the algorithm, which compiles nothing), the memory estimate, the run dir (not
locked by another process, no result this run would destroy:
:mod:`pijax.runner.rundir`), the job folders of a multirun (all different) and
a checkpoint to resume. A rejected command writes nothing and exits with
:data:`EXIT_BAD_INPUT` after one line on stderr. Then every job's folder is
locked (:func:`_claim`) before Hydra writes into it. Exit codes: 0 success,
:data:`EXIT_BAD_INPUT` (2), :data:`EXIT_INTERRUPTED` (3),
:data:`EXIT_DIVERGED` (4), :data:`EXIT_ALL_NAN` (5); a multirun's is the
largest of its jobs' (1 for a job that raised), each recorded in
``<sweep dir>/sweep_summary.json`` while the other jobs still run.
"""

from __future__ import annotations

import atexit
import datetime
import logging
import math
import os
import pathlib
import re
import sys

import hydra  # noqa: E402
import jax
from hydra import compose, initialize_config_dir
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra._internal.utils import get_args_parser
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf, open_dict  # noqa: E402
from pijax.runner import grid, io, policy_search, rundir, trajopt
from pijax.runner.check import FREE_ROOT_KEYS  # noqa: F401  (for callers of run)
from pijax.runner.job import (  # the checked objects; names kept for callers of run
    CONFIGS,
    EXIT_ALL_NAN,
    EXIT_BAD_INPUT,
    EXIT_DIVERGED,
    EXIT_INTERRUPTED,
    _one_line,
    _plain,
    _set_precision,
    build,
    check_config,  # noqa: F401
    check_out_dir,  # noqa: F401
    check_run_dir,
    validate_job,
)
from pijax.runner.policy_search import Interrupted
from pijax.runner.registry import ALGORITHMS, get_algorithm
from pijax.runner.schema import group_file as _group_file  # noqa: F401  (tests)

import pijax  # first: sets XLA_FLAGS before any JAX computation
from pijax import envs

log = logging.getLogger("pijax")
logging.getLogger("jax._src.xla_bridge").setLevel(
    logging.WARNING
)  # no TPU/GPU probing noise

# Status of each finished job of this process, for the exit code.
_STATUSES: list[str] = []
# Jobs already validated (and built) before Hydra started, by resolved config.
_BUILT: dict[str, tuple] = {}


def _job_overrides(args, config_name: str, extra: list[str]):
    """The override lists of the jobs this command will run (Hydra's expansion),
    and the composed config of a single run without sweep syntax (composed
    here already, so not composed twice), else ``None``."""
    parser = OverridesParser.create()
    parsed = parser.parse_overrides(args.overrides)
    for o in parsed:  # unknown names: the registries' one-line message
        key = o.get_key_element()
        if key in ("task", "algo") and not o.is_sweep_override():
            _check_choice(key, o.value())
        elif key in ("task", "algo") and o.is_discrete_sweep():
            for v in o.sweep_string_iterator():
                _check_choice(key, v)
    fixed = [o.input_line for o in parsed if not o.is_sweep_override()]
    base = compose(config_name, overrides=extra + fixed, return_hydra_config=True)
    multirun = args.multirun or base.hydra.mode == RunMode.MULTIRUN
    if not multirun:
        same = fixed == list(args.overrides)  # a sweep's syntax: Hydra refuses it
        return False, [list(args.overrides)], base if same else None
    params = OmegaConf.select(base, "hydra.sweeper.params") or {}
    lines = [f"{k}={v}" for k, v in params.items()] + list(args.overrides)
    jobs = BasicSweeper.split_arguments(parser.parse_overrides(lines), None)[0]
    return True, jobs, None


def _check_choice(group: str, name) -> None:
    names = envs.TASKS if group == "task" else ALGORITHMS
    have = sorted(n for n in names if (CONFIGS / group / f"{n}.yaml").is_file())
    if str(name) not in have:
        label = "tasks" if group == "task" else "algorithms"
        raise ValueError(f"unknown {group} {name!r}; valid {label}: {', '.join(have)}")


def _config_source(args) -> tuple[pathlib.Path, list[str]]:
    """The primary config folder and extra overrides of ``--config-path`` /
    ``--config-dir`` (relative paths: to this file's folder and to the working
    directory, as Hydra takes them)."""
    primary = CONFIGS
    if args.config_path:
        primary = pathlib.Path(args.config_path)
        if not primary.is_absolute():
            primary = pathlib.Path(__file__).resolve().parent / primary
    extra = []
    if args.config_dir:
        extra = [f"hydra.searchpath=[file://{pathlib.Path(args.config_dir).resolve()}]"]
    if not primary.is_dir():
        raise ValueError(f"--config-path {primary} is not a directory")
    return primary.resolve(), extra


_NOT_DELETABLE = re.compile(r"Could not delete from config\. '([^']+)' does not exist")
_MISSING_REF = re.compile(r"Interpolation key '([^']+)' not found")
# the root config's `${algo}_${task}` (the tuned file) without one of the groups
_MISSING_GROUP = re.compile(r"interpolation '\$\{algo\}_\$\{task\}'.*keys: (\w+)")


def _explain(e: BaseException) -> str:
    """:func:`_one_line`, with Hydra's and OmegaConf's messages about removed
    keys (``~key``) said in the runner's words (the key, what to do)."""
    text = _one_line(e)
    if m := _NOT_DELETABLE.search(text):
        key = m.group(1)
        return (
            f"{key} cannot be removed (~{key}): only keys with a value can, and "
            "the run needs every key of its config; set it instead"
        )
    if m := _MISSING_GROUP.search(text):
        group = {"task": "algo", "algo": "task"}.get(m.group(1), "task")
        return f"{group} cannot be removed (~{group}): choose one ({group}=<name>)"
    if m := _MISSING_REF.search(text):
        key = m.group(1)
        return (
            f"{key} cannot be removed (~{key}): other settings refer to it "
            f"({text}); set it instead"
        )
    return text


def _check_collisions(jobs: list[tuple[pathlib.Path, dict, list[str]]]) -> None:
    """Refuse a multirun whose jobs would share a folder."""
    seen: dict[pathlib.Path, int] = {}
    for num, (out, _, overrides) in enumerate(jobs):
        key = out.resolve()
        if key in seen:
            first = " ".join(jobs[seen[key]][2]) or "(no overrides)"
            raise ValueError(
                f"jobs #{seen[key]} ({first}) and #{num} ({' '.join(overrides)}) "
                "would write to the same "
                f"folder {out}; hydra.sweep.subdir must differ for every job (keep "
                "${hydra:job.override_dirname} in it, and the swept keys out of "
                "hydra.job.config.override_dirname.exclude_keys)"
            )
        seen[key] = num


# Jobs of this command as preflight saw them: (run dir, plain config, overrides).
_JOBS: list[tuple[pathlib.Path, dict, list[str]]] = []
_MULTIRUN = [False, None]  # [is a multirun, its sweep dir]


def preflight(argv: list[str]) -> int:
    """Validate every job of the command line ``argv`` before Hydra starts.

    Every entry path: the repository's configs, ``--config-path`` /
    ``--config-dir``, ``+grid.*`` sweeps and multiruns (whose job folders must
    all differ). Any exception raised while checking (a ``ValueError`` of the
    library, a ``KeyError`` / ``TypeError`` of a constructor, an error of a
    host callback) is a refusal.

    Returns:
        0 when every job is fine (or the command is not a run, e.g. ``--help``),
        else :data:`EXIT_BAD_INPUT` after one line on stderr.
    """
    _JOBS.clear()
    args = get_args_parser().parse_args(argv)
    if args.help or args.hydra_help or args.cfg or args.info or args.shell_completion:
        return 0
    config_name = args.config_name or "config"

    x64 = bool(jax.config.jax_enable_x64)  # restored: each job sets its own
    try:
        # a mismatched MuJoCo / MJX pair breaks every MJX path deep inside
        # mjx.put_model: refuse it here, naming both versions and the fix
        pijax.check_mujoco_versions()
        primary, extra = _config_source(args)
        with initialize_config_dir(str(primary), version_base=None, job_name="run"):
            multirun, jobs, composed = _job_overrides(args, config_name, extra)
            for num, overrides in enumerate(jobs):
                cfg = composed
                if cfg is None:
                    cfg = compose(
                        config_name,
                        overrides=extra + overrides,
                        return_hydra_config=True,
                    )
                with open_dict(cfg.hydra.job):
                    cfg.hydra.job.num, cfg.hydra.job.id = num, f"job{num}"
                HydraConfig.instance().set_config(cfg)
                if multirun:
                    sweep = pathlib.Path(str(cfg.hydra.sweep.dir))
                    out = sweep / str(cfg.hydra.sweep.subdir)
                    _MULTIRUN[:] = [True, sweep]
                else:
                    out = pathlib.Path(str(cfg.hydra.run.dir))
                    _MULTIRUN[:] = [False, None]
                plain = _plain(cfg)
                _JOBS.append((out, plain, list(overrides)))
                if plain.get("grid"):  # every point, before Hydra writes the run dir
                    check_run_dir(plain, out)
                    _set_precision(plain)
                    grid.prepare(cfg)
                    continue
                choices = OmegaConf.to_container(cfg.hydra.runtime.choices)
                built = validate_job(plain, out, choices)
                _BUILT[_key(plain)] = built
            _check_collisions(_JOBS)
    except Exception as e:  # noqa: BLE001 - every failure of a check is bad input
        print(f"pijax-run: error: {_explain(e)}", file=sys.stderr)
        _BUILT.clear()
        _JOBS.clear()
        return EXIT_BAD_INPUT
    finally:
        jax.config.update("jax_enable_x64", x64)
    return 0


def _key(plain: dict) -> str:
    """Cache key of a validated job. The process id is part of it: a launcher
    that runs jobs in other processes (joblib) pickles ``_BUILT`` along with
    ``__main__``, and arrays unpickled there before its precision is set would
    have the wrong dtype, so other processes build their jobs again."""
    return f"{os.getpid()}:{io.config_text(plain)}"


# ------------------------------------------------------------------- running


def run(cfg: DictConfig, built=None) -> dict:
    """Run one experiment from a composed config; returns its metrics.

    ``built`` is the output of :func:`build` when the caller validated already.
    """
    out_dir = pathlib.Path(hydra.core.hydra_config.HydraConfig.get().runtime.output_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    io.clean_orphans(out_dir)
    plain = _plain(cfg)
    family, task, obj, params = built if built is not None else build(plain)
    if family == "policy_search":
        metrics = policy_search.run(plain, out_dir, task, obj, params)
        log.info(
            "%s / %s: final cost %.6g +- %.3g over %d runs (%.1f s) -> %s",
            plain["task"]["name"],
            plain["algo"]["name"],
            metrics["final_cost_mean"],
            metrics["final_cost_std"],
            metrics["runs"],
            metrics["wall_time_s"],
            out_dir,
        )
        return metrics

    custom = get_algorithm(plain["algo"]["name"]).run
    return (custom or trajopt.run)(cfg, out_dir)


def status_of(metrics: dict) -> str:
    """``"ok"``, ``"diverged"`` or ``"all_nan"`` of a finished job's metrics."""
    status = metrics.get("status")
    if status in ("all_nan", "diverged"):
        return status
    final = metrics.get("final_cost", metrics.get("final_cost_mean"))
    if isinstance(final, float) and not math.isfinite(final):
        return "diverged"
    return "ok"


def _report(status: str, metrics: dict, out_dir) -> None:
    if status == "all_nan":
        print(
            f"pijax-run: {metrics.get('all_nan_runs', '?')} of "
            f"{metrics.get('runs', 1)} runs had no valid roll-out (every cost NaN "
            f"or infinite; nothing learned); results in {out_dir}",
            file=sys.stderr,
        )
    elif status == "diverged":
        print(
            f"pijax-run: diverged: {metrics.get('diverged_runs', 1)} of "
            f"{metrics.get('runs', 1)} runs end with a non-finite cost or more than "
            f"{metrics.get('divergence_ratio', 'divergence_ratio')} x the initial "
            f"cost; results in {out_dir}",
            file=sys.stderr,
        )


# exit code of each status a job can end with
_CODE_OF = {
    "ok": 0,
    "refused": EXIT_BAD_INPUT,
    "interrupted": EXIT_INTERRUPTED,
    "diverged": EXIT_DIVERGED,
    "all_nan": EXIT_ALL_NAN,
    "failed": 1,
}


def _run_job(cfg: DictConfig, out_dir) -> tuple[str, str]:
    """Lock, check and run one job; ``(status, one-line message)``.

    Bad input and interruptions are statuses (printed by the caller); an
    unexpected exception propagates.
    """
    plain = _plain(cfg)
    _set_precision(plain)  # before any array is made (joblib workers build here)
    try:  # bad input fails here, before any compilation, with a one-line message
        rundir.open_run(plain, out_dir)
        if plain.get("grid"):  # +grid.algo.noise=[..]: one vmapped call (grid.py)
            grid.main(cfg)
            return "ok", ""
        built = _BUILT.pop(_key(plain), None)
        if built is None:  # not seen by preflight (e.g. a joblib worker)
            choices = OmegaConf.to_container(
                hydra.core.hydra_config.HydraConfig.get().runtime.choices
            )
            built = validate_job(plain, out_dir, choices)
        metrics = run(cfg, built)
    except ValueError as e:
        return "refused", f"error: {_one_line(e)}"
    except OSError as e:
        return "refused", f"error: cannot write results: {_one_line(e)}"
    except Interrupted as e:
        return "interrupted", f"{e}; resume=true continues"
    status = status_of(metrics)
    _report(status, metrics, out_dir)
    return status, ""


@hydra.main(version_base=None, config_path="../configs", config_name="config")
def _hydra_main(cfg: DictConfig):
    hc = hydra.core.hydra_config.HydraConfig.get()
    out_dir = hc.runtime.output_dir
    multirun = hc.mode == RunMode.MULTIRUN
    try:
        status, message = _run_job(cfg, out_dir)
    except KeyboardInterrupt:
        ckpt = pathlib.Path(out_dir) / policy_search.CHECKPOINT
        message = (
            f"interrupted; resume=true continues from {ckpt}"
            if ckpt.exists()
            else "interrupted"
        )
        if multirun:
            _record(hc, out_dir, "interrupted", message)
        print(f"pijax-run: {message}", file=sys.stderr)
        sys.exit(EXIT_INTERRUPTED)  # Ctrl-C stops a sweep too
    except Exception as e:
        if not multirun:
            raise
        log.exception("job failed")  # the traceback goes to the job's log
        status, message = "failed", f"error: job failed: {_one_line(e)}"
    finally:
        if multirun:
            rundir.release(out_dir)  # the next job of a sweep may be another process
    if message:
        print(f"pijax-run: {message}", file=sys.stderr)
    if multirun:
        _record(hc, out_dir, status, message)
    elif status in ("refused", "interrupted"):
        sys.exit(_CODE_OF[status])
    _STATUSES.append(status)


def _record(hc, out_dir, status: str, message: str) -> None:
    """This job's line in the sweep's summary (:func:`pijax.runner.rundir.record`)."""
    rundir.record(
        pathlib.Path(str(hc.sweep.dir)),
        {
            "sweep": os.environ.get(rundir.SWEEP_ENV, ""),
            "job": int(hc.job.num),
            "overrides": list(hc.overrides.task),
            "dir": str(pathlib.Path(out_dir).resolve()),
            "status": status,
            "exit_code": _CODE_OF[status],
            "message": message,
        },
    )


def exit_code(statuses) -> int:
    """The exit code of a command whose jobs ended with ``statuses``: 0 when all
    are ``"ok"``, else the largest of their codes."""
    return max((_CODE_OF[s] for s in statuses), default=0)


def _claim(jobs) -> None:
    """Lock and prepare every job's folder before Hydra writes into any
    (:func:`pijax.runner.rundir.open_run`); ``ValueError`` if one is taken."""
    created, states = [], []
    try:  # every folder locked and checked before any is changed
        for out, plain, _ in jobs:
            created += [d for d in (out, *out.parents) if not d.exists()]
            states.append(rundir.open_run(plain, out, act=False))
    except ValueError:
        rundir.release_all()
        for d in created:  # deepest first: a refusal leaves nothing behind
            try:
                d.rmdir()
            except OSError:
                pass
        raise
    for (out, _, _), state in zip(jobs, states, strict=True):
        rundir.prepare(out, state)


def _sweep_code(sweep_id: str) -> int:
    """The exit code of a finished multirun, from its summary; one line on
    stderr when some job did not succeed."""
    sweep_dir = _MULTIRUN[1]
    entries = {
        e["dir"]: e for e in rundir.summary(sweep_dir) if e.get("sweep") == sweep_id
    }
    codes = []
    for out, _, _ in _JOBS:
        entry = entries.get(str(out.resolve()))
        codes.append(1 if entry is None else int(entry["exit_code"]))
    bad = sum(c != 0 for c in codes)
    if bad:
        print(
            f"pijax-run: {bad} of {len(codes)} jobs did not succeed; see "
            f"{pathlib.Path(sweep_dir) / rundir.SUMMARY}",
            file=sys.stderr,
        )
    return max(codes, default=0)


def main() -> None:
    """Console-script entry point (``pijax-run``)."""
    code = preflight(sys.argv[1:])
    if code:
        sys.exit(code)
    sweep_id = f"{os.getpid()}@{datetime.datetime.now(datetime.UTC).isoformat()}"
    os.environ[rundir.SWEEP_ENV] = sweep_id  # before the locks, which record it
    atexit.register(rundir.release_all)
    try:
        _claim(_JOBS)
    except ValueError as e:
        print(f"pijax-run: error: {_one_line(e)}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
    _STATUSES.clear()
    _hydra_main()
    if _MULTIRUN[0] and _JOBS:
        sys.exit(_sweep_code(sweep_id))
    sys.exit(exit_code(_STATUSES))


if __name__ == "__main__":
    main()
