"""The one place where pijax sets XLA flags.

jaxlib's default CPU fusion emitters make MJX pathologically slow on kinematic
chains (a 7-link chain ran ~60x slower here; see
``benchmarks/xla_fusion_flag.py``). XLA reads ``XLA_FLAGS`` when its backend
starts (at the first computation, not at ``import jax``), so setting it when
pijax is imported is enough as long as no JAX computation ran before. A user
who already set ``XLA_FLAGS`` keeps exactly what they set.
"""

from __future__ import annotations

import os

CPU_FUSION_FLAG = "--xla_cpu_use_fusion_emitters=false"


def configure_xla() -> bool:
    """Set ``XLA_FLAGS`` to disable CPU fusion emitters unless the user set it.

    Returns:
        True if pijax set the flag, False if ``XLA_FLAGS`` was already present.
    """
    if "XLA_FLAGS" in os.environ:
        return False
    os.environ["XLA_FLAGS"] = CPU_FUSION_FLAG
    return True


FLAG_SET_BY_PIJAX = configure_xla()


def default_cache_dir():
    """pijax's folder for JAX's persistent compilation cache:
    ``$XDG_CACHE_HOME/pijax/jax``, or ``~/.cache/pijax/jax`` where
    ``XDG_CACHE_HOME`` is unset (the XDG base-directory rule)."""
    import pathlib

    base = os.environ.get("XDG_CACHE_HOME") or pathlib.Path.home() / ".cache"
    return pathlib.Path(base) / "pijax" / "jax"


# Thresholds of JAX's persistent cache as pijax sets them. JAX's own minimum
# compile time is 1 s; a solver's first call is one large compilation and
# several small ones (start controls, conversions) of 0.01-0.5 s each. Reading
# an entry back costs a few milliseconds, so an entry pays for itself well
# below 1 s; under 0.05 s the disk writes cost about what they save. No size
# floor (0 would let JAX pick one for the filesystem; -1 disables that).
MIN_COMPILE_TIME_S = 0.05
MIN_ENTRY_SIZE_BYTES = -1


def enable_compilation_cache(path=None, min_compile_time_s: float = MIN_COMPILE_TIME_S):
    """Turn on JAX's persistent compilation cache in ``path`` (None:
    :func:`default_cache_dir`), so that a second process compiling the same
    computation (the same program, shapes, flags and JAX version) loads the
    executable from disk instead of compiling it again.

    Every computation that compiled in at least ``min_compile_time_s`` is
    written (:data:`MIN_COMPILE_TIME_S`, any size). Executables that call back
    into Python (``jax.pure_callback``: the ``native_fd`` derivatives) are never
    written: JAX keeps their callbacks out of the cache. The folder is not
    pruned (JAX's size limit needs the ``filelock`` package); delete it to
    reclaim the space. Safe to call after computations ran: the cache is
    re-initialised for ``path``.

    Returns:
        The cache folder (a ``pathlib.Path``, created).

    Raises:
        ValueError: ``path`` cannot be created or written, or
            ``min_compile_time_s`` is negative.
    """
    import pathlib

    import jax
    from jax.experimental.compilation_cache import compilation_cache

    if not min_compile_time_s >= 0:
        raise ValueError(
            f"min_compile_time_s must be a number >= 0 (got {min_compile_time_s!r})"
        )
    folder = pathlib.Path(default_cache_dir() if path is None else path).expanduser()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ValueError(
            f"compile_cache folder {folder} cannot be created: {e}"
        ) from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ValueError(f"compile_cache folder {folder} is not writable")
    jax.config.update("jax_enable_compilation_cache", True)
    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", min_compile_time_s)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", MIN_ENTRY_SIZE_BYTES)
    compilation_cache.reset_cache()  # re-read the folder at the next compile
    return folder


def disable_compilation_cache() -> None:
    """Turn JAX's persistent compilation cache off (for this process)."""
    import jax
    from jax.experimental.compilation_cache import compilation_cache

    jax.config.update("jax_enable_compilation_cache", False)
    compilation_cache.reset_cache()


def compilation_cache(setting="auto"):
    """The runner's one setting (``compile_cache`` in ``configs/config.yaml``):
    ``"auto"`` (:func:`default_cache_dir`), a folder, or None (off).

    Returns:
        The cache folder, or None when off.

    Raises:
        ValueError: one line naming ``compile_cache`` and its valid values.
    """
    if setting is None:
        disable_compilation_cache()
        return None
    if not isinstance(setting, str) or not setting:
        raise ValueError(
            f"compile_cache must be auto, a folder or null (got {setting!r})"
        )
    return enable_compilation_cache(None if setting == "auto" else setting)


def cache_folder():
    """The folder of JAX's persistent compilation cache when it is on, else None."""
    import pathlib

    import jax

    if not jax.config.jax_enable_compilation_cache:
        return None
    folder = jax.config.jax_compilation_cache_dir
    return pathlib.Path(folder) if folder else None


