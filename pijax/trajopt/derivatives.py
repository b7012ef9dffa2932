"""Local expansions of dynamics, noise and cost along a trajectory (thesis 8.2).

The dynamics derivatives come from a pluggable provider chosen by name:

* ``"autodiff"``: ``jax.jacfwd`` / ``jax.hessian`` of the discrete step,
  ``vmap``-ed over time (pure-JAX dynamics; also works on an MJX step).
* ``"mjx_autodiff"``: the same derivatives through an MJX step, batched over
  time with ``lax.map(..., batch_size)`` (``vmap`` of ``jacfwd(mjx.step)`` over a
  long horizon compiles slowly and has hung here; this is the GPU path).
* ``"native_fd"``: ``mujoco.mjd_transitionFD`` on the host through
  ``jax.pure_callback`` (first order only; the CPU path).
* ``"native_fd2"``: ``native_fd`` plus the second-order tensors (DDP / SDDP)
  by differences of ``mjd_transitionFD``'s Jacobians at perturbed states and
  controls (central; one-sided where the constraint rows change), on the host:
  no Hessian through ``mjx.step`` to compile.

Noise and cost derivatives are always autodiff (they are user JAX functions).
All four providers give the same ``A, B`` to finite-difference accuracy.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from pijax._xla import HostFunction, register_host_function
from pijax.trajopt.problem import (
    NativeModel,
    Problem,
    noise_columns,
    running_cost,
    step,
)

PROVIDERS = ("autodiff", "mjx_autodiff", "native_fd", "native_fd2")


@dataclasses.dataclass(frozen=True)
class Expansion:
    """Which terms of the SDDP backward pass are switched on (thesis Table 2.1).

    Attributes:
        dynamics_order: 1 (iLQR / iLQG) or 2 (DDP / SDDP, eqs 2.44-2.46).
        noise_order: 0 (no noise terms), 1 (first derivatives of the noise
            columns, eqs 2.54-2.59 / 8.6-8.7) or 2 (also their second
            derivatives, the M, N, G terms of eqs 2.70-2.80).
    """

    dynamics_order: int = 1
    noise_order: int = 0


class Linearization(NamedTuple):
    """Expansion of one trajectory; leading axis ``T`` (terminal terms excepted).

    Attributes:
        fx: ``A_k = d x_{k+1} / d x``: ``[T, n, n]``.
        fu: ``B_k``: ``[T, n, m]``.
        fxx, fxu, fuu: second derivatives of the step ``[T, n, n, n]``,
            ``[T, n, n, m]``, ``[T, n, m, m]`` (None unless order 2).
        c: noise columns ``c_i = sqrt(dt) F_i``: ``[T, n, p]`` (None without noise).
        cx, cu: ``d c / d x`` ``[T, n, p, n]``, ``C_i = d c / d u`` ``[T, n, p, m]``.
        cxx, cxu, cuu: second derivatives of ``c`` (None unless noise order 2).
        lx, lu, lxx, lux, luu: derivatives of ``dt * l`` (eqs 8.2-8.4).
        hx, hxx: terminal gradient ``[n]`` and Hessian ``[n, n]``.
    """

    fx: jax.Array
    fu: jax.Array
    fxx: jax.Array | None
    fxu: jax.Array | None
    fuu: jax.Array | None
    c: jax.Array | None
    cx: jax.Array | None
    cu: jax.Array | None
    cxx: jax.Array | None
    cxu: jax.Array | None
    cuu: jax.Array | None
    lx: jax.Array
    lu: jax.Array
    lxx: jax.Array
    lux: jax.Array
    luu: jax.Array
    hx: jax.Array
    hxx: jax.Array


def _step_derivs(problem: Problem, params, order: int):
    """Per-step derivative function ``(x, u, t) -> tuple`` by autodiff."""

    def f(x, u, t):
        return step(problem, x, u, t, params)

    def derivs(x, u, t):
        def jac(x, u):
            fx, fu = jax.jacfwd(f, argnums=(0, 1))(x, u, t)
            return (fx, fu), (fx, fu)

        if order < 2:
            return jac(x, u)[0]
        # forward over forward: the Jacobians come out as the auxiliary value
        ((fxx, fxu), (_, fuu)), (fx, fu) = jax.jacfwd(
            jac, argnums=(0, 1), has_aux=True
        )(x, u)
        return fx, fu, fxx, fxu, fuu

    return derivs


def _autodiff(problem, X, U, ts, params, order, batch_size):
    return jax.vmap(_step_derivs(problem, params, order))(X, U, ts)


def _mjx_autodiff(problem, X, U, ts, params, order, batch_size):
    d = _step_derivs(problem, params, order)
    return jax.lax.map(lambda a: d(*a), (X, U, ts), batch_size=batch_size)


def _points(X, U):
    """``(lead, X [P, n], U [P, m])``: the host's points, one row each.

    ``vmap_method="expand_dims"`` hands an argument that is not batched with
    size-1 leading axes (a batch solver's shared ``U0`` beside its batched
    states): both are broadcast to their common leading shape ``lead``, which
    is also the callback's result shape."""
    X = np.asarray(X, np.float64)
    U = np.asarray(U, np.float64)
    lead = np.broadcast_shapes(X.shape[:-1], U.shape[:-1])
    X = np.broadcast_to(X, lead + X.shape[-1:])
    U = np.broadcast_to(U, lead + U.shape[-1:])
    return lead, X.reshape(-1, X.shape[-1]), U.reshape(-1, U.shape[-1])


