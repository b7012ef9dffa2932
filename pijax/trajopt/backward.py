"""The one SDDP backward pass; iLQR, iLQG and DDP are its special cases.

Thesis eq. 2.89 (with 2.92 the deterministic DDP part, 8.6-8.7 the iLQG part):

    Q_x  = l_x  + A^T V_x + S~            (+ noise, first order)
    Q_u  = l_u  + B^T V_x + U~
    Q_xx = l_xx + A^T V_xx A + F + F~ + M  (F: 2nd-order dynamics, M: 2nd-order noise)
    Q_ux = l_ux + B^T V_xx A + L + L~ + N
    Q_uu = l_uu + B^T V_xx B + Z + Z~ + G

Which groups are present is set by :class:`~pijax.trajopt.derivatives.Expansion`
(thesis Table 2.1): ``dynamics_order=2`` adds F, L, Z (eqs 2.44-2.46);
``noise_order>=1`` adds the tilde terms (eqs 2.54-2.59); ``noise_order=2`` adds
M, N, G (eqs 2.70-2.80). Additive noise has zero noise derivatives, so every
noise term except the constant gamma vanishes and the gains are the
deterministic ones (thesis 2.3). Noise columns ``c_i = sqrt(dt) F_i`` have unit
covariance (the thesis's sigma^2 is folded into ``F``).

Regularisation (crocoddyl's control regularisation): ``H = Q_uu + mu I``,
optionally followed by the thesis's eigenvalue fix of H (8.2: clamp negative
eigenvalues, add lambda). The gains, the value update and the expected
reduction all use the same H, so ``V`` is the exact value of the regularised
local model (the consistency Tassa, Erez & Todorov 2012 ask for; using the
unregularised ``Q_uu`` in the value update lets ``V_xx`` lose definiteness far
from the optimum). Noise terms see the positive semi-definite part of ``V_xx``
(eigenvalues clipped at 0), so the noise term of the expected cost,
``1/2 c^T V_xx c``, is never negative and a non-negative problem keeps a
non-negative expected cost. Box controls are handled by the projected-Newton
box-QP with zero feedback on clamped directions (Tassa, Mansard & Todorov
2014).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from pijax.trajopt.boxqp import box_qp
from pijax.trajopt.derivatives import Expansion, Linearization, expand_steps
from pijax.trajopt.linalg import (
    UNROLL_MAX,
    batch_last,
    chol_solve,
    eye,
    mm,
    mv,
    quad,
    tr,
)

# Time steps per trip of the backward pass's loop where ``unroll`` is None (the
# solver's default): iLQR's and DDP's pass (no box-QP, eigenvalue fix or noise
# terms) 4 for one problem and 1 for a batch run with its axis last, every
# other scan 1. Measured on one thread, in one process, against 1: one
# unicycle solve (T = 100) -21 % (ilqr) and -16 % (ddp), pendulum (T = 200)
# -3 % and -1 %; every scan at 8 or 10 no gain or a loss; batched (100
# unicycle problems) every scan at 2 to 10 was 0 to 20 % slower. Unrolling
# costs compile time: every scan at 4 (forward passes, box-QP and noisy
# passes too) doubled first calls (pendulum ilqr 7.0 -> 13.9 s, sddp with
# box-QP 22.5 -> 39.8 s) and the test suite's time (386 -> 611 s); this
# default leaves them as they were.
UNROLL_ONE, UNROLL_BATCHED = 4, 1


class BackwardResult(NamedTuple):
    """The result of one backward pass.

    Attributes:
        k: feedforward ``[T, m]`` (thesis ``l_k = -H^-1 g``).
        K: feedback gains ``[T, m, n]`` (thesis ``L_k = -H^-1 G``).
        dV: expected-improvement coefficients ``[2]``: the cost changes by
            ``alpha dV[0] + alpha^2 dV[1]`` for step size ``alpha``.
        Vx: value gradients ``[T+1, n]``.
        Vxx: value Hessians ``[T+1, n, n]`` (thesis ``S_k``).
        free: unclamped control dims ``[T, m]``.
        ok: every regularised ``Q_uu`` was positive definite.
        Qu: control gradients of the Q-function ``[T, m]`` (at the nominal
            trajectory: the gradient of the cost with respect to ``U``).
    """

    k: jax.Array
    K: jax.Array
    dV: jax.Array
    Vx: jax.Array
    Vxx: jax.Array
    free: jax.Array
    ok: jax.Array
    Qu: jax.Array


def psd_part(S):
    """``S`` with negative eigenvalues set to 0 (symmetric ``[n, n]``)."""
    d, V = jnp.linalg.eigh(0.5 * (S + S.T))
    return (V * jnp.maximum(d, 0.0)) @ V.T


def q_terms(lin_t: Linearization, Vx, Vxx, expansion: Expansion, newton=1.0):
    """Eq. 2.89 at one step: ``(Qx, Qu, Qxx, Qux, Quu)`` from ``V_{k+1}``.

    ``newton`` multiplies the second-order dynamics and noise terms (F, L, Z
    and M, N, G): 1 for the full expansion, 0 for its Gauss-Newton model.
    """
    A, B = lin_t.fx, lin_t.fu
    n = A.shape[0]
    if A.ndim == 2:  # one problem: F = [A B], three products (F^T V_x, V_xx F
        # and F^T (V_xx F)) instead of seven, the same sums in the same order:
        # XLA:CPU makes a kernel of each product, which is most of a small
        # pass's time (with the update's [k K]^T Q_ux below, one unicycle solve
        # 8-11 % faster for ilqr and ddp, in one process). With trailing batch
        # axes the stacked products were 15 % slower (100 batched problems).
        F = jnp.concatenate([A, B], axis=1)  # [n, n + m]
        FtV = mv(tr(F), Vx)
        FtVF = mm(tr(F), mm(Vxx, F))
        Qx = lin_t.lx + FtV[:n]
        Qu = lin_t.lu + FtV[n:]
        Qxx = lin_t.lxx + FtVF[:n, :n]
        Qux = lin_t.lux + FtVF[n:, :n]
        Quu = lin_t.luu + FtVF[n:, n:]
    else:
        Qx = lin_t.lx + mv(tr(A), Vx)
        Qu = lin_t.lu + mv(tr(B), Vx)
        VA, VB = mm(Vxx, A), mm(Vxx, B)
        Qxx = lin_t.lxx + mm(tr(A), VA)
        Qux = lin_t.lux + mm(tr(B), VA)
        Quu = lin_t.luu + mm(tr(B), VB)
    if expansion.dynamics_order >= 2:
        # F, L, Z of eqs 2.44-2.46: sum_j V_x,j times the Hessian of step j.
        w = newton * Vx
        w = w.reshape(w.shape[:1] + (1, 1) + w.shape[1:])
        Qxx = Qxx + jnp.sum(w * lin_t.fxx, axis=0)
        Qux = Qux + tr(jnp.sum(w * lin_t.fxu, axis=0))
        Quu = Quu + jnp.sum(w * lin_t.fuu, axis=0)
    if expansion.noise_order >= 1 and lin_t.c is not None:
        c, cx, cu = lin_t.c, lin_t.cx, lin_t.cu
        Vxx = psd_part(Vxx)  # the noise term 1/2 c^T V_xx c stays >= 0
        Sc = Vxx @ c  # [n, p]
        Qx = Qx + jnp.einsum("ipa,ip->a", cx, Sc)  # S~, eq. 2.58
        Qu = Qu + jnp.einsum("ipa,ip->a", cu, Sc)  # U~, eq. 2.57; g of eq. 8.6
        Qxx = Qxx + jnp.einsum("ipa,ij,jpb->ab", cx, Vxx, cx)  # F~, eq. 2.54
        Qux = Qux + jnp.einsum("ipa,ij,jpb->ab", cu, Vxx, cx)  # L~, eq. 2.55
        Quu = Quu + jnp.einsum("ipa,ij,jpb->ab", cu, Vxx, cu)  # Z~, eq. 2.56; H, 8.6
        if expansion.noise_order >= 2:
            # M, N, G of eqs 2.70-2.80: (V_xx c) contracted with d^2 c.
            Sc2 = newton * Sc
            Qxx = Qxx + jnp.einsum("ip,ipab->ab", Sc2, lin_t.cxx)
            Qux = Qux + jnp.einsum("ip,ipab->ba", Sc2, lin_t.cxu)
            Quu = Quu + jnp.einsum("ip,ipab->ab", Sc2, lin_t.cuu)
    return Qx, Qu, Qxx, Qux, Quu


def eigen_fix(H, lam):
    """Thesis 8.2: negative eigenvalues of H set to 0, then ``lambda`` added."""
    d, V = jnp.linalg.eigh(0.5 * (H + H.T))
    return (V * (jnp.maximum(d, 0.0) + lam)) @ V.T


def backward_pass(
    lin: Linearization,
    U,
    mu,
    lam,
    lower,
    upper,
    k_warm,
    expansion: Expansion,
    eig_fix: bool = False,
    use_boxqp: bool = False,
    boxqp_iterations: int = 25,
    unroll: int | None = None,
    newton=1.0,
    lanes: bool = False,
    step_terms=None,
    gaps=None,
) -> BackwardResult:
    """Reverse scan over ``T`` steps from ``V_T = h`` (thesis Table 8.1).

    Args:
        lin: expansion of the nominal trajectory: a :class:`Linearization`,
            or with ``step_terms`` a
            :class:`~pijax.trajopt.derivatives.Stepwise` (states, parameters
            and terminal terms) whose steps the pass expands as it reaches them.
        U: nominal controls ``[T, m]`` (for the box-QP bounds).
        mu: control regulariser ``[]`` (``H = Q_uu + mu I``).
        lam: eigenvalue-fix shift ``[]`` (used when ``eig_fix``).
        lower, upper: control bounds ``[m]``.
        k_warm: box-QP warm start ``[T, m]``.
        expansion: which terms of eq. 2.89 are on.
        eig_fix: apply the thesis's eigenvalue fix to ``Q_uu``.
        use_boxqp: solve the box-QP for ``k`` (bounded problems).
        unroll: time steps per trip of the pass's loop (fewer trips on CPU),
            which stops after the trip where every ``Q_uu + mu I`` has failed
            (:func:`_reverse_until_failure`); None: ``UNROLL_ONE`` /
            ``UNROLL_BATCHED`` on the path without box-QP, eigenvalue fix and
            noise terms, else 1.
        newton: weight ``[]`` of the second-order terms (1: the expansion's
            own; 0: its Gauss-Newton model in the same trace, per problem
            under vmap). The solver instead runs the Gauss-Newton model as
            its own pass (the first-order expansion), which costs less.
        lanes: every array (and ``mu``) carries a trailing batch axis
            (``lin.hx: [n, B]``, ``U: [T, m, B]``, ``mu: [B]``) and so does
            every output; only where :func:`runs_batch_last` holds.
        step_terms: with a ``Stepwise`` ``lin``, ``(x, u, t, params) ->
            Linearization`` of one step
            (:func:`~pijax.trajopt.derivatives.step_terms`). The batch-last
            pass (under ``vmap``, or ``lanes``) calls it inside its loop,
            vmapped over the batch axis; every other pass expands all steps
            first (``vmap`` over time, as :func:`linearize`). Measured on one
            thread: expansion and pass of 100 unicycle problems (T = 100)
            0.83 against 1.08-1.12 ms from stored arrays, the same numbers;
            for one problem inside the loop was faster on the unicycle
            (-13 %) but slower on the pure-JAX pendulum (iLQR solve 15 -> 19
            ms, DDP 8 -> 16 ms), and 3-5x slower through an MJX step.
        gaps: multiple shooting (FDDP, :mod:`pijax.trajopt.fddp`): the
            defects ``f_t = x_t(rollout of the previous node) - X_t``,
            ``[T+1, n]`` (``f_0`` for the start node), or None (a feasible
            trajectory). The value gradient of each node is taken at the end
            of the incoming interval, ``V_x + V_xx f_t`` (the local model of
            ``dx_{t+1} = A dx_t + B du_t + f_{t+1}``; Mastalli et al. 2020,
            eq. 9), and the returned ``Vx`` are those.

    Under ``jax.vmap`` the pass without box-QP, eigenvalue fix and noise terms
    (iLQR, DDP) runs with the batch axis moved last
    (:func:`~pijax.trajopt.linalg.batch_last`).
    """
    mu = jnp.asarray(mu, lin.hx.dtype)
    newton = jnp.asarray(newton, lin.hx.dtype)
    m = U.shape[1 if lanes else -1]

    def steps_a_trip(default, inside=False):  # with ``unroll`` or this default
        steps = default if unroll is None else unroll

        def run(lin, U, k_warm, mu, newton, gaps=None):
            if step_terms is not None and not inside:  # every step first
                lin = expand_steps(lin, U, step_terms)
            return _pass(
                lin, U, k_warm, mu, newton, lam, lower, upper, expansion, eig_fix,
                use_boxqp, boxqp_iterations, steps, step_terms if inside else None,
                gaps,
            )  # fmt: skip

        return run

    args = (lin, U, k_warm, mu, newton) + (() if gaps is None else (gaps,))
    if not runs_batch_last(lin, expansion, m, eig_fix, use_boxqp):
        if lanes:
            raise ValueError("lanes: only the pass without box-QP, eigenvalue fix "
                             "and noise terms takes trailing batch axes")  # fmt: skip
        return steps_a_trip(1)(*args)
    one = steps_a_trip(UNROLL_ONE)
    batched = steps_a_trip(UNROLL_BATCHED, inside=True)
    if lanes:
        return batched(*args)
    return batch_last(one, batched)(*args)


def runs_batch_last(lin: Linearization, expansion: Expansion, m: int,
                    eig_fix: bool, use_boxqp: bool) -> bool:  # fmt: skip
    """Whether :func:`backward_pass` runs with the batch axis last under
    ``vmap`` (and takes ``lanes``): no box-QP, eigenvalue fix or noise terms,
    and at most ``UNROLL_MAX`` controls ``m``."""
    noise = expansion.noise_order >= 1 and getattr(lin, "c", None) is not None
    return not (eig_fix or use_boxqp or noise or m > UNROLL_MAX)


def _reverse_until_failure(body, init, xs, unroll=1):
    """``lax.scan(body, init, xs, reverse=True)`` that stops at the first block
    of ``unroll`` time steps after which every problem's ``Q_uu + mu I`` has
    failed (the carry's last element ``ok``): the rest of a failed pass cannot
    succeed, and far from the optimum DDP's full model fails within the last
    steps of the horizon (unicycle: median 17 of 100), so a failed attempt
    costs a fraction of a pass. Each trip of the loop runs ``unroll`` steps
    (``T % unroll`` left-over steps, the last ones of the horizon, first and
    without a test). Outputs of the steps not reached stay NaN."""
    T = jax.tree.leaves(xs)[0].shape[0]
    u = max(1, min(unroll, T))
    x0 = jax.tree.map(lambda a: a[0], xs)
    out_shape = jax.eval_shape(lambda c, x: body(c, x)[1], init, x0)
    outs = jax.tree.map(
        lambda a: (
            jnp.full((T,) + a.shape, jnp.nan, a.dtype)
            if jnp.issubdtype(a.dtype, jnp.floating)
            else jnp.zeros((T,) + a.shape, a.dtype)
        ),
        out_shape,
    )

    def run(carry, outs, t_end, steps):
        """Steps ``t_end - 1`` down to ``t_end - steps``: inputs read, and
        outputs written, as one block."""
        t0 = t_end - steps
        block = jax.tree.map(
            lambda a: jax.lax.dynamic_slice_in_dim(a, t0, steps, 0), xs
        )
        done = [None] * steps
        for j in reversed(range(steps)):
            carry, done[j] = body(carry, jax.tree.map(lambda a, j=j: a[j], block))
        new = jax.tree.map(lambda *o: jnp.stack(o), *done)
        outs = jax.tree.map(
            lambda o, v: jax.lax.dynamic_update_slice_in_dim(o, v, t0, 0), outs, new
        )
        return carry, outs

    rest = T % u
    carry = init
    if rest:
        carry, outs = run(carry, outs, T, rest)

    def again(c):
        t, carry, _ = c
        return (t > 0) & jnp.any(carry[-1])

    def step(c):
        t, carry, outs = c
        carry, outs = run(carry, outs, t, u)
        return t - u, carry, outs

    _, carry, outs = jax.lax.while_loop(again, step, (T - rest, carry, outs))
    return carry, outs


def _pass(
    lin, U, k_warm, mu, newton, lam, lower, upper, expansion, eig_fix, use_boxqp,
    boxqp_iterations, unroll, step_terms=None, gaps=None,
) -> BackwardResult:  # fmt: skip
    """The scan of :func:`backward_pass`; arrays may carry trailing batch axes
    (``lin.hx: [n, *batch]``) on the path without box-QP, eigenvalue fix and
    noise terms."""
    batch = lin.hx.shape[1:]
    if step_terms is None:
        per_step = lin._replace(hx=None, hxx=None)
    else:  # each step expanded where the loop reaches it
        per_step = (lin.X[:-1], jnp.arange(U.shape[0]))
        terms = step_terms
        for _ in batch:  # (the batch axes trailing, params' leaves too)
            terms = jax.vmap(terms, in_axes=(-1, -1, None, -1), out_axes=-1)

    def body(carry, inp):
        Vx, Vxx, dV, ok = carry
        lin_t, u, kw, gap = inp
        if step_terms is not None:
            lin_t = terms(lin_t[0], u, lin_t[1], lin.params)
        Qx, Qu, Qxx, Qux, Quu = q_terms(lin_t, Vx, Vxx, expansion, newton)
        m = Qu.shape[0]
        H = Quu + mu * eye(m, Quu)  # crocoddyl's control reg.
        if eig_fix:
            H = eigen_fix(H, lam)
        if use_boxqp:  # (the Cholesky alone reads the lower triangle only)
            H = 0.5 * (H + H.T)
            qp = box_qp(H, Qu, lower - u, upper - u, kw, n_iterations=boxqp_iterations)
            k, free = qp.x, qp.free
            # Clamped directions get zero feedback (Tassa 2014 sec. III-B).
            K, ok_t = chol_solve(qp.H_free, jnp.where(free[:, None], Qux, 0.0))
            K = -jnp.where(free[:, None], K, 0.0)
            ok_t = ok_t & chol_solve(H, Qu[:, None])[1]
        else:
            free = None  # all free: set after the scan
            # thesis 2.91, k and K in one solve: -H^-1 [Q_u | Q_ux]
            kK, ok_t = chol_solve(H, jnp.concatenate([Qu[:, None], Qux], axis=1))
            k, K = -kK[:, 0], -kK[:, 1:]
        # Value update with the same H as the gains (thesis eq. 8.7 for the
        # minimiser of the regularised model; exact also for the box-QP's k).
        if use_boxqp:
            KtQux = mm(tr(K), Qux)
            Hk = mv(H, k)
            Vx_new = Qx + mv(K.T, Hk + Qu) + mv(Qux.T, k)
            Vxx_new = Qxx + quad(K, H, K) + KtQux + KtQux.T
            kHk = jnp.sum(k * Hk)
        else:
            # H k = -Q_u and H K = -Q_ux (eq. 2.91) substituted: the same
            # update with three products fewer; for one problem k^T Q_ux and
            # K^T Q_ux as one product [k K]^T Q_ux (of the solve's -[k K]).
            if not batch:
                P = mm(tr(kK), Qux)  # [1 + n, n]
                Vx_new = Qx - P[0]
                Vxx_new = Qxx - P[1:]
            else:
                Vx_new = Qx + mv(tr(Qux), k)
                Vxx_new = Qxx + mm(tr(K), Qux)
            kHk = -jnp.sum(k * Qu, axis=0)
        Vxx_new = 0.5 * (Vxx_new + tr(Vxx_new))
        if gap is not None:  # the gradient at the end of the incoming interval
            Vx_new = Vx_new + mv(Vxx_new, gap)
        dV_new = dV + jnp.stack([jnp.sum(k * Qu, axis=0), 0.5 * kHk])
        # the new value (V_t) as output, not the incoming carry: no copy of
        # the carry per step
        out = (k, K, Vx_new, Vxx_new, free, Qu)
        return (Vx_new, Vxx_new, dV_new, ok & ok_t), out

    hx = lin.hx if gaps is None else lin.hx + mv(lin.hxx, gaps[-1])
    init = (
        hx,
        lin.hxx,
        jnp.zeros((2,) + batch, lin.hx.dtype),
        jnp.ones(batch, bool),
    )
    xs = (per_step, U, k_warm, None if gaps is None else gaps[:-1])
    (Vx0, Vxx0, dV, ok), outs = _reverse_until_failure(body, init, xs, unroll)
    k, K, Vx, Vxx, free, Qu = outs
    if free is None:
        free = jnp.ones_like(Qu, dtype=bool)
    Vx = jnp.concatenate([Vx, hx[None]], axis=0)  # V_0 .. V_T
    Vxx = jnp.concatenate([Vxx, lin.hxx[None]], axis=0)

    # A non-finite gain reaches V_0 through the value recursion (0 * inf and
    # NaN products stay NaN), so V_0 and dV stand for the whole pass (checking
    # every k and K was measured at 20 % of a batched backward pass).
    def finite(a, lead):
        return jnp.all(jnp.isfinite(a), axis=tuple(range(lead)))

    ok = ok & finite(Vx0, 1) & finite(Vxx0, 2) & finite(dV, 1)
    return BackwardResult(k, K, dV, Vx, Vxx, free, ok, Qu)
