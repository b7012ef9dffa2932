"""Executables with MuJoCo host callbacks (``native_fd``) across processes:
a keyed hit binds the callbacks from their recipes without tracing
(:func:`pijax._xla.compile_cached`); a recipe this process cannot make is
traced as without a key."""

from __future__ import annotations

import gc
import json
import pickle
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from pijax import _xla, mjcf
from pijax.trajopt import derivatives
from pijax.trajopt.derivatives import Expansion, linearize
from pijax.trajopt.problem import NativeModel

# a damped pendulum whose hinge hits a joint limit (a constraint row: the
# solver's warm start matters) for some of the points below
_XML = """<mujoco><option timestep="0.01"/><worldbody><body>
<joint name="hinge" type="hinge" axis="0 1 0" damping="{damping}" limited="true"
 range="-0.5 0.5"/>
<geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.05" mass="1"/>
</body></worldbody><actuator><motor joint="hinge" ctrlrange="-2 2"/></actuator>
</mujoco>"""
KEY = {"program": "native_fd linearisation"}  # what the caller says it traced


def _problem(damping: float):
    model = mujoco.MjModel.from_xml_string(_XML.format(damping=damping))
    return mjcf.problem(
        model,
        4,
        cost=(lambda x, u, t, p: x @ x + u @ u, lambda x, p: 10.0 * x @ x),
        dynamics_fn=lambda x, u, t, p: x,  # unused: no MJX step to trace
    )


def _program(damping: float):
    """``(jitted fn, args, problem)``: ``native_fd`` linearisations of two
    trajectories (vmapped: the callback gets a batch), ``fx``, ``fu``, ``lx``."""
    problem = _problem(damping)

    def lin(X, U):
        e = linearize(problem, X, U, {}, Expansion(1, 0), "native_fd")
        return e.fx, e.fu, e.lx

    X = jnp.linspace(-0.7, 0.7, 2 * 5 * 2).reshape(2, 5, 2)
    U = jnp.linspace(-1.0, 1.0, 2 * 4).reshape(2, 4, 1)
    return jax.jit(jax.vmap(lin)), (X, U), problem


def _fresh(fn, args):
    """The outputs of ``fn`` compiled afresh (no cache)."""
    compiled, _ = _xla.compile_cached(fn, args, None)
    return [np.asarray(a) for a in compiled(*args)]


def _same(a, b) -> bool:
    pairs = zip(a, b, strict=True)
    return all(np.array_equal(x, y) and x.dtype == y.dtype for x, y in pairs)


_CHILD = """
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[3])
import test_xla_host as T  # imports pijax first (its XLA flag)
import jax
jax.config.update("jax_enable_x64", True)
fn, args, problem = T._program(0.1)
compiled, info = T._xla.compile_cached(fn, args, sys.argv[1], key=T.KEY)
np.savez(sys.argv[2], *[np.asarray(a) for a in compiled(*args)])
print(json.dumps(info))
"""


def test_a_second_process_binds_native_fd_without_tracing(tmp_path):
    fn, args, _ = _program(0.1)
    want = _fresh(fn, args)
    first, info = _xla.compile_cached(fn, args, tmp_path, key=KEY)
    assert info["executable"] == "written"
    assert _same([np.asarray(a) for a in first(*args)], want)
    out = tmp_path / "child.npz"
    here = str(Path(__file__).parent)
    child = subprocess.run(
        [sys.executable, "-c", _CHILD, str(tmp_path), str(out), here],
        capture_output=True,
        text=True,
        check=True,
    )
    info = json.loads(child.stdout.strip().splitlines()[-1])
    # loaded by the key, the MuJoCo callback made from its recipe: no tracing,
    # lowering or compiling in the second process
    assert info["executable"] == "hit" and info["host_callbacks"] == 1
    assert not {"trace_s", "lower_s", "compile_s", "key_fallback"} & set(info)
    with np.load(out) as got:
        assert _same([got[f"arr_{i}"] for i in range(3)], want)  # bitwise
    # and they are MuJoCo's Jacobians: against native_fd outside JAX
    host = derivatives._native_fd_host(_problem(0.1).native.model, derivatives.FD_EPS)
    for b in range(2):
        A, B = host(np.asarray(args[0][b, :-1]), np.asarray(args[1][b]))
        assert np.array_equal(A, want[0][b]) and np.array_equal(B, want[1][b])


