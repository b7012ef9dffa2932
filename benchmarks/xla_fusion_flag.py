"""Why pijax sets ``XLA_FLAGS=--xla_cpu_use_fusion_emitters=false``.

XLA reads its flags once per process, so the two settings are measured in two
child processes started by this script, each stepping the same 7-link MJX
chain (``jit(vmap(lax.scan(mjx.step)))``, batch 64, 100 steps) and, as the
reference both share, native ``mujoco.mj_step`` on the same model in the same
child. Prints MJX steps/s with and without the flag and the ratio.

Usage: ``python benchmarks/xla_fusion_flag.py [--links 7] [--batch 64] [--steps 100]``
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys


def chain_xml(links: int) -> str:
    """A planar chain of ``links`` hinged capsules under gravity, with motors."""
    body, close = "", ""
    for i in range(links):
        body += (
            f'<body name="l{i}" pos="{0 if i == 0 else 0.2} 0 0">'
            f'<joint name="j{i}" type="hinge" axis="0 1 0" damping="0.05"/>'
            f'<geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.2"/>'
        )
        close += "</body>"
    motors = "".join(f'<motor joint="j{i}" gear="1"/>' for i in range(links))
    return (
        '<mujoco><option timestep="0.002"/><worldbody>'
        f"{body}{close}</worldbody><actuator>{motors}</actuator></mujoco>"
    )


def child(links: int, batch: int, steps: int) -> dict:
    import time

    import jax
    import mujoco
    import numpy as np
    from mujoco import mjx

    model = mujoco.MjModel.from_xml_string(chain_xml(links))
    data = mujoco.MjData(model)
    t = time.perf_counter()
    for _ in range(2000):
        mujoco.mj_step(model, data)
    native = 2000 / (time.perf_counter() - t)

    mx = mjx.put_model(model)
    d0 = mjx.put_data(model, mujoco.MjData(model))
    qpos = jax.numpy.asarray(np.linspace(0.0, 0.5, batch)[:, None] * np.ones(links))
    batch_d = jax.vmap(lambda q: d0.replace(qpos=q))(qpos)

    def roll(d):
        def step(d, _):
            return mjx.step(mx, d), None

        return jax.lax.scan(step, d, None, length=steps)[0].qpos

    f = jax.jit(jax.vmap(roll))
    jax.block_until_ready(f(batch_d))
    t = time.perf_counter()
    jax.block_until_ready(f(batch_d))
    mjx_rate = batch * steps / (time.perf_counter() - t)
    return {"mjx_steps_per_s": mjx_rate, "native_steps_per_s": native}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--links", type=int, default=7)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(args.links, args.batch, args.steps)))
        return
    results = {}
    for label, flags in (
        ("fusion emitters off (pijax default)", "--xla_cpu_use_fusion_emitters=false"),
        ("fusion emitters on (jaxlib default)", "--xla_cpu_use_fusion_emitters=true"),
    ):
        env = dict(os.environ, XLA_FLAGS=flags)
        cmd = [sys.executable, __file__, "--child", f"--links={args.links}"]
        cmd += [f"--batch={args.batch}", f"--steps={args.steps}"]
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
        results[label] = json.loads(out.stdout.strip().splitlines()[-1])
        r = results[label]
        print(
            f"{label:38s}: MJX {r['mjx_steps_per_s']:10.0f} steps/s "
            f"(batch {args.batch}); "
            f"native mj_step {r['native_steps_per_s']:8.0f} steps/s"
        )
    off, on = results.values()
    ratio = off["mjx_steps_per_s"] / on["mjx_steps_per_s"]
    print(f"{args.links}-link chain: MJX with the flag / without = {ratio:.1f}x")


if __name__ == "__main__":
    main()