def _native_fd_host(model, eps):
    """Host function ``(X [..., n], U [..., m]) -> (A, B)`` by
    ``mjd_transitionFD`` at each point, in order, on an ``MjData`` reused
    from call to call and reset at each (as a new one: the constraint
    solver's warm start carries from one point to the next within a call
    only). Calls at the same time (XLA runs independent callbacks in
    parallel) take different ``MjData``."""
    import mujoco

    nq, nv, na = model.nq, model.nv, model.na
    idle = []  # MjData not in use (list.pop / append are atomic)

    def host(X, U):
        lead, Xf, Uf = _points(X, U)
        n, m = Xf.shape[-1], Uf.shape[-1]
        A = np.zeros((Xf.shape[0], n, n))
        B = np.zeros((Xf.shape[0], n, m))
        try:
            data = idle.pop()
            mujoco.mj_resetData(model, data)
        except IndexError:
            data = mujoco.MjData(model)
        qpos, qvel, act, ctrl = data.qpos, data.qvel, data.act, data.ctrl
        for i in range(Xf.shape[0]):
            x = Xf[i]
            qpos[:] = x[:nq]
            qvel[:] = x[nq : nq + nv]
            if na:
                act[:] = x[nq + nv :]
            ctrl[:] = Uf[i]
            mujoco.mjd_transitionFD(model, data, eps, True, A[i], B[i], None, None)
        idle.append(data)
        return A.reshape(lead + (n, n)), B.reshape(lead + (n, m))

    return host


FD_EPS = 1e-6  # step of native_fd (mjd_transitionFD)


def _named(kind: str, host, native: NativeModel, dtype, **steps) -> HostFunction:
    """``host``'s arrays in ``dtype``, as a :class:`pijax._xla.HostFunction`
    named by its recipe (``kind``, model digest, ``steps``, dtype) so that a
    later process can bind it to a loaded executable without tracing."""
    dtype = np.dtype(dtype)

    def cb(X, U):
        return tuple(a.astype(dtype) for a in host(X, U))

    return HostFunction(cb, kind, model=native.digest, dtype=dtype.name, **steps)


def native_fd_host(native: NativeModel, eps: float, dtype) -> HostFunction:
    """``native_fd`` 's host callback ``(X, U) -> (A, B)`` in ``dtype``."""
    host = _native_fd_host(native.model, eps)
    return _named("native_fd", host, native, dtype, eps=eps)


def _native_fd(problem, X, U, ts, params, order, batch_size):
    if order > 1:
        raise ValueError("native_fd gives first-order dynamics derivatives only")
    n, m = problem.n_state, problem.n_control
    T = X.shape[0]
    dtype = X.dtype
    out = (
        jax.ShapeDtypeStruct((T, n, n), dtype),
        jax.ShapeDtypeStruct((T, n, m), dtype),
    )
    cb = native_fd_host(problem.native, FD_EPS, dtype)
    return jax.pure_callback(cb, out, X, U, vmap_method="expand_dims")


