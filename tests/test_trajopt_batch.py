"""Batched iLQR / DDP solves (vmap and the batch solver) on pure-JAX problems:
each problem of a batch must follow its own single solve, and the passes that
run with the batch axis last must equal each problem's own pass (float64).

Split from test_trajopt_solver.py (``--dist loadfile`` keeps a file on one
worker: two halves of the old file balance the two workers)."""

import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from pijax.envs.trajopt_tasks import pendulum, unicycle

from pijax.trajopt import (
    CONVERGED,
    Expansion,
    Problem,
    SolverConfig,
    backward_pass,
    forward_pass,
    linearize,
    make_batch_solver,
    make_solver,
    rollout,
    solver_params,
    solver_steps,
    trajectory_cost,
)


def _first_pass_ok(problem, x0, U0, params, expansion, mu=0.0) -> bool:
    """Whether the backward pass at the roll-out of ``U0`` from ``x0`` finds
    every ``Q_uu + mu I`` positive definite (a test's precondition), in one
    compiled call (op by op it took 40 s on a loaded machine, compiled 9 s)."""
    inf = jnp.full(problem.n_control, jnp.inf)

    @jax.jit
    def ok(x0, U0, params, mu):
        X = rollout(problem, x0, U0, params)
        lin = linearize(problem, X, U0, params, expansion)
        return backward_pass(lin, U0, mu, 0.0, -inf, inf, U0, expansion).ok

    return bool(ok(x0, U0, params, mu))


@functools.cache
def _four_unicycle_starts(variant):
    """Four unicycle starts (horizon 30) far from the goal, solved one by one
    and by the batch solver; computed once for the tests that compare them:
    ``(problem, params, X0, U0, sp, solver, singles, batch)``."""
    task = unicycle(horizon=30)
    p, params = task.problem, task.params
    X0 = jnp.array(
        [[-1.0, -1.0, 1.0], [0.8, -0.6, 2.0], [0.3, 0.9, -1.5], [0.0, 0.5, 3.0]]
    )
    U0, sp = jnp.zeros((30, 2)), solver_params()
    solver = make_solver(p, SolverConfig(variant))
    singles = [solver(X0[i], U0, params, sp) for i in range(4)]
    batch = make_batch_solver(p, SolverConfig(variant))(X0, U0, params, sp)
    return p, params, X0, U0, sp, solver, singles, batch


def test_vmap_over_start_states_matches_single_solves():
    """``vmap`` of the solver and the batch solver (regrouped when the batch
    can shrink, or every 2 trips) give each start's own solve."""
    # the four starts of the batch tests below, compiled once for all of them
    # (their iLQR solves take 8, 12, 17 and 11 iterations: regroups happen)
    p, params, X0, U0, sp, solver, singles, compact = _four_unicycle_starts("ilqr")
    batch = jax.vmap(solver, in_axes=(0, None, None, None))(X0, U0, params, sp)
    for i in range(4):
        single = singles[i]
        np.testing.assert_allclose(batch.U[i], single.U, atol=1e-10)
        assert int(batch.iterations[i]) == int(single.iterations)
    assert np.all(np.asarray(batch.status) == CONVERGED)
    assert len(set(np.asarray(batch.iterations).tolist())) > 2  # regroups happen
    # each problem only as long as it needs (4 -> 2 -> 1 with padding copies,
    # or every 2 trips): the same solutions
    chunked = make_batch_solver(p, SolverConfig("ilqr"), chunk=2)
    for out in (compact, chunked(X0, U0, params, sp)):
        np.testing.assert_allclose(out.U, batch.U, atol=1e-9)
        np.testing.assert_allclose(out.cost, batch.cost, rtol=1e-12)
        assert np.all(np.asarray(out.status) == CONVERGED)
        its = np.asarray(out.iterations) - np.asarray(batch.iterations)
        assert np.abs(its).max() <= 1


