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


def enable_compilation_cache(path=None, min_compile_time_s: float = 0.0):
    """Turn on JAX's persistent compilation cache in ``path`` (None:
    :func:`default_cache_dir`), so that a second process compiling the same
    computation (the same program, shapes, flags and JAX version) loads the
    executable from disk instead of compiling it again.

    Every computation that compiled in at least ``min_compile_time_s`` is
    written (JAX's own threshold is 1 s; a solver's first call is many
    smaller compilations too, hence 0). Safe to call after computations ran:
    the cache is re-initialised for ``path``.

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
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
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
