"""The exact optimum of a kinematic task's noiseless cost (reference lines).

For a 1-DOF kinematic DMP the noiseless cost is quadratic in ``theta`` (the
roll-out is linear in ``theta``, every cost term is a square of a linear
function), so one Newton step from any point is exact. The N-DOF via-point is
not quadratic (forward kinematics, eq. 6.30): :func:`exact_optimum` then runs
damped Newton steps (Levenberg-Marquardt on the Hessian) to a gradient norm of
``tol`` relative to the initial one.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from pijax.task import noiseless_cost


def exact_optimum(task, theta0=None, iters: int = 200, tol: float = 1e-10):
    """``(cost, theta [D, B])`` minimising ``noiseless_cost(task, .)``.

    Args:
        task: an episodic task.
        theta0: start (default: the task's minimum-jerk weights).
        iters: maximum Newton steps.
        tol: stop when ``|grad| <= tol |grad_0|``.
    """
    th0 = jnp.asarray(task.theta_min_jerk if theta0 is None else theta0)
    shape = th0.shape

    def f(x):
        return noiseless_cost(task, x.reshape(shape))

    fg = jax.jit(jax.value_and_grad(f))
    hess = jax.jit(jax.hessian(f))
    x = th0.reshape(-1)
    val, g = fg(x)
    g0 = float(jnp.linalg.norm(g))
    mu = 1e-6
    for _ in range(iters):
        if float(jnp.linalg.norm(g)) <= tol * g0:
            break
        H = np.asarray(hess(x))
        scale = np.mean(np.abs(np.diag(H)))
        while True:
            step = np.linalg.solve(H + mu * scale * np.eye(H.shape[0]), np.asarray(g))
            x_new = x - jnp.asarray(step)
            val_new, g_new = fg(x_new)
            if np.isfinite(float(val_new)) and float(val_new) <= float(val):
                x, val, g = x_new, val_new, g_new
                mu = max(mu / 10, 1e-12)
                break
            mu *= 10
            if mu > 1e12:
                return float(val), np.asarray(x.reshape(shape))
    return float(val), np.asarray(x.reshape(shape))
