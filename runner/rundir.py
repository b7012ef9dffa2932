"""One run dir, one process, nothing lost: the lock and the state of a run dir.

A run dir holds one run's results. Before a run writes anything there it
takes the folder's **lock**, ``.pijax.lock``: an OS file lock
(``fcntl.flock``) held for the run's life, with the holder's pid, host, start
time and command line written inside. A second process into the same folder
is refused with one line naming the holder (:class:`Busy`). The kernel drops a
``flock`` when its process dies, so the lock of a killed run is *stale* by
construction: the next run takes it over and says so on stderr (the file then
still names the dead holder). Locks on network file systems work as far as the
file system supports ``flock`` (NFS v4 does).

The **state** of a folder (:func:`check_state`) decides whether a run may use
it: a folder holding a finished run (``metrics.json``, ``result.npz`` or
``grid.json``) or an interrupted one (``checkpoint.npz``) is refused unless
the command says ``resume=true`` (the same configuration; checked against the
checkpoint or the finished run's recorded config) or ``overwrite=true`` (the
run first removes the files pijax writes, :data:`OWNED`). A path where one of
these files should be that is not a regular file is refused before the run.

Jobs of a multirun whose launcher runs them in other processes (joblib,
Slurm) find their folders locked by the sweep's own process: a holder that is
an ancestor of the current process, or that carries this job's sweep id
(:data:`SWEEP_ENV`), counts as this run.
"""

from __future__ import annotations

import datetime
import errno
import fcntl
import json
import os
import pathlib
import socket
import sys

from pijax.runner import io
from pijax.runner.policy_search import hashed_config

LOCK_NAME = ".pijax.lock"
# Set by the runner's process for a command's jobs (joblib / Slurm workers too).
SWEEP_ENV = "PIJAX_SWEEP_ID"
CHECKPOINT = "checkpoint.npz"
# Files that mean "a run finished here" (a grid writes grid.json and subfolders).
FINISHED = ("metrics.json", "result.npz", "grid.json")
# Everything pijax writes into a run dir (removed first by overwrite=true).
OWNED = (
    *FINISHED,
    CHECKPOINT,
    "learning_curve.png",
    "trajectory.png",
    "trajectories.png",
    "cost.png",
)

# Locks this process holds: resolved run dir -> open file descriptor.
_HELD: dict[pathlib.Path, int] = {}


class Busy(ValueError):
    """The run dir is locked by another live process."""


def _key(run_dir) -> pathlib.Path:
    return pathlib.Path(run_dir).resolve()


def _holder_text(info: dict | None) -> str:
    if not info:
        return "another process (no holder recorded)"
    return (
        f"pid {info.get('pid', '?')} on {info.get('host', '?')} "
        f"since {info.get('started', '?')}"
    )


def _read_info(fd: int) -> dict | None:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        text = os.read(fd, 65536).decode(errors="replace")
        info = json.loads(text) if text.strip() else None
        return info if isinstance(info, dict) else None
    except (OSError, ValueError):
        return None