# steps of native_fd2: inner (mjd_transitionFD) and outer (its Jacobians)
FD2_EPS = 1e-6
FD2_OUTER_EPS = 1e-3


def _native_fd2_host(model, eps, outer):
    """Host function ``(X [..., n], U [..., m]) -> (A, B, fxx, fxu, fuu)``.

    Second derivatives are differences of the Jacobians, symmetrised; ``fxu``
    averages its two estimates (from ``B(x +- h e_a)`` and ``A(u +- h e_c)``).
    The step is smooth only while the constraint rows (joint limits, contacts)
    and their solver states stay the same, so a difference is central when both
    perturbed points keep the nominal point's rows, one-sided towards the side
    that keeps them otherwise (the derivative of the piece the point is on, as
    autodiff gives it; a central difference straddling a joint limit is ~1e3x
    off on the finger).
    Data is reset per evaluation, so the constraint solver's warm start does
    not depend on the evaluation order.
    """
    import mujoco

    nq, nv, na = model.nq, model.nv, model.na
    data = mujoco.MjData(model)

    def load(x, u):
        mujoco.mj_resetData(model, data)
        data.qpos[:] = x[:nq]
        data.qvel[:] = x[nq : nq + nv]
        if na:
            data.act[:] = x[nq + nv :]
        data.ctrl[:] = u

    def rows(x, u):  # which constraint rows are in the step, and their states
        load(x, u)
        mujoco.mj_forward(model, data)
        k = data.nefc
        return (k, *(a[:k].tobytes() for a in (data.efc_id, data.efc_state)))

    def jac(x, u):
        A, B = np.zeros((x.size, x.size)), np.zeros((x.size, u.size))
        load(x, u)
        mujoco.mjd_transitionFD(model, data, eps, True, A, B, None, None)
        return A, B, rows(x, u)

    def diff(nominal, plus, minus):
        """``d A / d z, d B / d z`` from the Jacobians at ``z``, ``z +- h``."""
        (A0, B0, r0), (Ap, Bp, rp), (Am, Bm, rm) = nominal, plus, minus
        if rp == r0 and rm != r0:
            return (Ap - A0) / outer, (Bp - B0) / outer
        if rm == r0 and rp != r0:
            return (A0 - Am) / outer, (B0 - Bm) / outer
        return (Ap - Am) / (2 * outer), (Bp - Bm) / (2 * outer)

    def host(X, U):
        lead, Xf, Uf = _points(X, U)
        n, m = Xf.shape[-1], Uf.shape[-1]
        N = Xf.shape[0]
        A, B = np.zeros((N, n, n)), np.zeros((N, n, m))
        fxx, fxu = np.zeros((N, n, n, n)), np.zeros((N, n, n, m))
        fuu = np.zeros((N, n, m, m))
        for i in range(N):
            x, u = Xf[i], Uf[i]
            nominal = jac(x, u)
            A[i], B[i] = nominal[:2]
            for a, dx in enumerate(outer * np.eye(n)):  # d A / d x_a, d B / d x_a
                dA, dB = diff(nominal, jac(x + dx, u), jac(x - dx, u))
                fxx[i, :, :, a], fxu[i, :, a, :] = dA, 0.5 * dB
            for c, du in enumerate(outer * np.eye(m)):  # d A / d u_c, d B / d u_c
                dA, dB = diff(nominal, jac(x, u + du), jac(x, u - du))
                fxu[i, :, :, c] += 0.5 * dA
                fuu[i, :, :, c] = dB
        fxx = 0.5 * (fxx + fxx.swapaxes(-1, -2))
        fuu = 0.5 * (fuu + fuu.swapaxes(-1, -2))
        return tuple(a.reshape(lead + a.shape[1:]) for a in (A, B, fxx, fxu, fuu))

    return host