def test_batched_ddp_regularisation_matches_single_solves():
    """DDP far from the optimum needs its Gauss-Newton fallback and larger mu;
    in a batch the regularisation loop runs once for all problems (one model
    per attempt): each problem must still follow its own solve exactly."""
    p, params, X0, U0, sp, solver, singles, compact = _four_unicycle_starts("ddp")
    # the precondition: the full model at the start is not positive definite
    assert not _first_pass_ok(p, X0[0], U0, params, Expansion(2, 0), sp.mu_init)
    batch = jax.vmap(solver, in_axes=(0, None, None, None))(X0, U0, params, sp)
    for i in range(4):
        single = singles[i]
        assert int(single.status) == CONVERGED
        for out in (batch, compact):
            assert int(out.iterations[i]) == int(single.iterations)
            assert float(out.mu[i]) == pytest.approx(float(single.mu), rel=1e-12)
            np.testing.assert_allclose(out.U[i], single.U, atol=1e-9)
            np.testing.assert_allclose(out.cost[i], single.cost, rtol=1e-12)


@pytest.mark.parametrize("variant", ["ilqr", "ddp"])
def test_batch_line_search_takes_one_trial_a_trip_and_follows_each_problem(variant):
    """The batch solver's sequential line search runs one trial per trip of
    its loop: a rejected trial's search goes on at the next trip with the
    next step size. The precondition (searches that went on) is read from the
    batch's state; each problem must still take its own solve's steps: the
    same iterations, cost history (one entry per iteration, not per trip),
    mu, controls and status. A trip leaves a finished problem's state as it
    is (bitwise), whatever the state."""
    p, params, X0, U0, sp, _, singles, out = _four_unicycle_starts(variant)
    config = SolverConfig(variant)
    init, body, _ = solver_steps(p, config, params, sp, X0.dtype, lean_gains=True)
    state = jax.jit(jax.vmap(lambda x0: init(x0, U0)))(X0)
    trip = jax.jit(jax.vmap(body))
    went_on = np.zeros(4, bool)
    for t in range(40):
        state = trip(state)
        went_on |= np.asarray(state.trial) > 0
        if t == 2:  # mid-solve: problem 0 marked finished must stay as it is
            # (the batch keeps finished problems by the iteration's own selects)
            held = state._replace(done=state.done.at[0].set(True))
            after = trip(held)
            for a, b in zip(jax.tree.leaves(held), jax.tree.leaves(after), strict=True):
                np.testing.assert_array_equal(np.asarray(a)[0], np.asarray(b)[0])
            assert int(after.it[1]) > int(held.it[1])  # the others go on
    assert went_on.sum() >= 2
    for i in range(4):
        single = singles[i]
        assert int(out.iterations[i]) == int(single.iterations)
        assert int(out.status[i]) == int(single.status) == CONVERGED
        np.testing.assert_allclose(
            out.cost_history[i], single.cost_history, rtol=1e-12
        )  # (NaN where the other is NaN)
        assert float(out.mu[i]) == pytest.approx(float(single.mu), rel=1e-12)
        np.testing.assert_allclose(out.U[i], single.U, atol=1e-9)


def test_ilqr_raises_mu_across_trips_where_its_model_is_not_convex():
    """A double-well control cost (l_uu = 3u^2 - 1 < 0 at u = 0): iLQR's first
    passes fail until mu is raised, one attempt per trip of the solver's loop
    (not an iteration). At the optimum the search finds no decrease at the
    raised mu; the certificate is then rechecked at mu = 0 (PD there) instead
    of ending stalled. The solve must converge to a stationary point (gradient
    of the rolled-out cost by autodiff), with the iterations in the history,
    and batched solves must follow each problem's own."""
    horizon = 15
    problem = Problem(
        dynamics=lambda x, u, t, p: x + 0.1 * u,
        cost=lambda x, u, t, p: (0.5 * x @ x + 0.25 * (u @ u - 1.0) ** 2) / 0.1,
        terminal_cost=lambda x, p: 5.0 * x @ x,
        n_state=1,
        n_control=1,
        horizon=horizon,
        dt=0.1,
        discrete=True,
    )
    U0, sp = jnp.zeros((horizon, 1)), solver_params()
    x0s = jnp.asarray([[0.5], [-0.2], [1.5]])
    assert not _first_pass_ok(problem, x0s[0], U0, {}, Expansion(1, 0))
    solver = make_solver(problem, SolverConfig("ilqr", max_iterations=100))
    batch = make_batch_solver(problem, SolverConfig("ilqr", max_iterations=100))(
        x0s, U0, {}, sp
    )

    @jax.jit  # compiled once for the three starts
    def gradient(U, x0):
        return jax.grad(
            lambda U: trajectory_cost(problem, rollout(problem, x0, U, {}), U, {})
        )(U)

    for i in range(3):
        res = solver(x0s[i], U0, {}, sp)
        assert int(res.status) == CONVERGED
        its = int(res.iterations)
        hist = np.asarray(res.cost_history)
        assert np.isfinite(hist[: its + 1]).all() and np.isnan(hist[its + 1 :]).all()
        assert float(jnp.max(jnp.abs(gradient(res.U, x0s[i])))) < 1e-5
        assert int(batch.iterations[i]) == its
        np.testing.assert_allclose(batch.U[i], res.U, atol=1e-9)


