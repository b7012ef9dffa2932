"""pijax iLQR / DDP against crocoddyl's DDP on crocoddyl's unicycle (T = 100).

    pip install -e ".[bench]"
    PYTHONPATH=. python benchmarks/trajopt_crocoddyl.py [--problems 100] [--profile]

crocoddyl's ``SolverDDP`` uses Gauss-Newton derivatives (no second-order
dynamics terms), so its fair partner is pijax ``ilqr``; pijax ``ddp`` (full
second order) is reported separately. Everything runs with one thread
(``OMP_NUM_THREADS=1`` and XLA's single-threaded CPU runtime, set here before
JAX starts) in this one process, from zero controls, with each library's
default stopping rule. Reported: iterations from crocoddyl's start state
``(-1, -1, 1)``; per start state, whether the final costs agree (relative
difference <= 1e-6, with crocoddyl and with pijax's own tightly converged
solve); times per solve of one problem, of ``--problems`` problems batched
(pijax ``make_batch_solver``: vmapped, each problem only as long as it needs;
a plain ``vmap`` of the solver for reference) and solved one by one
(crocoddyl, and a Python loop of single pijax solves), and their ratios.
Contenders are timed in turns (best of ``--reps``), and a loop one by one
counts each problem's best time (their sum), so that machine load inflates
the references no more than pijax.

Each library's default stop leaves a different accuracy: crocoddyl's
(expected improvement < 1e-9) ends most starts with max |Q_u| above pijax's
``tol_grad``, which pijax's certificate requires. So the ratios are also given
at equal accuracy: crocoddyl run for exactly the fewest iterations after which
a fresh backward pass at its final point has max |Q_u| <= ``tol_grad`` (found
beforehand by solving with 1, 2, ... iterations). That stop is an oracle
crocoddyl gets free of charge (no test, no certifying backward pass, which
pijax pays for), so these ratios still favour crocoddyl.

``--profile`` also times the parts of one iteration inside jit, for one
problem and for the batch vmapped. The last line holds the numbers to compare
across machines.

Exit status: 1 when crocoddyl is missing or a final cost disagrees.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault(
    "XLA_FLAGS",
    "--xla_cpu_use_fusion_emitters=false --xla_cpu_multi_thread_eigen=false "
    "intra_op_parallelism_threads=1",
)

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import jax  # noqa: E402

import pijax  # noqa: E402, F401  (XLA flags before any JAX computation)

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402
from pijax.envs.trajopt_tasks import unicycle  # noqa: E402

from pijax.trajopt import (  # noqa: E402
    STATUS_NAMES,
    VARIANTS,
    SolverConfig,
    backward_pass,
    forward_pass,
    linearize,
    make_batch_solver,
    make_solver,
    solver_params,
    solver_steps,
    trajectory_cost,
)

T = 100
RTOL = 1e-6
MAX_IT = 200  # every solver's iteration cap


def _best_time(fn, reps):
    fn()
    best = np.inf
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _best_times(fns: dict, reps: int) -> dict:
    """Best of ``reps`` for each function, taken in turns (round robin), so a
    change of machine load hits every contender alike."""
    for fn in fns.values():
        fn()
    best = dict.fromkeys(fns, np.inf)
    for _ in range(reps):
        for name, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t0)
    return best


class Croc:
    """crocoddyl's DDP on its own unicycle; building is not timed."""

    def __init__(self, croc, x0):
        self.croc = croc
        model = croc.ActionModelUnicycle()  # cost weights (10, 1), dt 0.1
        self.problem = croc.ShootingProblem(np.asarray(x0, float), [model] * T, model)
        self.solver = croc.SolverDDP(self.problem)
        self.us = [np.zeros(2)] * T
        self.xs = self.problem.rollout(self.us)

    def solve(self, maxiter=MAX_IT):
        self.solver.solve(self.xs, self.us, maxiter, True)  # zero controls
        return self.solver

    def gradient(self) -> float:
        """max |Q_u| of a fresh backward pass at the last solve's final point
        (the solver's own ``Qu`` is from the pass before its last step)."""
        check = self.croc.SolverDDP(self.problem)
        check.setCandidate(self.solver.xs, self.solver.us, True)
        check.computeDirection(True)
        return max(np.abs(q).max() for q in check.Qu)

    def matched(self, tol: float, maxiter: int = MAX_IT) -> int:
        """The fewest iterations after which the final point's max |Q_u| is at
        most ``tol``, pijax's certificate, or ``maxiter`` (pijax's cap here);
        from then on :meth:`solve_matched` runs exactly that many (an oracle
        stop: no test, no certifying pass)."""
        self.solver.th_stop = 1e-300  # (must be > 0) never stop on its own test
        self.iterations = maxiter
        for k in range(1, maxiter):
            self.solve(k)
            if self.gradient() <= tol:
                self.iterations = k
                break
        return self.iterations

    def solve_matched(self):
        return self.solve(self.iterations)


