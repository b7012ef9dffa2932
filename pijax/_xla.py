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


# --- host functions a later process can bind without tracing ---


class HostFunction:
    """A Python function pijax hands to ``jax.pure_callback``, with the recipe
    that makes it again in another process: ``kind`` names a factory
    registered with :func:`register_host_function` and ``args`` (JSON-able:
    a model's digest, a step, a dtype) are its arguments. A program whose host
    callbacks are all ``HostFunction`` s can be loaded by
    :func:`compile_cached` without tracing: the loading process rebuilds each
    callback from its recipe instead of lowering the program again.

    Example:
        ``HostFunction(host, "native_fd", model=digest, eps=1e-6,
        dtype="float64")``
    """

    __slots__ = ("fn", "kind", "args")

    def __init__(self, fn, kind: str, **args):
        self.fn, self.kind, self.args = fn, kind, args

    def __call__(self, *args, **kwargs):
        return self.fn(*args, **kwargs)

    def __repr__(self):
        return f"HostFunction({self.kind}, {self.args})"


_HOST_FACTORIES = {}  # kind -> factory(**args) -> HostFunction | None


def register_host_function(kind: str, factory) -> None:
    """Register ``factory(**args) -> HostFunction | None`` for the host
    functions of ``kind``: given a recipe's ``args`` it returns the function
    of this process (None where this process has nothing to make it from,
    e.g. no live model of that digest; the program is then traced)."""
    _HOST_FACTORIES[kind] = factory


def _cells(fn) -> dict:
    """A function's closure by free-variable name ({} for anything else)."""
    code, closure = getattr(fn, "__code__", None), getattr(fn, "__closure__", None)
    if code is None or not closure:
        return {}
    return {n: c.cell_contents for n, c in zip(code.co_freevars, closure, strict=True)}


def _recipe(callback):
    """How to make a lowered host ``callback`` again, or None.

    ``jax.pure_callback`` lowers a function ``f`` (JAX 0.10:
    ``callback.emit_python_callback``) to ``_wrapped_callback(*flat)``, which
    calls ``f`` through its argument tree, converts the results to arrays and
    checks them against the result shapes. The recipe records ``f`` 's
    :class:`HostFunction` recipe, the argument tree and the result shapes and
    dtypes; a callback that is not this (another JAX, ``io_callback`` with a
    token, a function that is no ``HostFunction``) gives None.
    """
    outer = _cells(callback)
    if outer.get("platform") not in ("cpu", "cuda", "rocm"):
        return None  # TPU drops empty results in the wrapper
    flat = _cells(outer.get("callback")).get("callback")
    fn, in_tree = getattr(flat, "callback_func", None), getattr(flat, "in_tree", None)
    avals = outer.get("result_avals")
    if not isinstance(fn, HostFunction) or in_tree is None or avals is None:
        return None
    results = [(tuple(a.shape), str(a.dtype)) for a in avals]
    return dict(kind=fn.kind, args=dict(fn.args), in_tree=in_tree, results=results)


def _recipes(callbacks):
    """The recipes of all ``callbacks`` (in their order), or None if any
    cannot be made again."""
    recipes = [_recipe(c) for c in callbacks]
    return None if any(r is None for r in recipes) else recipes