def _native_fd2(problem, X, U, ts, params, order, batch_size):
    """``native_fd`` with second-order terms (see :func:`_native_fd2_host`)."""
    if order < 2:
        return _native_fd(problem, X, U, ts, params, order, batch_size)
    n, m = problem.n_state, problem.n_control
    T, dtype = X.shape[0], X.dtype
    shapes = ((n, n), (n, m), (n, n, n), (n, n, m), (n, m, m))
    out = tuple(jax.ShapeDtypeStruct((T,) + s, dtype) for s in shapes)
    cb = native_fd2_host(problem.native, FD2_EPS, FD2_OUTER_EPS, dtype)
    return jax.pure_callback(cb, out, X, U, vmap_method="expand_dims")


def native_fd2_host(native: NativeModel, eps: float, outer: float, dtype):
    """``native_fd2`` 's host callback ``(X, U) -> (A, B, fxx, fxu, fuu)`` in
    ``dtype``."""
    host = _native_fd2_host(native.model, eps, outer)
    return _named("native_fd2", host, native, dtype, eps=eps, outer=outer)


def _rebuild(make, steps):
    """A :func:`pijax._xla.register_host_function` factory: ``make(native,
    **args)`` for the live model of the recipe's digest, when the recipe's
    steps are ``steps()`` (this code's: a recipe of other steps is not what
    this process would trace); None otherwise."""

    def factory(model, dtype, **args):
        native = NativeModel.find(model)
        if native is None or args != steps():
            return None
        return make(native, dtype=dtype, **args)

    return factory


register_host_function("native_fd", _rebuild(native_fd_host, lambda: {"eps": FD_EPS}))
register_host_function(
    "native_fd2",
    _rebuild(native_fd2_host, lambda: {"eps": FD2_EPS, "outer": FD2_OUTER_EPS}),
)


_PROVIDER_FNS = {
    "autodiff": _autodiff,
    "mjx_autodiff": _mjx_autodiff,
    "native_fd": _native_fd,
    "native_fd2": _native_fd2,
}


def native_fd_supports(problem: Problem) -> bool:
    """Whether ``mjd_transitionFD`` takes the problem's native model: it refuses
    the RK4 integrator (a ``FatalError`` inside the host callback; MuJoCo 4.2
    checked: Euler, implicit and implicitfast pass)."""
    import mujoco

    integrator = int(problem.native.model.opt.integrator)
    return integrator != int(mujoco.mjtIntegrator.mjINT_RK4)


def check_provider(problem: Problem, provider: str, expansion: Expansion) -> None:
    """Raise ``ValueError`` if ``provider`` cannot serve ``problem`` / ``expansion``."""
    if provider not in _PROVIDER_FNS:
        raise ValueError(
            f"unknown derivatives provider {provider!r}; valid: {', '.join(PROVIDERS)}"
        )
    if provider == "native_fd":
        if problem.native is None:
            raise ValueError(
                "derivatives='native_fd' needs a problem with a native model"
            )
        if expansion.dynamics_order > 1:
            raise ValueError(
                "native_fd gives first-order dynamics only; second-order variants "
                "(ddp, sddp) need derivatives='native_fd2', 'autodiff' or "
                "'mjx_autodiff'"
            )
    if provider == "native_fd2" and problem.native is None:
        raise ValueError("derivatives='native_fd2' needs a problem with a native model")
    native = provider in ("native_fd", "native_fd2") and problem.native is not None
    if native and not native_fd_supports(problem):
        raise ValueError(
            f"derivatives={provider!r}: mjd_transitionFD does not support the "
            "model's RK4 integrator; use derivatives='mjx_autodiff' or another "
            "integrator (pijax.mjcf.load(..., integrator='euler'))"
        )
    if expansion.noise_order > 0 and problem.noise is None:
        return  # noise terms vanish; allowed (the variant reduces to its parent)