def test_vmapped_line_search_trial_runs_batch_last_and_equals_each_problem():
    """Under vmap a line-search trial (closed-loop rollout and its cost) runs
    once with the batch axis last; with clipped controls, per-problem step
    sizes and a nested vmap over step sizes (the parallel line search) it must
    give each problem's own rollout and cost."""
    from pijax.trajopt.solver import _trial

    task = pendulum(horizon=30)
    p, params = task.problem, task.params
    lower, upper = p.bounds(jnp.float64)
    rng = np.random.default_rng(5)
    U = jnp.asarray(rng.normal(0.0, 3.0, (4, 30, 1)))  # beyond the +-2 Nm box
    x0 = jnp.asarray(rng.uniform(-1, 1, (4, 2)))
    X = jax.vmap(lambda x, u: rollout(p, x, u, params))(x0, U)
    k = jnp.asarray(rng.normal(0.0, 1.0, (4, 30, 1)))
    K = jnp.asarray(rng.normal(0.0, 1.0, (4, 30, 1, 2)))
    alphas = jnp.asarray([1.0, 0.5, 0.25, 0.1])

    def trial(X, U, k, K, alpha):
        return _trial(p, X, U, k, K, alpha, params, lower, upper, True)

    per_alpha = jax.jit(jax.vmap(trial))(X, U, k, K, alphas)
    nested = jax.jit(
        jax.vmap(jax.vmap(trial, in_axes=(None, None, None, None, 0)),
                 in_axes=(0, 0, 0, 0, None))
    )(X, U, k, K, alphas)  # fmt: skip

    @jax.jit  # the reference: one problem's rollout and cost, compiled once
    def reference(X, U, k, K, alpha):
        Xn, Un = forward_pass(p, X, U, k, K, alpha, params, lower, upper, True)
        return Xn, Un, trajectory_cost(p, Xn, Un, params)

    for i in range(4):
        for j, out in ((i, per_alpha), (None, nested)):
            for a in range(4) if j is None else (i,):
                Xn, Un, J = reference(X[i], U[i], k[i], K[i], alphas[a])
                got = [o[i] if j is not None else o[i, a] for o in out]
                assert np.all(np.abs(np.asarray(got[1])) <= 2.0 + 1e-12)
                np.testing.assert_allclose(got[0], Xn, rtol=1e-12, atol=1e-12)
                np.testing.assert_allclose(got[1], Un, rtol=1e-12, atol=1e-12)
                np.testing.assert_allclose(got[2], J, rtol=1e-12)


