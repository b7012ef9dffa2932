"""Small dense linear algebra written as elementwise arithmetic.

The backward and forward passes work on ``n x n`` and ``m x m`` matrices with
``n, m`` of a few units. Under ``vmap`` (a batch of problems or of step sizes)
XLA:CPU turns ``a @ b`` into a batched dot and ``cholesky`` / ``solve`` into a
loop of LAPACK calls, one tiny matrix at a time; products written as broadcast
and sum, and a Cholesky solve unrolled over the (static) dimension, become
loops over the whole batch instead (measured in
``benchmarks/trajopt_crocoddyl.py --profile``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

# Above this dimension the unrolled Cholesky grows as m^3 traced operations.
UNROLL_MAX = 8


# mv, mm, tr and eye also take trailing batch axes (``A: [a, b, *batch]``):
# the backward pass and the line-search trial run on them with the batch axis
# last (backward.py, solver.py).


def batch_rule(fn, fn_batched, last: bool = False):
    """``fn`` whose ``vmap`` runs ``fn_batched`` once on the whole batch: the
    arguments with their batch axis leading (``last=False``) or moved last
    (unbatched ones broadcast); ``fn_batched`` returns every output with the
    batch axis in the same place, and the leading axis is restored.
    """
    wrapped = jax.custom_batching.custom_vmap(fn)

    @wrapped.def_vmap
    def rule(axis_size, in_batched, *args):
        def place(a, batched):
            a = a if batched else jnp.broadcast_to(a, (axis_size,) + jnp.shape(a))
            return jnp.moveaxis(a, 0, -1) if last else a

        args = jax.tree.map(place, args, tuple(in_batched))
        out = fn_batched(*args)
        if last:
            out = jax.tree.map(lambda a: jnp.moveaxis(a, -1, 0), out)
        return out, jax.tree.map(lambda _: True, out)

    return wrapped


def batch_last(fn, fn_last=None):
    """``fn`` whose ``vmap`` runs ``fn_last`` (default ``fn``) once on the
    arguments with their batch axis moved last (:func:`batch_rule`).

    With the batch axis leading, the ``[n, n]`` products of each time step
    become strided reductions over the batch and each step's state is a
    ``[B, n]`` slice; with it last (contiguous) they are element-wise loops
    over it (``mv``, ``mm``, ``tr``, ``eye`` and :func:`chol_solve` take
    trailing batch axes). ``fn_last`` sees arrays ``[..., B]``; every output
    it returns must carry the batch axis last.
    """
    return batch_rule(fn, fn if fn_last is None else fn_last, last=True)


def mv(A, x):
    """``A @ x`` for ``A: [a, b]``, ``x: [b]`` -> ``[a]``."""
    return jnp.sum(A * x[None, :], axis=1)


def mm(A, B):
    """``A @ B`` for ``A: [a, b]``, ``B: [b, c]`` -> ``[a, c]``."""
    return jnp.sum(A[:, :, None] * B[None, :, :], axis=1)


def tr(A):
    """``A^T`` of the two leading (matrix) axes."""
    return jnp.swapaxes(A, 0, 1)


def eye(m, like):
    """``I_m`` shaped to broadcast against the matrix ``like: [m, m, *batch]``."""
    return jnp.eye(m, dtype=like.dtype).reshape((m, m) + (1,) * (like.ndim - 2))


def quad(A, S, B):
    """``A^T S B`` for ``A: [n, a]``, ``S: [n, n]``, ``B: [n, b]`` -> ``[a, b]``."""
    return mm(tr(A), mm(S, B))


def chol_solve(H, R):
    """Solve ``H X = R`` for symmetric positive-definite ``H: [m, m]``.

    Args:
        H: ``[m, m]``.
        R: right-hand sides ``[m, r]``.

    Returns:
        ``(X: [m, r], ok: [])``; ``ok`` is False (and ``X`` NaN) when ``H`` is
        not positive definite.
    """
    m = H.shape[0]
    if m > UNROLL_MAX:
        L = jnp.linalg.cholesky(H)
        X = jax.scipy.linalg.cho_solve((L, True), R)
        return X, jnp.all(jnp.isfinite(L))
    L = [[None] * m for _ in range(m)]
    ok = jnp.ones((), bool)
    for j in range(m):
        s = H[j, j] - sum(L[j][k] ** 2 for k in range(j))
        ok = ok & (s > 0)
        L[j][j] = jnp.sqrt(jnp.where(s > 0, s, jnp.nan))
        for i in range(j + 1, m):
            L[i][j] = (H[i, j] - sum(L[i][k] * L[j][k] for k in range(j))) / L[j][j]
    y = []
    for i in range(m):  # L y = R
        y.append((R[i] - sum(L[i][k] * y[k] for k in range(i))) / L[i][i])
    x = [None] * m
    for i in reversed(range(m)):  # L^T x = y
        x[i] = (y[i] - sum(L[k][i] * x[k] for k in range(i + 1, m))) / L[i][i]
    return jnp.stack(x), ok