def linearize(
    problem: Problem,
    X,
    U,
    params,
    expansion: Expansion,
    provider: str = "autodiff",
    batch_size: int = 50,
) -> Linearization:
    """Expand dynamics, noise and cost along ``(X: [T+1, n], U: [T, m])``."""
    T = U.shape[0]
    ts = jnp.arange(T)
    xs = X[:-1]
    dyn = _PROVIDER_FNS[provider](
        problem, xs, U, ts, params, expansion.dynamics_order, batch_size
    )
    if expansion.dynamics_order < 2:
        dyn = tuple(dyn) + (None, None, None)
    fx, fu, fxx, fxu, fuu = dyn

    noise = (None,) * 6
    if expansion.noise_order > 0 and problem.noise is not None:

        def c(x, u, t):
            return noise_columns(problem, x, u, t, params)

        def nd(x, u, t):
            cx, cu = jax.jacfwd(c, argnums=(0, 1))(x, u, t)
            out = (c(x, u, t), cx, cu)
            if expansion.noise_order < 2:
                return out + (None, None, None)
            (cxx, cxu), (_, cuu) = jax.hessian(c, argnums=(0, 1))(x, u, t)
            return out + (cxx, cxu, cuu)

        noise = jax.vmap(nd)(xs, U, ts)

    lx, lu, lxx, lux, luu = jax.vmap(_cost_derivs(problem, params))(xs, U, ts)
    hx, hxx = _terminal_derivs(problem, X[-1], params)
    return Linearization(fx, fu, fxx, fxu, fuu, *noise, lx, lu, lxx, lux, luu, hx, hxx)


def _cost_derivs(problem: Problem, params):
    """Per-step ``(x, u, t) -> (l_x, l_u, l_xx, l_ux, l_uu)`` of ``dt * l``."""

    def ld(x, u, t):
        def cost(x, u):
            return running_cost(problem, x, u, t, params)

        def grad(x, u):
            g = jax.grad(cost, argnums=(0, 1))(x, u)
            return g, g

        ((lxx, _), (lux, luu)), (lx, lu) = jax.jacfwd(
            grad, argnums=(0, 1), has_aux=True
        )(x, u)
        return lx, lu, lxx, lux, luu

    return ld


def _terminal_derivs(problem: Problem, x, params):
    """``(h_x, h_xx)`` of the terminal cost at ``x``."""

    def h(x):
        return problem.terminal_cost(x, params)

    return jax.grad(h)(x), jax.hessian(h)(x)


class Stepwise(NamedTuple):
    """An ``autodiff`` expansion without noise terms left to the backward pass,
    which computes each step's terms where it uses them
    (:func:`step_terms`): no ``[T, ...]`` arrays of derivatives are stored.

    Attributes:
        X: the nominal states ``[T+1, n]``.
        params: the cost / dynamics parameters (a pytree of arrays).
        hx, hxx: terminal gradient ``[n]`` and Hessian ``[n, n]``.
    """

    X: jax.Array
    params: object
    hx: jax.Array
    hxx: jax.Array


def stepwise(problem: Problem, X, params) -> Stepwise:
    """The :class:`Stepwise` expansion of ``X: [T+1, n]``."""
    return Stepwise(X, params, *_terminal_derivs(problem, X[-1], params))


def step_terms(problem: Problem, expansion: Expansion):
    """``(x, u, t, params) -> Linearization`` of one step (no leading ``T``;
    ``hx``, ``hxx`` and the noise terms None): what :func:`linearize` gives at
    step ``t`` with the ``autodiff`` provider, from the same functions."""
    order = expansion.dynamics_order

    def at(x, u, t, params):
        dyn = _step_derivs(problem, params, order)(x, u, t)
        if order < 2:
            dyn = tuple(dyn) + (None, None, None)
        cost = _cost_derivs(problem, params)(x, u, t)
        return Linearization(*dyn, *(None,) * 6, *cost, None, None)

    return at


def expand_steps(lin: Stepwise, U, terms) -> Linearization:
    """Every step of a :class:`Stepwise` expansion at once (``vmap`` over
    time of ``terms``, a :func:`step_terms` function): the arrays
    :func:`linearize` gives with the ``autodiff`` provider."""
    ts = jnp.arange(U.shape[0])
    per = jax.vmap(terms, in_axes=(0, 0, 0, None))(lin.X[:-1], U, ts, lin.params)
    return per._replace(hx=lin.hx, hxx=lin.hxx)
