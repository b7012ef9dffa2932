"""The run engine: device sharding (2 host devices) and vmapped grids give the
numbers of one device and of separate runs."""

import json
import textwrap

import numpy as np
import pytest
from helpers import run_python
from pijax.envs import kinematic

from pijax import engine, pi2

# Run in a fresh process: the device count is fixed when JAX starts, and this
# test process has started it with one CPU device.
TWO_DEVICES = textwrap.dedent(
    """
    import json
    import jax
    import pijax
    jax.config.update("jax_enable_x64", True)
    import numpy as np
    from pijax.envs import kinematic
    from pijax import engine, pi2

    assert len(jax.devices()) == 2, jax.devices()
    task = kinematic.reach_1dof()
    learner = pi2.make_pi2(pi2.PI2Config(n_rollouts=4), task)
    learner16 = pi2.make_pi2(pi2.PI2Config(n_rollouts=15, n_reuse=1), task)
    params = pi2.pi2_params(0.1)
    grid = engine.stack_params([pi2.pi2_params(0.05), pi2.pi2_params(0.2)])
    out = {}
    for name, devices in (("two", jax.devices()), ("one", jax.devices()[:1])):
        kw = dict(seed=3, updates=3, devices=devices)
        res = engine.run_batched(learner, task, params, runs=4, **kw)
        g = engine.run_batched(learner, task, grid, runs=1, grid=True, **kw)
        one = engine.run_batched(learner16, task, params, runs=1, **kw)
        out[name] = {
            "curve": res.curve.tolist(),
            "theta": res.theta.tolist(),
            "grid_curve": g.curve.tolist(),
            "one_run_curve": one.curve.tolist(),
            "rollout_split": engine.rollout_sharding(devices, 1) is not None,
            "devices": len(res.final.state.theta.sharding.device_set),
            "grid_devices": len(g.final.state.theta.sharding.device_set),
        }
    print("RESULT" + json.dumps(out))
    """
)


@pytest.mark.slow
def test_two_devices_give_the_numbers_of_one():
    flags = "--xla_force_host_platform_device_count=2"
    flags += " --xla_cpu_use_fusion_emitters=false"  # pijax's default flag
    r = run_python(TWO_DEVICES, timeout=300, env={"XLA_FLAGS": flags})
    assert r.returncode == 0, r.stderr
    line = [s for s in r.stdout.splitlines() if s.startswith("RESULT")][-1]
    out = json.loads(line[len("RESULT") :])
    two, one = out["two"], out["one"]
    assert two["devices"] == 2 and one["devices"] == 1  # runs split over both
    assert two["grid_devices"] == 2  # runs = 1: the grid axis is split
    for key in ("curve", "theta"):  # the same runs, bit for bit
        np.testing.assert_array_equal(np.asarray(two[key]), np.asarray(one[key]))
    # a grid point per device: XLA vectorises a batch of 1 and of 2 grid
    # points differently, which moves the last bit of a few sums
    np.testing.assert_allclose(two["grid_curve"], one["grid_curve"], rtol=1e-14)
    # runs = 1: the 16 roll-outs of each update are split over both devices;
    # sums over roll-outs are reduced across them (rounding only)
    assert two["rollout_split"] and not one["rollout_split"]
    np.testing.assert_allclose(two["one_run_curve"], one["one_run_curve"], rtol=1e-12)
    assert two["one_run_curve"][0][-1] < two["one_run_curve"][0][0]
    curve = np.asarray(two["curve"])
    assert curve.shape == (4, 4) and np.all(curve[:, -1] < curve[:, 0])


def test_vmapped_grid_equals_separate_runs_of_each_point():
    task = kinematic.reach_1dof()
    learner = pi2.make_pi2(pi2.PI2Config(n_rollouts=4), task)
    points = [pi2.pi2_params(n, h=h) for n, h in ((0.05, 10.0), (0.2, 5.0))]
    kw = dict(seed=1, runs=2, updates=4)
    grid = engine.run_batched(
        learner, task, engine.stack_params(points), grid=True, **kw
    )
    assert grid.curve.shape == (2, 2, 5)
    for g, p in enumerate(points):
        alone = engine.run_batched(learner, task, p, **kw)
        np.testing.assert_allclose(grid.curve[g], alone.curve, rtol=1e-12)
        np.testing.assert_allclose(grid.theta[g], alone.theta, rtol=1e-12, atol=1e-14)
        np.testing.assert_array_equal(grid.final.nan_rollouts[g], 0)
    assert not np.allclose(grid.curve[0, :, -1], grid.curve[1, :, -1])
