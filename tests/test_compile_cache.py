"""The runner's persistent compilation cache (pijax._xla), in temporary folders."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import pytest

from pijax import _xla


@pytest.fixture
def events():
    seen = []

    def listener(event, **kw):
        seen.append(event)

    jax.monitoring.register_event_listener(listener)
    yield seen
    jax.monitoring.unregister_event_listener(listener)
    _xla.disable_compilation_cache()  # the rest of the session as it was


def test_a_second_compile_loads_from_the_folder(tmp_path, events):
    folder = _xla.compilation_cache(str(tmp_path / "jax"))
    assert folder == tmp_path / "jax" and folder.is_dir()

    def f(x):
        return jnp.sin(x) * 1.2345678 + jnp.cos(2 * x)  # a computation of its own

    x = jnp.arange(5.0)
    first = jax.jit(f)(x)
    assert any(folder.iterdir())  # written, although it compiled in well under 1 s
    hits = events.count("/jax/compilation_cache/cache_hits")
    jax.clear_caches()  # forget the in-memory executable: a new process's view
    again = jax.jit(f)(x)
    assert events.count("/jax/compilation_cache/cache_hits") == hits + 1
    assert jnp.array_equal(first, again)


def test_default_folder_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert _xla.default_cache_dir() == tmp_path / "pijax" / "jax"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert _xla.default_cache_dir().parts[-3:] == (".cache", "pijax", "jax")


def test_off_and_bad_settings(tmp_path, events):
    assert _xla.compilation_cache(None) is None
    assert not jax.config.jax_enable_compilation_cache
    with pytest.raises(ValueError, match="compile_cache"):
        _xla.compilation_cache(3)
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(ValueError, match="compile_cache folder"):
        _xla.compilation_cache(str(blocker / "jax"))