def _ancestors() -> set[int]:
    """Process ids of this process's parents (Linux ``/proc``; else the parent)."""
    out, pid = set(), os.getpid()
    for _ in range(64):
        try:
            stat = pathlib.Path(f"/proc/{pid}/stat").read_text()
            pid = int(stat.rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            out.add(os.getppid())
            break
        if pid <= 1:
            break
        out.add(pid)
    return out


def _ours(info: dict | None) -> bool:
    """The holder is this process, one of its ancestors on this host, or the
    process of the sweep this job belongs to (:data:`SWEEP_ENV`: a launcher
    that runs jobs on other hosts passes the environment on)."""
    if not info:
        return False
    sweep = os.environ.get(SWEEP_ENV)
    if sweep and info.get("sweep") == sweep:
        return True
    if info.get("host") != socket.gethostname():
        return False
    pid = info.get("pid")
    return pid == os.getpid() or pid in _ancestors()


def holds(run_dir) -> bool:
    """Whether this process holds the lock of ``run_dir``."""
    return _key(run_dir) in _HELD


def probe(run_dir) -> None:
    """Refuse (:class:`Busy`) a run dir locked by another live process.

    Writes nothing: a folder without a lock file is free.
    """
    key = _key(run_dir)
    path = key / LOCK_NAME
    if key in _HELD or not path.is_file():
        return
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return  # removed meanwhile: free
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except OSError as e:
            if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise
            info = _read_info(fd)
            if not _ours(info):
                raise Busy(_busy_message(key, info)) from None
    finally:
        os.close(fd)


def _busy_message(key: pathlib.Path, info: dict | None) -> str:
    return (
        f"run dir {key} is in use by {_holder_text(info)}; wait for it to finish "
        "or choose another hydra.run.dir / hydra.sweep.dir"
    )


def acquire(run_dir) -> dict | None:
    """Take the lock of ``run_dir`` (created with its parents) for this process.

    Returns:
        The previous holder's record when a stale lock was taken over (its
        process is gone), else ``None``.

    Raises:
        Busy: another live process holds it.
    """
    key = _key(run_dir)
    if key in _HELD:
        return None
    key.mkdir(parents=True, exist_ok=True)
    path = key / LOCK_NAME
    for _ in range(20):  # the holder may unlink the file between open and flock
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            info = _read_info(fd)
            os.close(fd)
            if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise
            if _ours(info):
                return None  # the sweep's own process holds it for this job
            raise Busy(_busy_message(key, info)) from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if not same:
            os.close(fd)
            continue
        previous = _read_info(fd)
        me = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": datetime.datetime.now(datetime.UTC).isoformat(
                timespec="seconds"
            ),
            "argv": sys.argv,
            "sweep": os.environ.get(SWEEP_ENV, ""),
        }
        os.ftruncate(fd, 0)
        os.lseek(fd, 0, os.SEEK_SET)
        os.write(fd, json.dumps(me).encode())
        os.fsync(fd)
        _HELD[key] = fd
        return previous
    raise Busy(f"run dir {key}: its lock file keeps changing; try again")


def release(run_dir) -> None:
    """Drop the lock of ``run_dir`` (and its file) if this process holds it."""
    key = _key(run_dir)
    fd = _HELD.pop(key, None)
    if fd is None:
        return
    try:
        os.unlink(key / LOCK_NAME)
    except OSError:
        pass
    os.close(fd)


def release_all() -> None:
    for key in list(_HELD):
        release(key)


def take(run_dir) -> None:
    """:func:`acquire`, saying on stderr when a stale lock was taken over."""
    previous = acquire(run_dir)
    if previous and previous.get("pid") != os.getpid():
        print(
            f"pijax-run: note: took over the stale lock of {run_dir} left by "
            f"{_holder_text(previous)} (that process is gone)",
            file=sys.stderr,
        )


# --------------------------------------------------------------------- state


def _recorded_config(run_dir: pathlib.Path) -> dict | None:
    """The config a finished run recorded in its ``metrics.json`` (or ``None``)."""
    try:
        metrics = json.loads((run_dir / "metrics.json").read_text())
    except (OSError, ValueError):
        return None
    cfg = metrics.get("config") if isinstance(metrics, dict) else None
    return cfg if isinstance(cfg, dict) else None


def check_state(cfg: dict, run_dir) -> str:
    """Refuse a run dir whose contents this run would destroy (``ValueError``).

    Args:
        cfg: the job's resolved config (``resume``, ``overwrite``).
        run_dir: its folder (need not exist).

    Returns:
        ``"fresh"`` (nothing to lose), ``"resume"`` (a checkpoint to continue,
        vetted later by the family runner), ``"overwrite"`` (old results to be
        removed first) or ``"restart"`` (``resume=true`` without a checkpoint:
        the run starts afresh, see :func:`note_restart`).
    """
    run_dir = pathlib.Path(run_dir)
    resume, overwrite = bool(cfg.get("resume")), bool(cfg.get("overwrite"))
    if resume and overwrite:
        raise ValueError("resume=true and overwrite=true exclude each other; pick one")
    if not run_dir.is_dir():
        return "restart" if resume else "fresh"
    for name in OWNED:
        p = run_dir / name
        if (p.exists() or p.is_symlink()) and not p.is_file():
            raise ValueError(
                f"run dir {run_dir}: {name} is not a regular file; remove it or "
                "choose another hydra.run.dir"
            )
    finished = [n for n in FINISHED if (run_dir / n).is_file()]
    has_ckpt = (run_dir / CHECKPOINT).is_file()
    if not finished and not has_ckpt:
        return "restart" if resume else "fresh"
    if overwrite:
        return "overwrite"
    what = (
        f"a finished run ({finished[0]})"
        if finished
        else f"an interrupted run ({CHECKPOINT})"
    )
    if not resume:
        raise ValueError(
            f"run dir {run_dir} holds {what}; resume=true continues it (same "
            "config), overwrite=true replaces it, or choose another hydra.run.dir"
        )
    if has_ckpt:
        return "resume"  # the checkpoint's own config check follows
    old = _recorded_config(run_dir)
    if old is not None:
        diff = io.config_diff(hashed_config(old), io._plain(hashed_config(cfg)))
        if diff:
            raise ValueError(
                f"run dir {run_dir} holds a finished run of a different configuration"
                f" (differs in {'; '.join(diff[:4])}); overwrite=true replaces it, "
                "or choose another hydra.run.dir"
            )
    raise ValueError(
        f"run dir {run_dir} holds {what} and no {CHECKPOINT} to continue (only "
        "policy-search algorithms keep one); overwrite=true reruns it"
    )