def test_vmapped_backward_pass_runs_batch_last_and_equals_each_problem():
    """Under vmap the iLQR / DDP pass runs with the batch axis last (one pass
    for the batch); it must give each problem's own pass, per-problem mu and
    Gauss-Newton weight included, and flag a non-positive-definite problem."""
    task = unicycle(horizon=20)
    p, params = task.problem, task.params
    rng = np.random.default_rng(3)
    U = jnp.asarray(rng.normal(0.0, 0.5, (3, 20, 2)))
    x0 = jnp.asarray(rng.uniform(-1, 1, (3, 3)))
    inf = jnp.full(2, jnp.inf)
    for expansion, mus in (
        (Expansion(1, 0), [0.0, 0.1, 1.0]),
        (Expansion(2, 0), [1e-3, 3.0, 30.0]),
    ):
        newton = jnp.asarray([1.0, 0.0, 1.0])

        def one(x0, U, mu, w, expansion=expansion):
            lin = linearize(p, rollout(p, x0, U, params), U, params, expansion)
            return backward_pass(lin, U, mu, 0.0, -inf, inf, U, expansion, newton=w)

        batched = jax.jit(jax.vmap(one))(x0, U, jnp.asarray(mus), newton)
        # the same pass called on arrays with the batch axis already last
        # (lanes: how the batched DDP retries run it), outputs batch-last
        lins = jax.vmap(
            lambda x0, U, e=expansion: linearize(
                p, rollout(p, x0, U, params), U, params, e
            )
        )(x0, U)
        last = jax.tree.map(lambda a: jnp.moveaxis(a, 0, -1), (lins, U))
        lanes = jax.jit(
            lambda lin, U, mu, w, e=expansion: backward_pass(
                lin, U, mu, 0.0, -inf, inf, U, e, newton=w, lanes=True
            )
        )(*last, jnp.asarray(mus), newton)
        lanes = jax.tree.map(lambda a: jnp.moveaxis(a, -1, 0), lanes)
        for name in ("k", "K", "dV", "Vx", "Vxx", "Qu", "ok"):
            np.testing.assert_array_equal(
                getattr(lanes, name), getattr(batched, name), err_msg=name
            )
        for i in range(3):
            ref = jax.jit(one)(x0[i], U[i], mus[i], newton[i])
            assert bool(batched.ok[i]) == bool(ref.ok)
            if not bool(ref.ok):
                continue
            for name in ("k", "K", "dV", "Vx", "Vxx", "Qu"):
                np.testing.assert_allclose(
                    getattr(batched, name)[i], getattr(ref, name), rtol=1e-11,
                    atol=1e-12, err_msg=name,
                )  # fmt: skip
        # DDP at mu = 1e-3 from random controls has an indefinite Q_uu + mu I
        # (a failure the batch must report for that problem alone)
        expected = (
            [True, True, True] if expansion.dynamics_order == 1 else [False, True, True]
        )
        assert np.asarray(batched.ok).tolist() == expected
    # only that pass takes trailing batch axes: the box-QP's does not
    with pytest.raises(ValueError, match="lanes"):
        backward_pass(*last, 0.0, 0.0, -inf, inf, last[1], Expansion(1, 0),
                      use_boxqp=True, lanes=True)  # fmt: skip


def test_stepwise_expansion_pass_equals_the_pass_on_stored_derivatives():
    """The lean solver leaves the autodiff expansion to the backward pass,
    which computes each step's terms where it reaches them (no stored
    ``[T, ...]`` derivatives). For iLQR and DDP (second-order terms), at
    several mu, one problem (4 steps a trip) and a batch (axis last), with a
    box-QP pass too, it must give what the pass on ``linearize``'s arrays
    gives."""
    from pijax.trajopt.derivatives import step_terms, stepwise

    task = pendulum(horizon=25, dynamics="jax")
    p, params = task.problem, task.params
    lower, upper = p.bounds(jnp.float64)
    rng = np.random.default_rng(11)
    U = jnp.asarray(rng.normal(0.0, 1.0, (3, 25, 1)))
    x0 = jnp.asarray(rng.uniform(-1, 1, (3, 2)))
    X = jax.vmap(lambda x, u: rollout(p, x, u, params))(x0, U)
    mus = jnp.asarray([0.0, 0.3, 3.0])
    for expansion in (Expansion(1, 0), Expansion(2, 0)):
        for boxqp in (False, True):

            def stored(X, U, mu, e=expansion, b=boxqp):
                lin = linearize(p, X, U, params, e)
                return backward_pass(lin, U, mu, 0.0, lower, upper, U, e, use_boxqp=b)

            def steps(X, U, mu, e=expansion, b=boxqp):
                return backward_pass(
                    stepwise(p, X, params), U, mu, 0.0, lower, upper, U, e,
                    use_boxqp=b, step_terms=step_terms(p, e),
                )  # fmt: skip

            batched = [jax.jit(jax.vmap(f))(X, U, mus) for f in (stored, steps)]
            for i in range(3):
                one = [jax.jit(f)(X[i], U[i], mus[i]) for f in (stored, steps)]
                assert bool(one[0].ok) == bool(one[1].ok) == bool(batched[1].ok[i])
                for name in ("k", "K", "dV", "Vx", "Vxx", "Qu"):
                    ref = getattr(one[0], name)
                    for got in (getattr(one[1], name), getattr(batched[1], name)[i]):
                        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14,
                                                   err_msg=name)  # fmt: skip
                    np.testing.assert_allclose(getattr(batched[0], name)[i], ref,
                                               rtol=1e-11, atol=1e-13)  # fmt: skip