class _OneByOne:
    """Solve problems one by one, keeping each problem's best time: under
    load the sum of these bests is closer to the quiet time of the loop than
    the best of whole loops (one long loop rarely runs undisturbed)."""

    def __init__(self, solves):
        self.solves = solves
        self.best = np.full(len(solves), np.inf)

    def __call__(self):
        for i, fn in enumerate(self.solves):
            t0 = time.perf_counter()
            fn()
            self.best[i] = min(self.best[i], time.perf_counter() - t0)


def _in_jit(fn, args, reps=20):
    """Seconds per call of ``fn(*args)`` inside one jitted loop of ``reps`` calls
    (no dispatch); each call depends on the last through a zero-size nudge of
    ``args[0]`` and every output is used, so XLA can neither hoist nor drop it."""

    def looped(args):
        def body(_, c):
            first, rest = args[0], args[1:]
            first = jax.tree.map(lambda a: a + c * 1e-300, first)
            out = fn(first, *rest)
            used = sum(jnp.sum(leaf) for leaf in jax.tree.leaves(out))
            return c + 0.0 * used

        return jax.lax.fori_loop(0, reps, body, jnp.zeros(()))

    f = jax.jit(looped)
    return _best_time(lambda: jax.block_until_ready(f(args)), 3) / reps


