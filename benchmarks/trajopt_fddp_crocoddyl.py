"""pijax FDDP / Box-FDDP against crocoddyl's SolverFDDP / SolverBoxFDDP.

    pip install -e ".[bench]"
    OMP_NUM_THREADS=1 PYTHONPATH=. python benchmarks/trajopt_fddp_crocoddyl.py \
        [--problems 100] [--pendulum-starts 10] [--reps 3]

Problems, written for both libraries, each from zero controls and the start
state held at every node (``[x0] * (T+1)``, crocoddyl's usual warm start: an
infeasible multiple-shooting guess whose gaps both solvers close):

* crocoddyl's unicycle (its C++ ``ActionModelUnicycle``, T = 100) from
  ``--problems`` starts (crocoddyl's ``(-1, -1, 1)`` and uniform ones in
  ``[-1, 1]^3``, seed 0): ``fddp`` against ``SolverFDDP``; and with the box
  ``|v|, |w| <= 6`` (``BOX``) ``fddp`` + ``box=boxqp`` against ``SolverBoxFDDP``.
* a cart with a double pendulum held upright from a 0.1 rad tilt (T = 100,
  dt = 0.02, semi-implicit Euler, the masses and inertias of
  ``envs/assets/cart_double_pendulum.xml`` without joint damping): in
  crocoddyl a Pinocchio model with ``DifferentialActionModelFreeFwdDynamics``,
  ``IntegratedActionModelEuler`` and quadratic state / control costs; in pijax
  the task's pure-JAX Lagrangian (``envs.trajopt_tasks``) stepped the same
  way. Only the cart is actuated: crocoddyl has no C++ actuation model for
  that, so a Python ``ActuationModelAbstract`` maps the force (a Python call
  per step; its time ratio is printed but favours pijax, its costs are the
  point).

Everything runs with one thread in this one process, with each library's
default stopping rule (pijax's certificate; crocoddyl's expected improvement
below ``th_stop``: 1e-9 for FDDP, 5e-5 for Box-FDDP). Printed per problem:
iterations, statuses, whether the final costs agree (relative difference
<= 1e-6), and the time of one solve and of all starts batched
(``make_batch_solver``) against crocoddyl solving them one by one, timed in
turns (best of ``--reps``; a loop one by one counts each problem's best). The
last line holds the ratios.

Exit status: 1 when crocoddyl is missing or a final cost disagrees (Box-FDDP:
with crocoddyl's stop tightened to 1e-12, also printed).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

# first: its header makes this process single-threaded (OMP_NUM_THREADS,
# XLA_FLAGS) before JAX starts, and float64
from trajopt_crocoddyl import _best_times, _OneByOne

THREADS = (os.environ["OMP_NUM_THREADS"], os.environ["XLA_FLAGS"])

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from pijax.envs import trajopt_tasks  # noqa: E402

from pijax.trajopt import (  # noqa: E402
    STATUS_NAMES,
    Problem,
    SolverConfig,
    make_batch_solver,
    make_solver,
    solver_params,
)

T = 100
RTOL = 1e-6
MAX_IT = 500
# The unicycle's |v|, |w| bound for the box-constrained solvers, by the rule
# "the median over the 100 starts of the unconstrained solution's largest
# |u| per component" (6.1, 6.3), so that about half the starts meet the box
BOX = 6.0
# cart-double-pendulum costs: state weights (cart, angles, velocities), control
W_STATE = np.array([1.0, 10.0, 10.0, 0.1, 0.1, 0.1])
W_TERMINAL = 100.0 * np.array([1.0, 1.0, 1.0, 0.1, 0.1, 0.1])
R_CONTROL = 0.01
DT = 0.02


class CrocFDDP:
    """One crocoddyl problem and solver from ``[x0] * (T+1)``, zero controls."""

    def __init__(self, croc, running, terminal, x0, box: bool, th_stop=None):
        self.problem = croc.ShootingProblem(np.asarray(x0, float), running, terminal)
        self.solver = (croc.SolverBoxFDDP if box else croc.SolverFDDP)(self.problem)
        if th_stop is not None:
            self.solver.th_stop = th_stop
        self.xs = [np.asarray(x0, float)] * (len(running) + 1)
        self.us = [np.zeros(running[0].nu)] * len(running)

    def solve(self):
        self.solver.solve(self.xs, self.us, MAX_IT, False)
        return self.solver


def unicycle_crocoddyl(croc, box: bool):
    model = croc.ActionModelUnicycle()  # cost weights (10, 1), dt 0.1
    if box:
        model.u_lb, model.u_ub = np.full(2, -BOX), np.full(2, BOX)
    return [model] * T, model


def unicycle_pijax(box: bool) -> tuple[Problem, object]:
    task = trajopt_tasks.unicycle(horizon=T)
    problem = task.problem
    if box:
        problem = dataclasses.replace(problem, lower=(-BOX,) * 2, upper=(BOX,) * 2)
    return problem, task.params


def _undamped_model():
    model = trajopt_tasks.load_model("cart_double_pendulum")
    model.dof_damping[:] = 0.0  # (Pinocchio's forward dynamics has no damping)
    return model


def double_pendulum_crocoddyl(croc):
    """The cart-double-pendulum in Pinocchio / crocoddyl (see the module
    docstring), with the MJCF's masses, centres of mass and inertias."""
    import pinocchio as pin

    mj = _undamped_model()
    ids = [mj.body(n).id for n in ("cart", "link1", "link2")]
    m = pin.Model()
    m.gravity = pin.Motion(np.array([0, 0, -9.81, 0, 0, 0]))
    parent = 0
    joints = (pin.JointModelPX(), pin.JointModelRY(), pin.JointModelRY())
    for i, (body, joint) in enumerate(zip(ids, joints, strict=True)):
        place = pin.SE3(np.eye(3), np.asarray(mj.body_pos[body], float))
        if i == 0:
            place = pin.SE3.Identity()
        parent = m.addJoint(parent, joint, place, f"j{i}")
        iyy = trajopt_tasks._link_inertia_yy(mj, body)
        inertia = pin.Inertia(
            float(mj.body_mass[body]),
            np.asarray(mj.body_ipos[body], float) if i else np.zeros(3),
            np.diag([iyy, iyy, iyy]) if i else np.eye(3) * 1e-3,
        )
        m.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
    state = croc.StateMultibody(m)

    class CartForce(croc.ActuationModelAbstract):
        """tau = [u, 0, 0]: only the cart is actuated."""

        def __init__(self):
            croc.ActuationModelAbstract.__init__(self, state, 1)

        def calc(self, data, x, u=None):
            data.tau[:] = 0.0
            if u is not None:
                data.tau[0] = u[0]

        def calcDiff(self, data, x, u=None):
            data.dtau_du[:] = 0.0
            data.dtau_du[(0,) * data.dtau_du.ndim] = 1.0  # ([nv] or [nv, 1])

        def commands(self, data, x, tau):
            data.u[0] = tau[0]

    actuation = CartForce()

    def costs(weights, control: bool):
        cm = croc.CostModelSum(state, 1)
        act = croc.ActivationModelWeightedQuad(np.asarray(weights, float))
        cm.addCost("x", croc.CostModelResidual(state, act, croc.ResidualModelState(
            state, np.zeros(6), 1)), 1.0)  # fmt: skip
        if control:
            r = croc.ResidualModelControl(state, 1)
            cm.addCost("u", croc.CostModelResidual(state, r), R_CONTROL)
        return cm

    def model(cost, dt):
        dam = croc.DifferentialActionModelFreeFwdDynamics(state, actuation, cost)
        return croc.IntegratedActionModelEuler(dam, dt)

    running = model(costs(W_STATE, True), DT)
    terminal = model(costs(W_TERMINAL, False), 0.0)
    return [running] * T, terminal, actuation


