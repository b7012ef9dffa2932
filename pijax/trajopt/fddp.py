"""Feasibility-driven DDP (FDDP; Mastalli et al. 2020) and its box-QP form.

    solver = make_solver(problem, SolverConfig(variant="fddp"))
    result = solver(x0, U0, params, solver_params(), X0)   # X0: [T+1, n] guess

Multiple shooting: the iterate is a state trajectory ``X`` *and* controls
``U`` that need not agree; the defects (gaps)

    f_0 = x0 - X_0 (0 here: X_0 is set to x0),  f_{t+1} = step(X_t, U_t) - X_{t+1}

are closed during the solve. One iteration:

* Backward pass of the Gauss-Newton model (iLQR's, thesis Table 2.1) of
  ``dx_{t+1} = A dx_t + B du_t + f_{t+1}``: the value gradient of each node is
  taken at the end of the incoming interval, ``V_x + V_xx f``
  (:func:`~pijax.trajopt.backward.backward_pass`'s ``gaps``). With control
  bounds (``box="boxqp"``, crocoddyl's ``SolverBoxFDDP``) the box-QP gives the
  gains only once the trajectory is feasible; before, the gains are
  unconstrained and the roll-out clamps the controls (as crocoddyl).
* Nonlinear roll-out with the gaps scaled by ``1 - alpha``:
  ``u_t = U_t + alpha k_t + K_t (x_t - X_t)``,
  ``x_{t+1} = step(x_t, u_t) - (1 - alpha) f_{t+1}``, so a full step closes
  every gap and a step ``alpha`` leaves ``(1 - alpha) f``.
* Expected improvement with gaps (crocoddyl's ``updateExpectedImprovement`` /
  ``expectedImprovement``): with ``dg = sum_t Q_u^T(-k_t) - sum_t V_x,t^T
  f_t``, ``dq = -sum_t k_t^T H_t k_t + sum_t f_t^T V_xx,t f_t`` and, after the
  trial, ``dv = sum_t f_t^T V_xx,t (x_t - X_t)``, the model's reduction at
  step ``alpha`` is ``alpha (d_0 + alpha d_1 / 2)`` with ``d_0 = dg + dv``,
  ``d_1 = dq - 2 dv``. A trial is accepted where the model expects a
  reduction and the cost really falls by at least ``accept_ratio`` of it, or,
  while the gaps are open, where the model expects an increase (closing gaps
  can cost) and the cost rises by less than ``_ACCEPT_NEGATIVE`` (2,
  crocoddyl's ``th_acceptnegstep``) times the expected increase.
* The trajectory is feasible once a full step was accepted (or from the
  start, without a state guess: the roll-out of ``U0``, single shooting).

Convergence: the certificate of the other variants (``pijax.trajopt.solver``:
minimal regularisation, expected reduction of a full step at most
``tol_fun |J|``, ``max |Q_u|`` projected onto the box at most ``tol_grad``),
checked only on a feasible trajectory (crocoddyl's ``was_feasible`` rule), so
a ``converged`` FDDP solution is a local optimum of the single-shooting problem
like every other variant's. The statuses and the ``mu`` schedule are the
other variants' (``max_iterations``, ``stalled``: no step decreases the cost
any more while feasible, or ``mu`` past its cap; ``diverged``). One backward
pass per trip of the solver's loop, as for ``ilqr``.

Why no noisy FDDP (iLQG / SDDP terms): the noise terms of thesis eqs 2.54-2.59
/ 8.6-8.7 expand the expected cost of ``x_{k+1} = f + c xi`` around a nominal
trajectory *of the dynamics*; with open gaps the nominal is not one, and once
the gaps are closed (the first accepted full step) FDDP's iteration is
iLQR's. So the noisy variants are run from an FDDP solution instead: its
controls warm-start ``ilqg`` / ``sddp`` (single shooting, feasible).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from pijax.trajopt import loop
from pijax.trajopt.backward import backward_pass
from pijax.trajopt.derivatives import Linearization, linearize
from pijax.trajopt.linalg import mv
from pijax.trajopt.problem import Problem, rollout, step, trajectory_cost

# crocoddyl's th_acceptnegstep: while the gaps are open, a trial whose cost
# rises by less than this times the model's expected increase is accepted.
_ACCEPT_NEGATIVE = 2.0


class FDDPState(NamedTuple):
    """The FDDP loop state (one problem; a batch carries a leading axis)."""

    X: jax.Array  # [T+1, n] shooting nodes
    U: jax.Array  # [T, m]
    gaps: jax.Array  # [T+1, n] defects f_t (0 where feasible)
    feasible: jax.Array  # [] bool: every gap closed
    lin: Linearization | None  # carried only where dear (host / MJX)
    k: jax.Array | None  # (None: recomputed in finish)
    K: jax.Array | None  # (None: recomputed in finish)
    Vxx: jax.Array | None  # (None: recomputed in finish)
    mu: jax.Array
    delta: jax.Array
    cost: jax.Array
    history: jax.Array
    it: jax.Array
    done: jax.Array
    status: jax.Array
    expected: jax.Array
    grad: jax.Array
    rechecked: jax.Array


def defects(problem: Problem, X, U, params):
    """Gaps ``f: [T+1, n]`` of nodes ``X: [T+1, n]`` under ``U: [T, m]``:
    ``f_0 = 0``, ``f_{t+1} = step(X_t, U_t) - X_{t+1}``."""
    ts = jnp.arange(U.shape[0])
    nxt = jax.vmap(lambda x, u, t: step(problem, x, u, t, params))(X[:-1], U, ts)
    return jnp.concatenate([jnp.zeros_like(X[:1]), nxt - X[1:]], axis=0)


def shooting_rollout(problem: Problem, X, U, k, K, gaps, alpha, params, lower,
                     upper, clip):  # fmt: skip
    """FDDP's nonlinear roll-out from ``X_0``: ``(X_try [T+1, n], U_try [T, m])``
    with ``x_{t+1} = step(x_t, u_t) - (1 - alpha) f_{t+1}``."""

    def body(x, inp):
        t, xb, ub, kt, Kt, ft = inp
        u = ub + alpha * kt + mv(Kt, x - xb)
        if clip:
            u = jnp.clip(u, lower, upper)
        x_next = step(problem, x, u, t, params) - (1.0 - alpha) * ft
        return x_next, (x_next, u)

    ts = jnp.arange(U.shape[0])
    _, (Xn, Un) = jax.lax.scan(body, X[0], (ts, X[:-1], U, k, K, gaps[1:]))
    return jnp.concatenate([X[:1], Xn], axis=0), Un


def machinery(problem: Problem, config, params, sp, dtype, lean_gains=False):
    """``init(x0, U0, X0=None) -> FDDPState``, ``body(state) -> FDDPState`` and
    ``finish(state) -> TrajOptResult`` (the pieces of
    :func:`pijax.trajopt.solver.solver_steps`). With ``lean_gains`` (the batch
    solver) the gains and value Hessians are not carried but come from one
    backward pass at the final iterate in ``finish`` (for a certified
    solution the last iteration's numbers; the box-QP's warm start ``k`` is
    carried where it is used)."""
    config = config.for_problem(problem)
    expansion = config.expansion
    eps = jnp.finfo(dtype).eps
    lower, upper = problem.bounds(dtype)
    use_boxqp = config.box == "boxqp" and problem.bounded
    clip = problem.bounded and config.box != "none"
    lean = config.derivatives == "autodiff"  # recomputed, not carried
    inf = jnp.full_like(lower, jnp.inf)
    carry_K = not (lean and lean_gains)
    carry_k = carry_K or use_boxqp

    def lin_of(X, U):
        return linearize(
            problem, X, U, params, expansion, config.derivatives, config.mjx_batch_size
        )

    def init(x0, U0, X0=None) -> FDDPState:
        U0 = jnp.clip(U0, lower, upper) if clip else U0
        T, n, m = U0.shape[0], x0.shape[0], U0.shape[1]
        if X0 is None:  # single shooting: the roll-out, feasible
            X = rollout(problem, x0, U0, params)
            gaps = jnp.zeros_like(X)
            feasible = jnp.ones((), bool)
        else:
            X = jnp.asarray(X0, dtype).at[0].set(x0)
            gaps = defects(problem, X, U0, params)
            feasible = jnp.zeros((), bool)
        J0 = trajectory_cost(problem, X, U0, params)
        history = jnp.full((config.max_iterations + 1,), jnp.nan, dtype).at[0].set(J0)
        bad0 = ~jnp.isfinite(J0)
        return FDDPState(
            X=X,
            U=U0,
            gaps=gaps,
            feasible=feasible,
            lin=None if lean else lin_of(X, U0),
            k=jnp.zeros_like(U0) if carry_k else None,
            K=jnp.zeros((T, m, n), dtype) if carry_K else None,
            Vxx=jnp.zeros((T + 1, n, n), dtype) if carry_K else None,
            mu=sp.mu_init,
            delta=jnp.ones((), dtype),
            cost=J0,
            history=history,
            it=jnp.zeros((), jnp.int32),
            done=bad0,
            status=jnp.where(bad0, loop.DIVERGED, loop.MAX_ITERATIONS).astype(
                jnp.int32
            ),
            expected=jnp.full((), jnp.inf, dtype),
            grad=jnp.full((), jnp.inf, dtype),
            rechecked=jnp.zeros((), bool),
        )

    def pass_at(s: FDDPState):
        """The gap-aware backward pass at ``s``: ``(gaps used, result)``."""
        lin = lin_of(s.X, s.U) if lean else s.lin
        f = jnp.where(s.feasible, 0.0, s.gaps)
        # Box-FDDP: the box-QP once feasible, unconstrained gains before
        lo = jnp.where(s.feasible, lower, -inf)
        hi = jnp.where(s.feasible, upper, inf)
        warm = s.k if carry_k else jnp.zeros_like(s.U)
        return f, backward_pass(
            lin, s.U, s.mu, sp.eig_lambda, lo, hi, warm, expansion,
            eig_fix=config.eig_fix, use_boxqp=use_boxqp,
            boxqp_iterations=config.boxqp_iterations, unroll=config.unroll,
            gaps=f,
        )  # fmt: skip

    def body(s: FDDPState) -> FDDPState:
        live = ~s.done
        f, bwd = pass_at(s)
        mu, delta = s.mu, s.delta
        retry = live & ~bwd.ok & (s.mu <= sp.mu_max)  # one attempt per trip
        J_cur = s.cost

        # The model with gaps (module docstring), before the trial's dv.
        Vx_f = jnp.sum(bwd.Vx * f)
        fVf = jnp.einsum("ti,tij,tj->", f, bwd.Vxx, f)
        dg = -bwd.dV[0] - Vx_f
        dq = -2.0 * bwd.dV[1] + fVf
        Qu = loop.projected_gradient(bwd.Qu, s.U, lower, upper) if clip else bwd.Qu
        grad = jnp.max(jnp.abs(Qu))
        expected_full = dg + 0.5 * dq  # = -(dV0 + dV1) when feasible
        certified = (
            bwd.ok
            & s.feasible
            & (mu <= sp.mu_min)
            & (expected_full <= sp.tol_fun * jnp.abs(J_cur))
            & (grad <= sp.tol_grad)
        )
        can_step = live & bwd.ok & ~certified & (s.it < config.max_iterations)

        def trial(alpha):
            Xn, Un = shooting_rollout(
                problem, s.X, s.U, bwd.k, bwd.K, f, alpha, params, lower, upper, clip
            )
            J = trajectory_cost(problem, Xn, Un, params)
            dv = jnp.einsum("ti,tij,tj->", f, bwd.Vxx, Xn - s.X)
            model = alpha * ((dg + dv) + 0.5 * alpha * (dq - 2.0 * dv))
            actual = J_cur - J
            down = (actual > 0) & (actual >= sp.accept_ratio * model)
            up = ~s.feasible & (actual > _ACCEPT_NEGATIVE * model)
            ok = jnp.isfinite(J) & jnp.where(model >= 0, down, up)
            return Xn, Un, J, ok

        alphas = sp.alphas

        def line_search(_):
            if config.line_search == "parallel":
                Xs, Us, Js, oks = jax.vmap(trial)(alphas)
                i = jnp.argmax(oks)
                finite = jnp.any(jnp.isfinite(Js))
                return oks[i], Xs[i], Us[i], Js[i], alphas[i], finite

            def untried(c):
                return ~c[1] & (c[0] < alphas.shape[0])

            def attempt(c):
                i, _, X_, U_, J_, a_, fin = c
                Xn, Un, J, ok = trial(alphas[i])
                X_, U_, J_, a_ = jax.tree.map(
                    lambda a, b: jnp.where(ok, a, b),
                    (Xn, Un, J, alphas[i]),
                    (X_, U_, J_, a_),
                )
                return i + 1, ok, X_, U_, J_, a_, fin | jnp.isfinite(J)

            no = jnp.zeros((), bool)
            c0 = (0, no, s.X, s.U, J_cur, jnp.zeros((), dtype), no)
            _, found, X_, U_, J_, a_, fin = jax.lax.while_loop(untried, attempt, c0)
            return found, X_, U_, J_, a_, fin

        def skip(_):
            one = jnp.ones((), bool)
            return jnp.zeros((), bool), s.X, s.U, J_cur, jnp.zeros((), dtype), one

        found, X_new, U_new, J_new, a_new, any_finite = jax.lax.cond(
            can_step, line_search, skip, None
        )
        accept = can_step & found
        failed = can_step & ~found

        X = jnp.where(accept, X_new, s.X)
        U = jnp.where(accept, U_new, s.U)
        feasible = s.feasible | (accept & (a_new >= 1.0))
        gaps = jnp.where(accept, (1.0 - a_new) * f, s.gaps)
        gaps = jnp.where(feasible, 0.0, gaps)
        if lean:
            lin_next = None
        else:
            lin_next = jax.lax.cond(accept, lin_of, lambda X, U: s.lin, X, U)
        mu_pass = mu
        mu_d, delta_d = loop.mu_down(mu, delta, sp)
        mu_u, delta_u = loop.mu_up(mu, delta, sp)
        mu = jnp.where(accept, mu_d, jnp.where(failed | retry, mu_u, mu))
        delta = jnp.where(accept, delta_d, jnp.where(failed | retry, delta_u, delta))
        cost = jnp.where(accept, J_new, J_cur)
        it = s.it + can_step.astype(jnp.int32)
        slot = jnp.arange(s.history.shape[0]) == it
        history = jnp.where(slot & can_step, cost, s.history)

        # The other variants' stopping rules; "no measurable decrease" only
        # on a feasible trajectory (the model of open gaps can expect a rise).
        unresolvable = (
            failed & s.feasible & (expected_full <= 100 * eps * jnp.abs(J_cur))
        )
        recheck, capped, stuck, mu, delta = loop.stop_rule(
            failed, unresolvable, mu_pass, mu, delta, s.rechecked, sp
        )
        status = jnp.select(
            [certified, (~bwd.ok & ~retry) | (capped & ~any_finite), stuck],
            [loop.CONVERGED, loop.DIVERGED, loop.STALLED],
            loop.MAX_ITERATIONS,
        ).astype(jnp.int32)
        done = (~can_step & ~retry) | stuck
        new_bwd = live & bwd.ok
        return FDDPState(
            X=X,
            U=U,
            gaps=gaps,
            lin=lin_next,
            k=jnp.where(new_bwd, bwd.k, s.k) if carry_k else None,
            K=jnp.where(new_bwd, bwd.K, s.K) if carry_K else None,
            Vxx=jnp.where(new_bwd, bwd.Vxx, s.Vxx) if carry_K else None,
            history=history,
            it=it,
            done=s.done | done,
            **loop.kept(
                s,
                feasible=feasible,
                mu=mu,
                delta=delta,
                cost=cost,
                status=status,
                expected=expected_full,
                grad=grad,
                rechecked=(s.rechecked | recheck) & ~accept,
            ),
        )

    def finish(s: FDDPState):
        k, K, Vxx = s.k, s.K, s.Vxx
        if not carry_K:  # one backward pass at the final iterate
            _, bwd = pass_at(s)
            k, K, Vxx = bwd.k, bwd.K, bwd.Vxx
        return loop.result_of(s, k, K, Vxx)

    return init, body, finish