def source_digest(*modules) -> str:
    """SHA-256 of every file (``.py``, MJCF, ...) under the packages
    ``modules``: any edit to the code or a model changes it."""
    import hashlib
    import pathlib

    h = hashlib.sha256()
    for module in modules:
        root = pathlib.Path(module.__file__).parent
        for f in sorted(root.rglob("*")):
            if f.is_file() and "__pycache__" not in f.parts and f.suffix != ".pyc":
                h.update(str(f.relative_to(root.parent)).encode())
                h.update(f.read_bytes())
    return h.hexdigest()


def _host_cpu() -> str:
    """Machine, model and instruction-set flags of this host's CPU (an
    executable compiled for one CPU may not run on another: a cache folder
    shared by a cluster's machines keeps their entries apart)."""
    import hashlib
    import platform

    try:
        with open("/proc/cpuinfo") as f:
            keys = ("model name", "flags", "Features")
            lines = [ln for ln in f if ln.startswith(keys)]
        text = "".join(sorted(set(lines)))
    except OSError:
        text = platform.processor()
    return f"{platform.machine()}:{hashlib.sha256(text.encode()).hexdigest()[:16]}"


def _environment() -> dict:
    """What besides the program changes a compiled computation: versions,
    devices, XLA flags, precision."""
    import jax

    from pijax import provenance

    installed = provenance.versions()  # read once per process
    dists = ("jax", "jaxlib", "mujoco", "mujoco-mjx", "numpy")
    versions = {d: installed[d] for d in dists}
    devices = [(d.platform, d.device_kind, d.id) for d in jax.devices()]
    return {
        "platform_version": jax.devices()[0].client.platform_version,
        "host_cpu": _host_cpu(),
        "versions": versions,
        "devices": devices,
        "XLA_FLAGS": os.environ.get("XLA_FLAGS"),
        "x64": bool(jax.config.jax_enable_x64),
        "calling_convention": jax.export.maximum_supported_calling_convention_version,
    }