def double_pendulum_pijax() -> Problem:
    """The same problem in pijax: the twin's Lagrangian, semi-implicit Euler
    (crocoddyl's IntegratedActionModelEuler), cost rates ``1/2 r^T W r``."""
    qacc = trajopt_tasks.cart_double_pendulum_qacc(_undamped_model())
    w, wT = jnp.asarray(W_STATE), jnp.asarray(W_TERMINAL)

    def dynamics(x, u, t, p):
        v = x[3:] + DT * qacc(x[:3], x[3:], u)
        return jnp.concatenate([x[:3] + DT * v, v])

    return Problem(
        dynamics=dynamics,
        cost=lambda x, u, t, p: 0.5 * (x @ (w * x) + R_CONTROL * u @ u),
        terminal_cost=lambda x, p: 0.5 * x @ (wT * x),
        n_state=6,
        n_control=1,
        horizon=T,
        dt=DT,
        discrete=True,
    )


def compare(name, problem, params, X0, crocs, box: bool, reps: int, tight=None):
    """Solve every start with both; print agreement and times; the ratios."""
    config = SolverConfig("fddp", box="boxqp" if box else "none", max_iterations=MAX_IT)
    solver = make_solver(problem, config)
    batch = make_batch_solver(problem, config)
    Xb = jnp.asarray(X0)
    U0 = jnp.zeros((T, problem.n_control))
    XS = jnp.repeat(Xb[:, None], T + 1, axis=1)  # [x0] * (T+1) per start
    sp = solver_params()
    x0, xs0 = Xb[0], XS[0]
    one = jax.block_until_ready(solver(x0, U0, params, sp, xs0))
    out = jax.block_until_ready(batch(Xb, U0, params, sp, XS))
    solved = [c.solve() for c in crocs]
    croc_costs = np.array([s.cost for s in solved])
    croc_its = np.array([s.iter for s in solved])
    cost = np.asarray(out.cost)
    agree = np.abs(cost - croc_costs) <= RTOL * np.abs(croc_costs)
    statuses = {STATUS_NAMES[int(s)]: int(np.sum(np.asarray(out.status) == s))
                for s in np.unique(np.asarray(out.status))}  # fmt: skip
    it = np.asarray(out.iterations)
    single = _best_times(
        {
            "croc": crocs[0].solve,
            "pijax": lambda: jax.block_until_ready(solver(x0, U0, params, sp, xs0)),
        },
        4 * reps,
    )
    croc_loop = _OneByOne([c.solve for c in crocs])
    many = _best_times(
        {
            "croc": croc_loop,
            "batched": lambda: jax.block_until_ready(
                batch(Xb, U0, params, sp, XS).cost
            ),
        },
        reps,
    )
    t_single = single["pijax"] / single["croc"]
    t_batch = many["batched"] / croc_loop.best.sum()
    n = len(crocs)
    print(
        f"{name}: pijax {int(one.iterations)} iterations from the first start "
        f"({STATUS_NAMES[int(one.status)]}, cost {float(one.cost):.10f}), crocoddyl "
        f"{croc_its[0]} (cost {croc_costs[0]:.10f}); {n} starts: pijax iterations "
        f"median {int(np.median(it))} max {int(it.max())}, statuses {statuses}; "
        f"crocoddyl median {int(np.median(croc_its))} max {int(croc_its.max())}"
    )
    print(
        f"  costs agree (rel. {RTOL:g}) on {int(agree.sum())}/{n}; max rel. "
        f"difference {np.max(np.abs(cost - croc_costs) / np.abs(croc_costs)):.1e}"
    )
    if tight is not None:  # crocoddyl's own stop tightened (not timed)
        tight_costs = np.array([c.solve().cost for c in tight])
        close = np.abs(cost - tight_costs) <= RTOL * np.abs(tight_costs)
        below = np.sum(cost < croc_costs)
        print(
            f"  with crocoddyl's th_stop {tight[0].solver.th_stop:g} instead: agree "
            f"on {int(close.sum())}/{len(tight)}; pijax's cost is the lower where "
            f"they differed on {int(np.sum(~agree & (cost < croc_costs)))} of "
            f"{int(np.sum(~agree))} ({int(below)} lower overall)"
        )
    for i in np.flatnonzero(~agree)[:5]:
        status = STATUS_NAMES[int(out.status[i])]
        print(f"    start {X0[i]}: pijax {cost[i]:.8f} ({status}) crocoddyl "
              f"{croc_costs[i]:.8f}")  # fmt: skip
    print(
        f"  one solve {1e3 * single['pijax']:.3f} ms (x{t_single:.2f} crocoddyl's "
        f"{1e3 * single['croc']:.3f} ms); {n} batched {1e3 * many['batched']:.2f} "
        f"ms (x{t_batch:.2f} crocoddyl one by one, {1e3 * croc_loop.best.sum():.2f} ms)"
    )
    # (Box-FDDP: judged against crocoddyl's tightened stop, its default 5e-5
    # leaving costs above the optimum)
    ok = agree.all() or (tight is not None and close.all())
    return bool(ok), int(agree.sum()), n, t_single, t_batch


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--problems", type=int, default=100)
    ap.add_argument("--pendulum-starts", type=int, default=10)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--only", default="fddp,box,pendulum", help="parts to run")
    args = ap.parse_args(argv)
    try:
        import crocoddyl as croc
    except ImportError as e:
        print(f"crocoddyl is not importable ({e}); pip install -e '.[bench]'")
        return 1

    rng = np.random.default_rng(0)
    first = np.array([-1.0, -1.0, 1.0])
    X0 = np.concatenate([first[None], rng.uniform(-1, 1, (args.problems - 1, 3))])
    results = {}
    parts = args.only.split(",")
    for box in [b for b, k in ((False, "fddp"), (True, "box")) if k in parts]:
        running, terminal = unicycle_crocoddyl(croc, box)
        crocs = [CrocFDDP(croc, running, terminal, x, box) for x in X0]
        problem, params = unicycle_pijax(box)
        name = "unicycle Box-FDDP" if box else "unicycle FDDP"
        # Box-FDDP's default th_stop (5e-5) is loose: also a tight reference
        tight = [CrocFDDP(croc, running, terminal, x, box, 1e-12) for x in X0]
        results[name] = compare(
            name, problem, params, X0, crocs, box, args.reps, tight if box else None
        )

    if "pendulum" not in parts:
        return report(results)
    running, terminal, _keep = double_pendulum_crocoddyl(croc)
    tilts = np.linspace(0.1, 0.2, args.pendulum_starts)
    P0 = np.zeros((args.pendulum_starts, 6))
    P0[:, 1] = tilts
    crocs = [CrocFDDP(croc, running, terminal, x, False) for x in P0]
    name = "cart-double-pendulum FDDP"
    results[name] = compare(
        name, double_pendulum_pijax(), None, P0, crocs, False, args.reps
    )

    return report(results)


def report(results) -> int:
    ok = all(r[0] for r in results.values())
    print(f"OMP_NUM_THREADS={THREADS[0]} XLA_FLAGS={THREADS[1]}")
    print(
        "RESULT "
        + "; ".join(
            f"{k}: costs agree {r[1]}/{r[2]}, time ratio pijax/crocoddyl single "
            f"{r[3]:.2f} batched {r[4]:.2f}"
            for k, r in results.items()
        )
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