def _record(folder):
    (path,) = (folder / "executables").glob("*.key")
    return path, pickle.loads(path.read_bytes())


def test_a_recipe_this_process_cannot_make_is_traced(tmp_path, monkeypatch):
    fn, args, problem = _program(0.1)
    want = _fresh(fn, args)
    _xla.compile_cached(fn, args, tmp_path, key=KEY)
    path, record = _record(tmp_path)
    (recipe,) = record["host_callbacks"]
    assert recipe["kind"] == "native_fd" and recipe["args"]["eps"] == derivatives.FD_EPS
    assert recipe["args"]["model"] == problem.native.digest

    # a host function of a kind no factory makes: traced, not an error
    recipe["kind"] = "no_such_host"
    path.write_bytes(pickle.dumps(record))
    got, info = _xla.compile_cached(fn, args, tmp_path, key=KEY)
    assert "no host function no_such_host" in info["key_fallback"]
    assert "trace_s" in info and info["executable"] == "hit"  # by its lowered text
    assert _same([np.asarray(a) for a in got(*args)], want)
    _, info = _xla.compile_cached(fn, args, tmp_path, key=KEY)  # recorded again
    assert info["executable"] == "hit" and "trace_s" not in info

    # a recipe its factory cannot read (no arguments): traced, not an error
    path, record = _record(tmp_path)
    record["host_callbacks"][0]["args"] = {}
    path.write_bytes(pickle.dumps(record))
    _, info = _xla.compile_cached(fn, args, tmp_path, key=KEY)
    assert "TypeError" in info["key_fallback"] and "trace_s" in info

    # another step than this code's: the recorded function is not the one this
    # process would trace (refused, traced with the new step)
    monkeypatch.setattr(derivatives, "FD_EPS", 1e-4)
    jax.clear_caches()  # trace again (jit keeps its traces), as a new process
    got, info = _xla.compile_cached(fn, args, tmp_path, key=KEY)
    assert "no host function native_fd" in info["key_fallback"]
    assert "trace_s" in info
    got = [np.asarray(a) for a in got(*args)]
    assert _same(got, _fresh(fn, args)) and not _same(got, want)
    monkeypatch.undo()
    jax.clear_caches()

    # another model (other damping) under the same key: the recorded model's
    # digest is no live model of this process
    _xla.compile_cached(fn, args, tmp_path, key=KEY)  # recorded with eps 1e-6
    digest = problem.native.digest
    del fn, problem
    jax.clear_caches()
    gc.collect()
    assert NativeModel.find(digest) is None  # the 0.1-damping model is gone
    fn, args, problem = _program(0.2)
    assert problem.native.digest != digest
    got, info = _xla.compile_cached(fn, args, tmp_path, key=KEY)
    assert "no host function native_fd" in info["key_fallback"] and "trace_s" in info
    got = [np.asarray(a) for a in got(*args)]
    assert _same(got, _fresh(fn, args)) and not _same(got, want)


def test_mujoco_derivatives_broadcast_a_shared_control_over_batched_states():
    """A batch solver vmaps the states and shares ``U0`` (in_axes None), so
    the host gets ``X: [B, T, n]`` beside ``U: [1, T, m]``: each batch row
    must be the linearisation of its own states with the shared controls."""
    problem = _problem(0.1)
    X = jnp.linspace(-0.7, 0.7, 3 * 5 * 2).reshape(3, 5, 2)
    U = jnp.linspace(-1.0, 1.0, 4).reshape(4, 1)
    for provider, exp in (
        ("native_fd", Expansion(1, 0)),
        ("native_fd2", Expansion(2, 0)),
    ):

        def lin(X, U, provider=provider, exp=exp):
            e = linearize(problem, X, U, {}, exp, provider)
            return e.fx, e.fu, e.fxx if exp.dynamics_order == 2 else e.fx

        batch = jax.jit(jax.vmap(lin, in_axes=(0, None)))(X, U)
        one = jax.jit(lin)
        for i in range(X.shape[0]):
            row = one(X[i], U)
            for b, r in zip(batch, row, strict=True):
                np.testing.assert_array_equal(np.asarray(b)[i], np.asarray(r))