def clear(run_dir) -> list[str]:
    """Remove the files pijax wrote into ``run_dir`` (``overwrite=true``)."""
    run_dir = pathlib.Path(run_dir)
    removed = []
    for name in OWNED:
        p = run_dir / name
        if p.is_file():
            p.unlink()
            removed.append(name)
    return removed


def note_restart(run_dir) -> None:
    print(
        f"pijax-run: note: resume=true but {run_dir} holds no {CHECKPOINT}; "
        "starting afresh",
        file=sys.stderr,
    )


def prepare(run_dir, state: str) -> None:
    """Act on a folder's state: remove the old results (``"overwrite"``), or
    say that ``resume=true`` starts afresh (``"restart"``)."""
    if state == "overwrite":
        clear(run_dir)
    elif state == "restart":
        note_restart(run_dir)


def open_run(cfg: dict, run_dir, act: bool = True) -> str:
    """Lock ``run_dir`` and prepare it for this job (once per process and folder).

    Takes the lock (:func:`take`), checks the state again under it
    (:func:`check_state`) and, with ``act``, acts on it (:func:`prepare`;
    the runner defers that until every job's folder is locked).

    Returns:
        The state; ``"held"`` when this process had prepared the folder already
        or its sweep's process did (a joblib worker).
    """
    key = _key(run_dir)
    if key in _HELD:
        return "held"
    take(run_dir)
    if key not in _HELD:
        return "held"  # an ancestor (the sweep's process) holds and prepared it
    try:
        state = check_state(cfg, run_dir)
    except ValueError:
        release(run_dir)
        raise
    if act:
        prepare(run_dir, state)
    return state


# --------------------------------------------------------------- sweep summary

SUMMARY = "sweep_summary.json"


def summary(sweep_dir) -> list[dict]:
    """The job entries of ``<sweep_dir>/sweep_summary.json`` (``[]`` if none)."""
    try:
        data = json.loads((pathlib.Path(sweep_dir) / SUMMARY).read_text())
    except (OSError, ValueError):
        return []
    jobs = data.get("jobs") if isinstance(data, dict) else None
    return [j for j in jobs or [] if isinstance(j, dict) and "dir" in j]


def record(sweep_dir, entry: dict) -> None:
    """Put ``entry`` (one job: ``dir``, ``status``, ``exit_code``, ...) into the
    sweep's summary, replacing the entry of the same folder; jobs of other
    processes (joblib workers) write one at a time under a short lock."""
    sweep_dir = pathlib.Path(sweep_dir)
    sweep_dir.mkdir(parents=True, exist_ok=True)
    entry = {
        **entry,
        "ended": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    fd = os.open(sweep_dir / f".{SUMMARY}.lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # held for a read and a rename: brief
        jobs = {j["dir"]: j for j in summary(sweep_dir)}
        jobs[entry["dir"]] = entry
        ordered = sorted(jobs.values(), key=lambda j: (j.get("sweep", ""), j["dir"]))
        io.write_json(sweep_dir / SUMMARY, {"jobs": ordered})
    finally:
        os.close(fd)