def _digest(*parts) -> str:
    import hashlib
    import json

    text = json.dumps(parts, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _arguments(args):
    """``(treedef, avals)`` of ``args``: what an executable is compiled for."""
    import jax

    leaves, tree = jax.tree.flatten(args)
    return tree, tuple(jax.typeof(jax.numpy.asarray(a)) for a in leaves)


def _host_callbacks(lowered) -> list:
    """The Python callbacks (``jax.pure_callback``) of a ``jax.stages.Lowered``,
    in the order the lowered program numbers them."""
    compile_args = getattr(lowered._lowering, "compile_args", {})
    return list(compile_args.get("host_callbacks", ()))


_ENTRY_FORMAT = 1  # of the files in <cache folder>/executables


def _save(path, compiled, callbacks) -> None:
    """Write ``compiled`` to ``path`` atomically; host callbacks are stored
    as their numbers (the loading process supplies its own)."""
    import hashlib
    import io
    import pickle
    import zlib

    import jax
    from jax.experimental import serialize_executable as se

    unloaded = getattr(compiled._executable, "_unloaded_executable", None)
    if unloaded is None or compiled._params.const_args:
        raise ValueError("this executable cannot be serialized")
    numbers = {id(c): i for i, c in enumerate(callbacks)}

    class Pickler(se._JaxPjrtPickler):
        def persistent_id(self, obj):
            if id(obj) in numbers:
                return ("host_callback", numbers[id(obj)])
            return super().persistent_id(obj)

    info_flat, in_tree = jax.tree.flatten(compiled.args_info)
    with io.BytesIO() as f:
        Pickler(f).dump((unloaded, info_flat, compiled._no_kwargs))
        payload = zlib.compress(f.getvalue(), 1)
    entry = pickle.dumps(
        {
            "format": _ENTRY_FORMAT,
            "payload": payload,
            "sha256": hashlib.sha256(payload).hexdigest(),
            "in_tree": in_tree,
            "out_tree": compiled.out_tree,
            "host_callbacks": len(callbacks),
        }
    )
    _write_atomically(path, entry)


def _write_atomically(path, data: bytes) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def _load(path, args, callbacks):
    """The executable in ``path``, with this process's ``callbacks``; raises
    on anything unreadable or made for other arguments. The payload's
    checksum is verified before XLA reads it (XLA may crash on bad bytes)."""
    import hashlib
    import io
    import pickle
    import zlib

    import jax
    from jax.experimental import serialize_executable as se

    entry = pickle.loads(path.read_bytes())
    if hashlib.sha256(entry["payload"]).hexdigest() != entry["sha256"]:
        raise ValueError("the entry's checksum does not match (corrupt)")
    # CPU linear-algebra kernels (LAPACK) are registered when a program using
    # them is lowered; a process that loads without lowering registers them
    # here, as jax.export does for a deserialized program (a call into an
    # unregistered kernel crashes the process)
    from jax._src.lax import linalg

    linalg.initialize_lapack()
    if entry["format"] != _ENTRY_FORMAT or entry["host_callbacks"] != len(callbacks):
        raise ValueError("the entry's format or host callbacks differ")
    backend = jax.devices()[0].client

    class Unpickler(se._JaxPjrtUnpickler):
        def persistent_load(self, pid):
            if pid[0] == "host_callback":
                return callbacks[pid[1]]
            if pid[0] == "exec":
                return self.backend.deserialize_executable(
                    pid[1],
                    executable_devices=self.execution_devices,
                    host_callbacks=callbacks,
                )
            return super().persistent_load(pid)

    payload = zlib.decompress(entry["payload"])
    unloaded, info_flat, no_kwargs = Unpickler(io.BytesIO(payload), backend).load()
    args_info = entry["in_tree"].unflatten(info_flat)
    _, avals = _arguments(args)
    got = jax.tree.leaves(args_info)
    same = [(a.shape, a.dtype) for a in avals] == [(g.shape, g.dtype) for g in got]
    if not same:
        raise ValueError("the entry was compiled for other arguments")
    return jax.stages.Compiled(
        unloaded.load(), [], args_info, entry["out_tree"], no_kwargs=no_kwargs
    )


def compile_cached(fn, args, folder=None, key=None):
    """Compile the jitted ``fn`` for ``args``, loading the executable from
    ``folder/executables`` when an earlier process saved it there.

    An executable is saved under its lowered program's text (as JAX's
    persistent cache keys it) with the arguments' shapes and dtypes and
    :func:`_environment` (JAX, jaxlib and MuJoCo versions, devices, CPU,
    ``XLA_FLAGS``, precision). A hit skips compiling. Host callbacks
    (``jax.pure_callback``: MuJoCo's ``native_fd``) are made again by this
    process's tracing and lowering and bound to the loaded executable by
    number (JAX's own cache never writes such executables: their callbacks
    live in the process).

    ``key`` (JSON-able: everything the traced program depends on, e.g. the
    settings and a :func:`source_digest` of the code and models) also
    records which entry it lowered to, for programs without host callbacks:
    a later process with the same ``key``, arguments and environment loads
    that entry without tracing or lowering.

    An entry that cannot be read, fails its checksum or was made for other
    arguments (corrupt, truncated, another format) is compiled afresh and
    replaced; a failure to save leaves the compiled executable in use.
    ``folder`` None traces, lowers and compiles. Entries are never pruned.

    Returns:
        ``(compiled, info)``: the executable (call it with ``args``) and
        ``info``: ``executable`` (``"hit" | "written" | "replaced" | "not
        saved" | "off"``), the seconds ``load_s`` and, where they ran,
        ``trace_s``, ``lower_s``, ``compile_s``; ``error`` where an entry was
        replaced or not saved.
    """
    import pathlib
    import time

    info = {"executable": "off"}
    root = None if folder is None else pathlib.Path(folder) / "executables"
    env = _environment()
    tree, avals = _arguments(args)
    signature = (str(tree), [(a.shape, str(a.dtype)) for a in avals])

    def attempt(path, callbacks):
        if not path.exists():
            return None
        t0 = time.perf_counter()
        try:
            compiled = _load(path, args, callbacks)
        except Exception as e:  # noqa: BLE001  an unreadable entry: recompile
            info.update(executable="replaced", error=f"{type(e).__name__}: {e}"[:200])
            return None
        info.update(executable="hit", load_s=time.perf_counter() - t0)
        return compiled

    alias = None
    if root is not None and key is not None:
        alias = root / f"{_digest(key, signature, env)}.key"
    if alias is not None and alias.exists():
        name = alias.read_text(errors="replace").strip()
        if (compiled := attempt(root / f"{name}.bin", [])) is not None:
            return compiled, info
    t0 = time.perf_counter()
    traced = fn.trace(*args)
    info["trace_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    lowered = traced.lower()
    info["lower_s"] = time.perf_counter() - t0
    if root is None:
        t0 = time.perf_counter()
        compiled = lowered.compile()
        info["compile_s"] = time.perf_counter() - t0
        return compiled, info
    callbacks = _host_callbacks(lowered)
    name = _digest(lowered.as_text(), signature, env)
    path = root / f"{name}.bin"
    if (compiled := attempt(path, callbacks)) is None:
        t0 = time.perf_counter()
        compiled = lowered.compile()
        info["compile_s"] = time.perf_counter() - t0
        try:
            _save(path, compiled, callbacks)
            if info["executable"] == "off":
                info["executable"] = "written"
        except Exception as e:  # noqa: BLE001  not saved: the run goes on
            info.update(executable="not saved", error=f"{type(e).__name__}: {e}"[:200])
            return compiled, info
    if alias is not None and not callbacks:  # the next process may skip tracing
        _write_atomically(alias, name.encode())
    return compiled, info