def _profile(task, variant, x0s, sp):
    """Where one iteration's time goes: its parts, for one problem and for
    ``len(x0s)`` vmapped, timed inside jit (:func:`_in_jit`)."""
    p, params = task.problem, task.params
    config = SolverConfig(variant, max_iterations=MAX_IT)
    e = VARIANTS[variant]
    inf = jnp.full(2, jnp.inf)
    init, iterate, _ = solver_steps(p, config, params, sp, x0s.dtype)
    U = jnp.zeros((T, 2))

    def start(x0):  # the state after one iteration (a typical nominal), and
        s = iterate(init(x0, U))  # its expansion
        return s, linearize(p, s.X, s.U, params, e)

    states, lins = jax.jit(jax.vmap(start))(x0s)
    bwds = jax.vmap(
        lambda s, lin: backward_pass(lin, s.U, 0.0, 0.0, -inf, inf, s.U, e)
    )(states, lins)

    def trial(k, s, K):
        Xn, Un = forward_pass(p, s.X, s.U, k, K, 1.0, params, -inf, inf, False)
        return trajectory_cost(p, Xn, Un, params)

    parts = {
        "linearize": (
            lambda U, X: linearize(p, X, U, params, e),
            lambda s, lin, b: (s.U, s.X),
        ),
        "backward pass": (  # (U enters the box-QP only: nudge lin)
            lambda lin, U: backward_pass(lin, U, 0.0, 0.0, -inf, inf, U, e),
            lambda s, lin, b: (lin, s.U),
        ),
        "one line-search trial": (trial, lambda s, lin, b: (b.k, s, b.K)),
    }
    rows = []
    for name, (fn, pick) in parts.items():
        one = pick(*jax.tree.map(lambda a: a[0], (states, lins, bwds)))
        many = pick(states, lins, bwds)
        rows.append((name, _in_jit(fn, one), _in_jit(jax.vmap(fn), many)))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--problems", type=int, default=100)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args(argv)
    try:
        import crocoddyl as croc
    except ImportError as e:
        print(f"crocoddyl is not importable ({e}); pip install -e '.[bench]'")
        return 1

    task = unicycle(horizon=T)
    rng = np.random.default_rng(0)
    X0 = np.concatenate([task.x0[None], rng.uniform(-1, 1, (args.problems - 1, 3))])
    Xb = jnp.asarray(X0)
    # crocoddyl's start is in its problem: pijax's is not indexed in the
    # timed call (indexing Xb there, a dispatch and a wait, took 0.2 ms)
    x0 = Xb[0]
    U0 = jnp.zeros((T, 2))
    sp = solver_params()  # the library's defaults
    tight = solver_params(tol_fun=1e-14, tol_grad=1e-10)
    crocs = [Croc(croc, x) for x in X0]
    ref = crocs[0].solve()
    croc_it, croc_cost = ref.iter, ref.cost
    # each start solved once: its cost, iterations, and where crocoddyl's stop
    # (expected improvement < 1e-9) leaves the gradient (max |Q_u| of its last
    # backward pass, against pijax's certificate)
    solved = [c.solve() for c in crocs]
    croc_costs = np.array([s.cost for s in solved])
    croc_its = np.array([s.iter for s in solved])
    croc_grad = np.array([max(np.abs(q).max() for q in s.Qu) for s in solved])
    print(
        f"crocoddyl DDP: {croc_it} iterations from x0 = {X0[0]}, cost "
        f"{croc_cost:.10f}; {args.problems} problems: iterations median "
        f"{int(np.median(croc_its))} max {int(croc_its.max())} total "
        f"{int(croc_its.sum())}; it stops at max |Q_u| {croc_grad.min():.1e} to "
        f"{croc_grad.max():.1e} (median {np.median(croc_grad):.1e}): above pijax's "
        f"tol_grad {float(sp.tol_grad):.0e} on {int(np.sum(croc_grad > sp.tol_grad))}"
    )

    # the same starts solved to pijax's accuracy: crocoddyl stopped (by an
    # oracle, free of charge) at the first iteration whose final point meets
    # pijax's gradient tolerance; pijax pays for its certifying pass
    matched = [Croc(croc, x) for x in X0]
    match_its = np.array([c.matched(float(sp.tol_grad), MAX_IT) for c in matched])
    print(
        f"crocoddyl DDP stopped at max |Q_u| <= {float(sp.tol_grad):.0e} (pijax's "
        f"tol_grad): {match_its[0]} iterations from x0; {args.problems} problems: "
        f"median {int(np.median(match_its))} max {int(match_its.max())} total "
        f"{int(match_its.sum())}"
    )

    ok, summary = True, {}
    for variant in ("ilqr", "ddp"):
        solver = make_solver(task.problem, SolverConfig(variant, max_iterations=MAX_IT))
        vmapped = jax.jit(jax.vmap(solver, in_axes=(0, None, None, None)))
        batch = make_batch_solver(
            task.problem, SolverConfig(variant, max_iterations=MAX_IT)
        )
        one = jax.block_until_ready(solver(Xb[0], U0, task.params, sp))
        out = jax.block_until_ready(batch(Xb, U0, task.params, sp))
        best = jax.block_until_ready(vmapped(Xb, U0, task.params, tight))
        cost = np.asarray(out.cost)
        croc_agree = np.abs(cost - croc_costs) <= RTOL * np.abs(croc_costs)
        self_agree = np.abs(cost - np.asarray(best.cost)) <= RTOL * np.abs(best.cost)
        statuses = {
            STATUS_NAMES[s]: int(np.sum(np.asarray(out.status) == s))
            for s in np.unique(np.asarray(out.status))
        }
        single = _best_times(
            {
                "croc": lambda: crocs[0].solve(),
                "croc_matched": matched[0].solve_matched,
                "pijax": lambda f=solver: jax.block_until_ready(
                    f(x0, U0, task.params, sp)
                ),
            },
            4 * args.reps,
        )
        croc_loop = _OneByOne([c.solve for c in crocs])
        matched_loop = _OneByOne([c.solve_matched for c in matched])
        pijax_loop = _OneByOne(
            [
                lambda f=solver, x=x: jax.block_until_ready(f(x, U0, task.params, sp))
                for x in Xb
            ]
        )
        many = _best_times(
            {
                "croc": croc_loop,
                "croc_matched": matched_loop,
                "batched": lambda f=batch: jax.block_until_ready(
                    f(Xb, U0, task.params, sp).cost
                ),
                "loop": pijax_loop,
            },
            args.reps,
        )
        t_cr, t_pj = single["croc"], single["pijax"]
        t_pjb = many["batched"]
        # the loops' sums of per-problem bests (<= their best whole loops)
        t_crb, t_loop = croc_loop.best.sum(), pijax_loop.best.sum()
        t_crm, t_crmb = single["croc_matched"], matched_loop.best.sum()
        t_vmap = _best_time(
            lambda f=vmapped: jax.block_until_ready(f(Xb, U0, task.params, sp)),
            1,
        )
        it = np.asarray(out.iterations)
        print(
            f"pijax {variant}: {int(one.iterations)} iterations from x0 "
            f"({STATUS_NAMES[int(one.status)]}), cost {float(one.cost):.10f}; "
            f"{args.problems} problems: iterations median {int(np.median(it))} "
            f"max {int(it.max())} total {int(it.sum())}, statuses {statuses}"
        )
        print(
            f"  cost agrees (rel. {RTOL:g}) with crocoddyl on "
            f"{int(croc_agree.sum())}/{args.problems}, with its own tight solve "
            f"on {int(self_agree.sum())}/{args.problems}"
        )
        for i in np.flatnonzero(~croc_agree):
            print(
                f"    start {X0[i]}: pijax {cost[i]:.8f} crocoddyl "
                f"{croc_costs[i]:.8f} (tight pijax {float(best.cost[i]):.8f})"
            )
        print(
            f"  one problem {1e3 * t_pj:.3f} ms (x{t_pj / t_cr:.2f} crocoddyl's "
            f"{1e3 * t_cr:.3f} ms); {args.problems} batched {1e3 * t_pjb:.2f} ms "
            f"(x{t_pjb / t_crb:.2f} crocoddyl one by one, {1e3 * t_crb:.2f} ms, "
            f"best loop {1e3 * many['croc']:.2f} ms; x{t_pjb / t_loop:.2f} a pijax "
            f"loop of {1e3 * t_loop:.1f} ms, best loop {1e3 * many['loop']:.1f} "
            f"ms; a plain vmap, all problems to the slowest one's count, "
            f"{1e3 * t_vmap:.1f} ms)"
        )
        print(
            f"  at equal accuracy: one problem x{t_pj / t_crm:.2f} crocoddyl's "
            f"{1e3 * t_crm:.3f} ms; {args.problems} batched x{t_pjb / t_crmb:.2f} "
            f"crocoddyl one by one, {1e3 * t_crmb:.2f} ms"
        )
        ok &= bool(croc_agree.all() or variant == "ddp") and bool(self_agree.all())
        ok &= bool(croc_agree[0])
        summary[variant] = (
            int(one.iterations),
            int(croc_agree.sum()),
            t_pj / t_cr,
            t_pjb / t_crb,
            t_pjb / t_loop,
            t_pj / t_crm,
            t_pjb / t_crmb,
        )
        if args.profile:
            t1, tb = t_pj / int(one.iterations), t_vmap / int(it.max())
            rows = [("an iteration (solve)", t1, tb)]  # vmap: slowest's count
            for name, t1, tb in rows + _profile(task, variant, Xb, sp):
                print(
                    f"  profile {name:22s} one {1e3 * t1:7.3f} ms, "
                    f"{args.problems} vmapped {1e3 * tb:7.3f} ms "
                    f"({1e3 * tb / args.problems:.4f} ms a problem)"
                )

    il, dd = summary["ilqr"], summary["ddp"]
    print(
        f"RESULT iterations ilqr {il[0]} ddp {dd[0]} crocoddyl {croc_it}; "
        f"costs agree with crocoddyl ilqr {il[1]}/{args.problems} ddp "
        f"{dd[1]}/{args.problems}; time ratio pijax/crocoddyl ilqr single "
        f"{il[2]:.2f} batched {il[3]:.2f} (batched/loop {il[4]:.2f}), ddp single "
        f"{dd[2]:.2f} batched {dd[3]:.2f} (batched/loop {dd[4]:.2f}); at equal "
        f"accuracy (crocoddyl {match_its[0]} iterations, stopped at max |Q_u| <= "
        f"{float(sp.tol_grad):.0e}) ilqr single {il[5]:.2f} batched {il[6]:.2f}, "
        f"ddp single {dd[5]:.2f} batched {dd[6]:.2f}"
    )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