def _bind(recipe):
    """This process's host callback for ``recipe`` (what lowering would have
    made: the function called through its argument tree, results as arrays
    checked against their shapes and dtypes), or None if no factory of its
    kind is registered or the factory has nothing to make it from."""
    import numpy as np

    factory = _HOST_FACTORIES.get(recipe["kind"])
    fn = None if factory is None else factory(**recipe["args"])
    if fn is None:
        return None
    in_tree = recipe["in_tree"]
    results = [(tuple(shape), np.dtype(d)) for shape, d in recipe["results"]]

    def callback(*flat):
        import jax

        args, kwargs = in_tree.unflatten(flat)
        out = [np.asarray(a) for a in jax.tree.leaves(fn(*args, **kwargs))]
        out = [np.asarray(a, jax.dtypes.canonicalize_dtype(a.dtype)) for a in out]
        if len(out) != len(results):
            raise RuntimeError(
                f"host function {recipe['kind']} returned {len(out)} arrays, "
                f"expected {len(results)}"
            )
        for i, (a, (shape, dtype)) in enumerate(zip(out, results, strict=True)):
            if a.shape != shape or a.dtype != dtype:
                raise RuntimeError(
                    f"host function {recipe['kind']} result #{i} is "
                    f"{a.dtype}{list(a.shape)}, expected {dtype}{list(shape)}"
                )
        return tuple(out)

    return callback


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
    process (lowering, or a recipe below) and bound to the loaded executable
    by number (JAX's own cache never writes such executables: their
    callbacks live in the process).

    ``key`` (JSON-able: everything the traced program depends on, e.g. the
    settings and a :func:`source_digest` of the code and models) also
    records which entry it lowered to: a later process with the same
    ``key``, arguments and environment loads that entry without tracing or
    lowering. A program with host callbacks gets this shortcut when each of
    them is a :class:`HostFunction`: the record holds each one's recipe, by
    number, and the later process binds the function its registered factory
    makes from the recipe (no factory, or nothing to make it from, e.g. a
    model of another digest: traced and lowered as without a key, reported
    in ``info["key_fallback"]``). A program with any other host callback is
    never recorded under its key.

    An entry that cannot be read, fails its checksum or was made for other
    arguments (corrupt, truncated, another format) is compiled afresh and
    replaced; a failure to save leaves the compiled executable in use.
    ``folder`` None traces, lowers and compiles. Entries are never pruned.

    Returns:
        ``(compiled, info)``: the executable (call it with ``args``) and
        ``info``: ``executable`` (``"hit" | "written" | "replaced" | "not
        saved" | "off"``), the seconds ``load_s`` and, where they ran,
        ``trace_s``, ``lower_s``, ``compile_s``; ``error`` where an entry was
        replaced or not saved; ``host_callbacks`` (how many were bound from
        recipes) on a hit by ``key``; ``key_fallback`` (why) where a record
        under ``key`` existed but could not serve.
    """
    import pathlib
    import pickle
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
        name, callbacks, why = _read_alias(alias)
        if why is None:
            compiled = attempt(root / f"{name}.bin", callbacks)
            if compiled is not None:
                info["host_callbacks"] = len(callbacks)  # bound from recipes
                return compiled, info
            why = info.pop("error", f"no entry {name}.bin")
        info.update(executable="off", key_fallback=why)  # traced below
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
    recipes = _recipes(callbacks)
    if alias is not None and recipes is not None:  # the next process may skip tracing
        record = {"format": _ALIAS_FORMAT, "name": name, "host_callbacks": recipes}
        _write_atomically(alias, pickle.dumps(record))
    return compiled, info


_ALIAS_FORMAT = 2  # of the files <cache folder>/executables/<key digest>.key


def _read_alias(path):
    """``(entry name, host callbacks, None)`` from an alias file, or
    ``(None, None, why)`` when it cannot serve (unreadable, another format, a
    host function this process cannot make)."""
    import pickle

    try:
        record = pickle.loads(path.read_bytes())
        if record["format"] != _ALIAS_FORMAT:
            raise ValueError(f"format {record['format']}")
        name, recipes = str(record["name"]), list(record["host_callbacks"])
        callbacks = [_bind(recipe) for recipe in recipes]
    except Exception as e:  # noqa: BLE001  an old or damaged alias: trace
        return None, None, f"key file unusable ({type(e).__name__}: {e})"[:200]
    for recipe, callback in zip(recipes, callbacks, strict=True):
        if callback is None:
            what = f"{recipe['kind']} {recipe['args']}"
            return None, None, f"no host function {what} in this process"[:200]
    return name, callbacks, None
