"""The runner's persistent compilation cache (pijax._xla), in temporary folders."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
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
    threshold = jax.config.jax_persistent_cache_min_compile_time_secs
    assert threshold == _xla.MIN_COMPILE_TIME_S  # the runner's documented threshold
    folder = _xla.enable_compilation_cache(folder, 0.0)  # this tiny program too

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


# --- pijax._xla.compile_cached: the runner's executables across processes ---


def _program(x, A):
    """A program with a LAPACK kernel (solve): a process that loads it
    without lowering must register the kernels itself."""
    return jnp.linalg.solve(A + 3.0 * jnp.eye(3), x) * 1.61803


def _args():
    return (jnp.arange(3.0), jnp.reshape(jnp.arange(9.0) / 7.0, (3, 3)))


def test_second_compile_loads_the_executable_without_tracing(tmp_path):
    fn, args = jax.jit(_program), _args()
    want = _program(*args)  # op by op, no cache involved
    first, info = _xla.compile_cached(fn, args, tmp_path, key={"program": "solve"})
    assert info["executable"] == "written" and "compile_s" in info
    jax.clear_caches()
    again, info = _xla.compile_cached(fn, args, tmp_path, key={"program": "solve"})
    assert info["executable"] == "hit"
    assert "trace_s" not in info and "compile_s" not in info  # the key's shortcut
    assert jnp.array_equal(first(*args), again(*args))
    assert jnp.allclose(again(*args), want, rtol=1e-12)
    # no key: traced and lowered, the lowered program found, compiling skipped
    jax.clear_caches()
    third, info = _xla.compile_cached(fn, args, tmp_path)
    assert info["executable"] == "hit" and "trace_s" in info and "compile_s" not in info
    assert jnp.array_equal(third(*args), first(*args))


def test_other_arguments_or_key_compile_their_own(tmp_path):
    fn, args = jax.jit(_program), _args()
    _xla.compile_cached(fn, args, tmp_path, key={"program": "solve"})
    wider = (jnp.arange(3, dtype=jnp.float32), args[1].astype(jnp.float32))
    _, info = _xla.compile_cached(fn, wider, tmp_path, key={"program": "solve"})
    assert info["executable"] == "written"  # another dtype: another entry
    _, info = _xla.compile_cached(fn, args, tmp_path, key={"program": "other"})
    assert info["executable"] == "hit" and "trace_s" in info  # a new key traces


def test_host_callbacks_are_bound_again_in_the_loading_process(tmp_path):
    calls = []

    def host(x):
        calls.append(1)
        return np.cos(np.asarray(x)) * 2.0

    def f(x):
        shape = jax.ShapeDtypeStruct(x.shape, x.dtype)
        return jax.pure_callback(host, shape, x) + x

    fn, args = jax.jit(f), (jnp.arange(4.0),)
    first, info = _xla.compile_cached(fn, args, tmp_path, key={"f": 1})
    assert info["executable"] == "written"
    jax.clear_caches()
    again, info = _xla.compile_cached(fn, args, tmp_path, key={"f": 1})
    # a program with host callbacks is traced and lowered (its callbacks are
    # this process's), found by its lowered text, not compiled
    assert info["executable"] == "hit" and "trace_s" in info and "compile_s" not in info
    n = len(calls)
    out = again(*args)
    assert len(calls) == n + 1  # the loaded executable called this process's host
    assert jnp.array_equal(out, first(*args))
    assert jnp.allclose(out, 2.0 * jnp.cos(args[0]) + args[0], rtol=1e-14)


@pytest.mark.parametrize("damage", ["garbage", "flipped byte", "truncated"])
def test_a_corrupt_entry_is_compiled_again_and_replaced(tmp_path, damage):
    fn, args = jax.jit(_program), _args()
    want, _ = _xla.compile_cached(fn, args, tmp_path, key={"program": "solve"})
    (entry,) = (tmp_path / "executables").glob("*.bin")
    data = bytearray(entry.read_bytes())
    if damage == "garbage":
        data = bytearray(b"not an executable")
    elif damage == "flipped byte":
        data[len(data) // 2] ^= 0xFF  # inside the payload: fails its checksum
    else:
        data = data[: len(data) // 3]
    entry.write_bytes(bytes(data))
    jax.clear_caches()
    got, info = _xla.compile_cached(fn, args, tmp_path, key={"program": "solve"})
    assert info["executable"] == "replaced" and info["error"]
    assert "compile_s" in info
    assert jnp.array_equal(got(*args), want(*args))
    jax.clear_caches()
    _, info = _xla.compile_cached(fn, args, tmp_path, key={"program": "solve"})
    assert info["executable"] == "hit"  # the entry was written again


def test_an_entry_made_for_other_arguments_is_refused(tmp_path):
    fn, args = jax.jit(_program), _args()
    _xla.compile_cached(fn, args, tmp_path)
    (entry,) = (tmp_path / "executables").glob("*.bin")
    other = (jnp.arange(4.0), jnp.eye(4))
    with pytest.raises(ValueError, match="other arguments"):
        _xla._load(entry, other, [])


_CHILD = """
import importlib.util, json, sys
import jax, jax.numpy as jnp
spec = importlib.util.spec_from_file_location("_xla", sys.argv[2])
X = importlib.util.module_from_spec(spec)
spec.loader.exec_module(X)  # pijax._xla alone: no MuJoCo to import
jax.config.update("jax_enable_x64", True)
args = (jnp.arange(3.0), jnp.reshape(jnp.arange(9.0) / 7.0, (3, 3)))
c, info = X.compile_cached(None, args, sys.argv[1], key={"child": 1})  # no tracing
info["out"] = [float(v) for v in c(*args)]
print(json.dumps(info))
"""


def test_a_second_process_loads_and_runs_the_executable(tmp_path):
    import json
    import subprocess
    import sys

    folder = tmp_path / "jax"
    fn, args = jax.jit(_program), _args()
    first, info = _xla.compile_cached(fn, args, folder, key={"child": 1})
    assert info["executable"] == "written"
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, str(folder), _xla.__file__],
        capture_output=True,
        text=True,
        check=True,
    )
    second = json.loads(out.stdout.strip().splitlines()[-1])
    # loaded without tracing (and so without lowering's kernel registration)
    assert second["executable"] == "hit" and "trace_s" not in second
    assert second["out"] == [float(v) for v in first(*args)]  # the same numbers


def test_the_runner_loads_its_solver_in_a_second_run(tmp_path, monkeypatch):
    """``pijax.runner.trajopt.run`` twice with the cache on: the second run
    loads the executable (counted in ``compile_phases``), skipping tracing for
    a task of ``envs``; a task registered from elsewhere (code the key's digest
    does not cover) is traced and found by its lowered program instead."""
    from pijax.runner import trajopt

    from pijax import envs

    def outside(**kw):  # a task whose code lives outside envs
        return envs.make_task("unicycle", **kw)

    monkeypatch.setitem(envs.TASKS, "outside", envs.TaskEntry("trajopt", outside, ""))
    _xla.enable_compilation_cache(tmp_path / "jax")
    try:
        runs = []
        for i, name in enumerate(("unicycle", "unicycle", "outside")):
            cfg = {"task": {"name": name, "horizon": 10}, "algo": {"name": "ilqr"}}
            jax.clear_caches()  # nothing compiled in memory: a new process's view
            runs.append(trajopt.run(cfg, tmp_path / str(i)))
        phases = [m["compile_phases"] for m in runs]
        assert phases[0]["executable"] == "written"
        # the same command: loaded without tracing, lowering or compiling
        assert phases[1]["executable"] == "hit"
        assert not {"trace_s", "lower_s", "compile_s"} & set(phases[1])
        # the same program from a task outside envs: traced and lowered, then
        # found by its lowered text (not by the key), not compiled
        assert phases[2]["executable"] == "hit"
        assert "trace_s" in phases[2] and "compile_s" not in phases[2]
        for m in runs[1:]:
            assert m["final_cost"] == runs[0]["final_cost"]
            assert m["cost_history"] == runs[0]["cost_history"]
    finally:
        _xla.disable_compilation_cache()
