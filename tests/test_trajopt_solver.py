"""iLQR / iLQG / DDP / SDDP on pure-JAX problems: analytic references (float64)."""

import dataclasses
import functools

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from helpers import discrete_riccati
from pijax.envs.trajopt_tasks import pendulum, unicycle
from pijax.runner.trajopt import settings

from pijax.trajopt import (
    CONVERGED,
    DEFAULT_TOLERANCES,
    INFEASIBLE_BOX,
    MAX_ITERATIONS,
    STALLED,
    STATUS_NAMES,
    Expansion,
    Linearization,
    Problem,
    SolverConfig,
    backward_pass,
    box_qp,
    linearize,
    make_batch_solver,
    make_mpc,
    make_solver,
    q_terms,
    rollout,
    solve,
    solver_params,
    trajectory_cost,
)

N, M, T, DT = 3, 2, 12, 0.1


def _linear_system(seed=0):
    rng = np.random.default_rng(seed)
    A = np.eye(N) + DT * rng.normal(size=(N, N))
    B = DT * rng.normal(size=(N, M)) + DT * np.eye(N, M)
    return A, B


Q, R, QF = np.eye(N), 0.1 * np.eye(M), 10.0 * np.eye(N)
X0 = np.array([1.0, -1.0, 0.5])


def _lq_problem(A, B, noise=None):
    return Problem(
        dynamics=lambda x, u, t, p: A @ x + B @ u,
        cost=lambda x, u, t, p: (0.5 * x @ Q @ x + 0.5 * u @ R @ u) / DT,
        terminal_cost=lambda x, p: 0.5 * x @ QF @ x,
        n_state=N,
        n_control=M,
        horizon=T,
        dt=DT,
        noise=noise,
        discrete=True,
    )


def _riccati(A, B, extra_uu=None, R=R):
    """The shared Riccati recursion (tests/helpers.py) of the discrete
    system: gains ``[T, m, n]`` of ``u = K x`` and ``S_0``."""
    Ks, Ps = discrete_riccati(A, B, Q, R, QF, T, extra_uu)
    return -np.array(Ks), Ps[0]


def _run(problem, variant, x0=X0, **kw):
    solver = make_solver(problem, SolverConfig(variant=variant, max_iterations=50))
    U0 = jnp.zeros((problem.horizon, problem.n_control))
    return solver(jnp.asarray(x0), U0, {}, solver_params(**kw))


def test_ilqr_solves_lqr_in_one_iteration_with_riccati_gains():
    A, B = _linear_system()
    res = _run(_lq_problem(A, B), "ilqr")
    gains, S0 = _riccati(A, B)
    assert int(res.status) == CONVERGED
    assert int(res.iterations) == 1
    np.testing.assert_allclose(res.K, gains, atol=1e-8)
    np.testing.assert_allclose(res.Vxx[0], S0, atol=1e-8)
    np.testing.assert_allclose(res.cost, 0.5 * X0 @ S0 @ X0, rtol=1e-8)
    # the open-loop controls are the closed-loop LQR trajectory
    x, U = X0, []
    for K in gains:
        U.append(K @ x)
        x = A @ x + B @ U[-1]
    np.testing.assert_allclose(res.U, np.array(U), atol=1e-8)


def test_control_multiplicative_noise_shrinks_controls_as_in_closed_form():
    A, B = _linear_system(1)
    sigma = 2.0
    # column i of F is sigma * B_i * u_i, so C_i = sqrt(dt) sigma B_i e_i^T
    noise = lambda x, u, t, p: sigma * B * u[None, :]
    res = _run(_lq_problem(A, B, noise), "ilqg")
    det = _run(_lq_problem(A, B), "ilqr")
    extra = lambda S: DT * sigma**2 * np.diag(np.diag(B.T @ S @ B))
    gains, S0 = _riccati(A, B, extra)
    assert int(res.status) == CONVERGED
    np.testing.assert_allclose(res.K, gains, atol=1e-8)
    np.testing.assert_allclose(res.cost, 0.5 * X0 @ S0 @ X0, rtol=1e-8)
    x, U = X0, []
    for K in gains:
        U.append(K @ x)
        x = A @ x + B @ U[-1]
    np.testing.assert_allclose(res.U, np.array(U), atol=1e-8)
    # minimal intervention: smaller open-loop controls than the deterministic ones
    assert np.linalg.norm(res.U) < 0.95 * np.linalg.norm(det.U)
    assert np.all(np.abs(res.U[0]) < np.abs(det.U[0]))


@pytest.mark.parametrize("noisy, deterministic", [("ilqg", "ilqr"), ("sddp", "ddp")])
def test_additive_noise_gives_the_deterministic_solution(noisy, deterministic):
    task = unicycle(horizon=25)
    F = 0.3 * jnp.array([[1.0, 0.0], [0.5, 1.0], [0.0, 2.0]])
    problem = dataclasses.replace(task.problem, noise=lambda x, u, t, p: F)
    sp = solver_params(tol_fun=1e-12)
    cfg = dict(max_iterations=60)
    U0 = jnp.zeros((25, 2))
    x0 = jnp.asarray(task.x0)
    a = make_solver(problem, SolverConfig(variant=noisy, **cfg))(
        x0, U0, task.params, sp
    )
    b = make_solver(problem, SolverConfig(variant=deterministic, **cfg))(
        x0, U0, task.params, sp
    )
    assert int(a.status) == int(b.status) == CONVERGED
    np.testing.assert_allclose(a.U, b.U, atol=1e-8)
    np.testing.assert_allclose(a.K, b.K, atol=1e-7)
    # the noise only adds the constant gamma = 1/2 sum c^T S c (eq. 2.59)
    c = np.sqrt(task.problem.dt) * np.asarray(F)
    gamma = 0.5 * np.einsum("ip,tij,jp->", c, np.asarray(b.Vxx[1:]), c)
    np.testing.assert_allclose(a.cost - b.cost, gamma, rtol=1e-6)


def test_sddp_q_terms_are_exact_derivatives_of_the_expected_cost_to_go():
    """With a quadratic V, E[V(f + c xi)] = V(f) + 1/2 sum_i c_i^T S c_i exactly."""
    n, m, p = 3, 2, 2
    rng = np.random.default_rng(3)
    W, G = rng.normal(size=(n, n + m)), rng.normal(size=(n, p, n + m))
    f = lambda z: jnp.tanh(W @ z) + z[:n] ** 2 * 0.1
    c = lambda z: jnp.sin(G @ z) * (1 + z[n] ** 2)
    Vx, S = jnp.asarray(rng.normal(size=n)), jnp.asarray(np.eye(n) * 2 + 0.1)
    z0 = jnp.asarray(rng.normal(size=n + m))
    x_next = f(z0)

    def expected_q(z):
        c_z, dx = c(z), f(z) - x_next
        noise = 0.5 * jnp.einsum("ip,ij,jp->", c_z, S, c_z)
        return 0.5 * z @ z + Vx @ dx + 0.5 * dx @ S @ dx + noise

    # compiled, one program each: op by op the derivatives took most of the time
    J, Hf, dc, Hc = jax.jit(
        lambda z: (jax.jacfwd(f)(z), jax.hessian(f)(z), jax.jacfwd(c)(z),
                   jax.hessian(c)(z))
    )(z0)  # fmt: skip
    lin = Linearization(
        fx=J[:, :n],
        fu=J[:, n:],
        fxx=Hf[:, :n, :n],
        fxu=Hf[:, :n, n:],
        fuu=Hf[:, n:, n:],
        c=c(z0),
        cx=dc[..., :n],
        cu=dc[..., n:],
        cxx=Hc[..., :n, :n],
        cxu=Hc[..., :n, n:],
        cuu=Hc[..., n:, n:],
        lx=z0[:n],
        lu=z0[n:],
        lxx=jnp.eye(n),
        lux=jnp.zeros((m, n)),
        luu=jnp.eye(m),
        hx=None,
        hxx=None,
    )
    terms = jax.jit(q_terms, static_argnums=3)
    Qx, Qu, Qxx, Qux, Quu = terms(lin, Vx, S, Expansion(2, 2))
    g, H = jax.jit(lambda z: (jax.grad(expected_q)(z), jax.hessian(expected_q)(z)))(z0)
    np.testing.assert_allclose(jnp.concatenate([Qx, Qu]), g, atol=1e-10)
    np.testing.assert_allclose(Qxx, H[:n, :n], atol=1e-10)
    np.testing.assert_allclose(Qux, H[n:, :n], atol=1e-10)
    np.testing.assert_allclose(Quu, H[n:, n:], atol=1e-10)
    # iLQG keeps the first-order noise terms only (eqs 8.6-8.7), so it differs
    _, _, _, _, Quu1 = terms(lin, Vx, S, Expansion(1, 1))
    assert not np.allclose(Quu1, Quu, atol=1e-3)


def test_box_qp_matches_mujoco():
    rng = np.random.default_rng(4)
    for trial in range(20):
        m = int(rng.integers(1, 7))
        L = rng.normal(size=(m, m))
        H = L @ L.T + 0.1 * np.eye(m)
        g = 3.0 * rng.normal(size=m)
        lower = -rng.uniform(0.1, 1.0, size=m)
        upper = rng.uniform(0.1, 1.0, size=m)
        ref = np.zeros(m)
        R = np.zeros((m, m + 7))
        index = np.zeros(m, np.int32)
        rank = mujoco.mju_boxQP(ref, R, index, H, g, lower, upper)
        res = jax.jit(box_qp)(H, g, lower, upper)
        assert rank >= 0
        np.testing.assert_allclose(res.x, ref, atol=1e-6, err_msg=f"trial {trial}")
        assert int(np.sum(res.free)) == rank
        assert np.all(res.x >= lower) and np.all(res.x <= upper)


@pytest.mark.parametrize("box", ["boxqp", "clamp_step"])
def test_bounded_problem_never_leaves_its_bounds(box):
    task = unicycle(horizon=30)
    problem = dataclasses.replace(task.problem, lower=(-0.5, -0.4), upper=(0.5, 0.4))
    solver = make_solver(
        problem, SolverConfig(variant="ilqr", box=box, max_iterations=40)
    )
    res = solver(jnp.asarray(task.x0), jnp.zeros((30, 2)), task.params, solver_params())
    U = np.asarray(res.U)
    assert np.all(U >= np.array([-0.5, -0.4]) - 1e-12)
    assert np.all(U <= np.array([0.5, 0.4]) + 1e-12)
    assert np.isclose(np.max(np.abs(U[:, 0])), 0.5)  # the bound is active
    hist = np.asarray(res.cost_history)[: int(res.iterations) + 1]
    # the thesis's step-size reduction (Table 8.1) stalls once controls saturate
    # and says so; the box-QP keeps improving to a certified optimum
    assert hist[-1] < (0.5 if box == "boxqp" else 0.95) * hist[0]
    if box == "boxqp":
        assert int(res.status) == CONVERGED
    else:  # not optimal, and not reported so: the projected gradient is far from 0
        assert int(res.status) in (INFEASIBLE_BOX, MAX_ITERATIONS, STALLED)
        assert float(res.grad) > 1e-1
    if box == "boxqp":  # clamped directions get no feedback
        at_bound = np.isclose(np.abs(U[:, 0]), 0.5) & (
            np.abs(np.asarray(res.k[:, 0])) < 1e-9
        )
        assert np.any(at_bound)
        assert np.allclose(np.asarray(res.K)[at_bound, 0, :], 0.0)


def test_no_recompilation_across_iterations_and_start_states():
    task = unicycle(horizon=20)
    traces = []

    def counted(x0, U0, params, sp):
        traces.append(1)
        return solve(task.problem, SolverConfig(variant="ddp"), x0, U0, params, sp)

    solver = jax.jit(counted)
    U0, sp = jnp.zeros((20, 2)), solver_params()
    r1 = solver(jnp.asarray(task.x0), U0, task.params, sp)
    r2 = solver(jnp.array([0.5, -0.3, 0.2]), U0, task.params, sp)
    sp2 = solver_params(mu_init=1e-3, tol_grad=1e-6)
    r3 = solver(jnp.array([0.1, 0.2, -0.3]), U0, task.params, sp2)
    assert len(traces) == 1
    assert int(r1.iterations) > 1 and int(r2.iterations) > 1 and int(r3.iterations) > 1
    assert not np.allclose(r1.U, r2.U)


def test_mpc_warm_start_drives_the_unicycle_home():
    task = unicycle(horizon=20)
    mpc = make_mpc(task.problem, SolverConfig(variant="ilqr", max_iterations=20), 15)
    out = mpc(jnp.asarray(task.x0), jnp.zeros((20, 2)), task.params, solver_params())
    d = np.linalg.norm(np.asarray(out.X), axis=1)
    assert d[-1] < 0.3 * d[0]
    # warm starts: later re-solves need fewer iterations than the first
    assert np.mean(np.asarray(out.iterations[5:])) < int(out.iterations[0])


def test_settings_reject_bad_configs_before_work():
    with pytest.raises(ValueError, match="native_fd"):
        settings({"name": "ddp", "derivatives": "native_fd"})
    with pytest.raises(ValueError, match="unknown variant"):
        settings({"name": "lqg"})
    with pytest.raises(ValueError, match="box"):
        settings({"name": "ilqr", "box": "soft"})
    with pytest.raises(ValueError, match="alphas"):
        settings({"name": "ilqr", "alphas": [2.0]})


def test_regularised_value_update_is_the_riccati_of_the_regularised_model():
    """H = Q_uu + mu I in gains and value alike: Riccati with R + mu I (exact)."""
    A, B = _linear_system(2)
    problem = _lq_problem(A, B)
    U = jnp.zeros((T, M))
    X = rollout(problem, jnp.asarray(X0), U, {})
    lin = linearize(problem, X, U, {}, Expansion(1, 0))
    inf = jnp.full(M, jnp.inf)
    mu = 0.7
    bwd = backward_pass(lin, U, mu, 0.0, -inf, inf, U, Expansion(1, 0))
    gains, S0 = _riccati(A, B, R=R + mu * np.eye(M))
    np.testing.assert_allclose(bwd.K, gains, atol=1e-10)
    np.testing.assert_allclose(bwd.Vxx[0], S0, atol=1e-10)
    # the expected reduction is that of the regularised model: k^T Q_u + k^T H k / 2
    H = np.asarray(lin.luu) + np.einsum("ia,tij,jb->tab", B, bwd.Vxx[1:], B)
    H = H + mu * np.eye(M)
    k, Qu = np.asarray(bwd.k), np.asarray(bwd.Qu)
    dV = [np.sum(k * Qu), 0.5 * np.einsum("ta,tab,tb->", k, H, k)]
    np.testing.assert_allclose(bwd.dV, dV, rtol=1e-10)


def test_unicycle_converged_means_optimal_in_crocoddyls_iteration_count():
    task = unicycle(horizon=100)
    U0 = jnp.zeros((100, 2))
    rng = np.random.default_rng(1)
    X0s = jnp.asarray(np.concatenate([task.x0[None], rng.uniform(-1, 1, (15, 3))]))
    tight = solver_params(tol_fun=1e-14, tol_grad=1e-10)
    for variant in ("ilqr", "ddp"):
        # one of these starts needs 215 Gauss-Newton iterations (crocoddyl: 151)
        solver = make_solver(task.problem, SolverConfig(variant, max_iterations=300))
        batch = jax.vmap(solver, in_axes=(0, None, None, None))
        out = batch(X0s, U0, task.params, solver_params())
        ref = batch(X0s, U0, task.params, tight)
        assert np.all(np.asarray(out.status) == CONVERGED), variant
        # converged = within 1e-6 (relative) of the tightly converged cost
        np.testing.assert_allclose(out.cost, ref.cost, rtol=1e-6, err_msg=variant)
        # crocoddyl's DDP needs 8 iterations from (-1, -1, 1) (benchmarks/)
        assert int(out.iterations[0]) <= 10, (variant, int(out.iterations[0]))
        # the certificate (the default tolerances) holds at the returned solution
        tol_fun, tol_grad = DEFAULT_TOLERANCES["float64"]
        assert np.all(np.asarray(out.grad) <= tol_grad)
        assert np.all(
            np.asarray(out.expected_reduction) <= tol_fun * np.asarray(out.cost)
        )
        # only real decreases are accepted
        for h, n in zip(out.cost_history, out.iterations, strict=True):
            assert np.all(np.diff(np.asarray(h)[: int(n) + 1]) <= 0.0), variant


def _sin_noise_problem():
    """Scalar ``dx = (u - x) dt + 1.5 sin(u) cos(x) dw``: the second-order noise
    term makes ``Q_uu`` indefinite wherever ``|u| > pi / 4``."""
    return Problem(
        dynamics=lambda x, u, t, p: u - x,
        cost=lambda x, u, t, p: 0.5 * (x[0] - 1.0) ** 2 + 0.05 * u[0] ** 2,
        terminal_cost=lambda x, p: 5.0 * (x[0] - 1.0) ** 2,
        n_state=1,
        n_control=1,
        horizon=40,
        dt=0.05,
        noise=lambda x, u, t, p: (1.5 * jnp.sin(u[0]) * jnp.cos(x[0]))[None, None],
    )


@pytest.mark.parametrize("eig_fix", [False, True])
def test_sddp_with_an_indefinite_noise_term_ends_finite_and_non_negative(eig_fix):
    problem = _sin_noise_problem()
    config = SolverConfig(variant="sddp", eig_fix=eig_fix, max_iterations=100)
    res = make_solver(problem, config)(
        jnp.zeros(1), jnp.zeros((40, 1)), {}, solver_params()
    )
    assert STATUS_NAMES[int(res.status)] in ("converged", "stalled", "max_iterations")
    for name in ("X", "U", "k", "K", "cost", "Vxx", "mu"):
        assert np.all(np.isfinite(np.asarray(getattr(res, name)))), name
    # expected cost = deterministic cost + a noise term that is never negative
    det = float(trajectory_cost(problem, res.X, res.U, {}))
    assert 0.0 <= det <= float(res.cost)
    assert float(res.cost) < float(res.cost_history[0])
    assert int(res.status) == CONVERGED  # measured: converges in both settings


@pytest.mark.parametrize(
    "key, value",
    [
        ("mu_init", float("nan")),
        ("mu_min", float("nan")),
        ("mu_min", 0.0),
        ("mu_max", float("inf")),
        ("mu_max", 1e-9),
        ("mu_factor", 1.0),
        ("eig_lambda", float("nan")),
        ("eig_lambda", -1.0),
        ("alphas", [0.5, 2.0]),
        ("alphas", []),
        ("accept_ratio", 1.0),
        ("tol_fun", float("nan")),
        ("tol_fun", -1e-3),
        ("tol_grad", "small"),
    ],
)
def test_solver_params_refuse_bad_values_in_one_line(key, value):
    with pytest.raises(ValueError, match=key) as err:
        solver_params(**{key: value})
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "key, value",
    [
        ("variant", "lqg"),
        ("derivatives", "fd"),
        ("box", "soft"),
        ("max_iterations", 0),
        ("max_iterations", 2.5),
        ("boxqp_iterations", 0),
        ("mjx_batch_size", -1),
        ("unroll", 0),
        ("eig_fix", "yes"),
    ],
)
def test_solver_config_refuses_bad_values_in_one_line(key, value):
    with pytest.raises(ValueError, match=key) as err:
        SolverConfig(**{key: value})
    assert "\n" not in str(err.value)


def test_newton_weight_zero_is_the_gauss_newton_pass_and_one_the_full_one():
    """The fallback model of ddp / sddp (a weight in one trace) equals the
    first-order pass at 0; at 1 the second-order terms change the gains."""
    task = unicycle(horizon=5)  # curved dynamics: ddp's F, L, Z are non-zero
    noisy = dataclasses.replace(_sin_noise_problem(), horizon=5)  # M, N, G
    cases = [
        (task.problem, task.params, jnp.asarray(task.x0), Expansion(2, 0)),
        (noisy, {}, jnp.full(1, 0.2), Expansion(2, 2)),
    ]

    def bwd(problem, params, X, U, expansion, **kw):
        def expand_and_pass(params, X, U, kw):
            lin = linearize(problem, X, U, params, expansion)
            inf = jnp.full(problem.n_control, jnp.inf)
            return backward_pass(lin, U, 0.1, 0.0, -inf, inf, U, expansion, **kw)

        # compiled: op by op, the six passes took most of the test's time
        return jax.jit(expand_and_pass)(params, X, U, kw)

    for problem, params, x0, full in cases:
        gauss_newton = Expansion(1, min(full.noise_order, 1))
        U = 0.3 * jnp.ones((problem.horizon, problem.n_control))
        X = jax.jit(functools.partial(rollout, problem))(x0, U, params)
        args = (problem, params, X, U)
        a = bwd(*args, full, newton=jnp.zeros(()))
        b = bwd(*args, gauss_newton)
        np.testing.assert_allclose(a.k, b.k, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(a.K, b.K, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(a.Vxx, b.Vxx, rtol=1e-12, atol=1e-14)
        assert not np.allclose(bwd(*args, full).K, b.K, atol=1e-6)


def test_backward_pass_stops_at_the_failure_and_otherwise_equals_the_scan():
    """The backward pass is a loop of ``unroll`` steps a trip that ends after
    the trip where Q_uu + mu I fails: a successful pass in trips of 3 (40 =
    13 * 3 + 1, a left-over step) equals the step-by-step one bitwise in k, K,
    V and Q_u; a failed one is flagged by both, keeps the steps it reached
    equal, and leaves the steps after the failure NaN in both (a DDP model far
    from the optimum, batched too)."""
    task = unicycle(horizon=40)
    p, params = task.problem, task.params
    inf = jnp.full(2, jnp.inf)
    rng = np.random.default_rng(1)
    U = jnp.asarray(rng.normal(0.0, 0.3, (3, 40, 2)))
    X = jax.vmap(lambda u: rollout(p, jnp.asarray(task.x0), u, params))(U)
    names = ("k", "K", "Vx", "Vxx", "Qu", "dV")
    for expansion, mu, ok in (
        (Expansion(1, 0), 0.0, True),
        (Expansion(2, 0), 0.0, False),
    ):

        def bwd(X, U, unroll, expansion=expansion, mu=mu):
            lin = linearize(p, X, U, params, expansion)
            return backward_pass(
                lin, U, mu, 0.0, -inf, inf, U, expansion, unroll=unroll
            )

        loop, trips = (
            jax.jit(lambda X, U: bwd(X, U, 1)),
            jax.jit(lambda X, U: bwd(X, U, 3)),
        )
        batched = jax.jit(jax.vmap(lambda X, U: bwd(X, U, 1)))(X, U)
        for i in range(3):
            a, b = loop(X[i], U[i]), trips(X[i], U[i])
            assert bool(a.ok) == bool(b.ok) == bool(batched.ok[i]) == ok
            reached = np.isfinite(np.asarray(a.k)).all(axis=1)
            if ok:
                assert reached.all()
                for name in names:
                    np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
                continue
            # the last steps reached, then NaN from the failing step down to 0
            first_bad = int(np.flatnonzero(~reached).max())
            assert 0 < first_bad < 39 and not reached[: first_bad + 1].any()
            for name in ("k", "K", "Qu"):
                got, ref = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
                np.testing.assert_array_equal(
                    got[first_bad + 1 :], ref[first_bad + 1 :]
                )
                assert (
                    np.isnan(got[:first_bad]).all() and np.isnan(ref[:first_bad]).all()
                )
                # the batch runs with its axis last: the same to rounding
                np.testing.assert_allclose(getattr(batched, name)[i], got, rtol=1e-12)


def test_model_based_algorithms_default_to_float64():
    from helpers import composed
    from pijax.runner.trajopt import float64

    for name in ("ilqr", "ilqg", "ddp", "sddp"):
        algo = composed(["task=pendulum", f"algo={name}"])["algo"]
        assert float64({"x64": False, "algo": algo}), name
        assert not float64({"x64": False, "algo": {**algo, "x64": False}}), name
        assert float64({"x64": True, "algo": {**algo, "x64": False}}), name


def _frozen_objective(problem, params, S):
    """The noisy variants' objective with the value Hessians held at ``S``:
    ``U -> J(rollout(U), U) + 1/2 sum_k c_k^T S_{k+1} c_k`` (eq. 8.7, last line;
    ``S`` clipped to its PSD part as in the backward pass)."""
    from pijax.trajopt.backward import psd_part
    from pijax.trajopt.problem import noise_columns

    S = jax.vmap(psd_part)(S[1:])

    def objective(x0, U):
        X = rollout(problem, x0, U, params)
        ts = jnp.arange(U.shape[0])
        c = jax.vmap(lambda x, u, t: noise_columns(problem, x, u, t, params))(
            X[:-1], U, ts
        )
        noise = 0.5 * jnp.einsum("tip,tij,tjp->", c, S, c)
        return trajectory_cost(problem, X, U, params) + noise

    return objective


@pytest.mark.parametrize("line_search", ["sequential", "parallel"])
def test_sddp_box_qp_pendulum_converges_to_a_stationary_point(line_search):
    """Thesis Table 8.1 with control-multiplicative noise and the box-QP: the
    full step of the frozen-S model overshoots the fixed point (measured: the
    iterates cycled to the iteration cap, the noise term alternating 0.0112 /
    0.0117); the line search's overshoot test lets it converge, and the
    certified point is stationary (projected gradient, autodiff) for the
    expected cost with its own value Hessians held fixed."""
    task = pendulum(dynamics="jax", noise_scale=0.1)
    problem, T = task.problem, task.problem.horizon
    config = SolverConfig(
        "sddp", box="boxqp", max_iterations=150, line_search=line_search
    )
    x0, sp = jnp.asarray(task.x0), solver_params()
    res = make_solver(problem, config)(x0, jnp.zeros((T, 1)), task.params, sp)
    assert int(res.status) == CONVERGED, STATUS_NAMES[int(res.status)]
    assert int(res.iterations) < 100  # measured: 38 (sequential)
    assert float(res.expected_reduction) <= 1e-9 * float(res.cost)
    assert float(res.grad) <= 1e-5
    objective = _frozen_objective(problem, task.params, res.Vxx)
    value, g = jax.jit(jax.value_and_grad(objective, argnums=1))(x0, res.U)
    np.testing.assert_allclose(float(value), float(res.cost), rtol=1e-12)
    g = np.asarray(g)
    U = np.asarray(res.U)
    g = np.where(((U <= -2.0) & (g > 0)) | ((U >= 2.0) & (g < 0)), 0.0, g)
    assert np.abs(g).max() <= 2e-5  # measured: 6.6e-7
    assert np.any(np.abs(U) >= 2.0)  # the box is active
    hist = np.asarray(res.cost_history)[: int(res.iterations) + 1]
    assert np.all(np.isfinite(hist)) and hist[-1] < 1e-3 * hist[0]


def test_overshoot_test_leaves_noise_free_variants_and_batches_alone(monkeypatch):
    """The overshoot test needs a backward pass at each trial: only the noisy
    variants pay it. With zero noise sddp takes ddp's path without the
    extrapolation of full steps, which the noisy variants do not take (same
    iterates); a vmapped noisy solve equals the single solves."""
    from pijax.trajopt import solver as solver_module

    monkeypatch.setattr(solver_module, "_DOUBLINGS", 0)  # (read when traced)
    task = pendulum(dynamics="jax", noise_scale=0.0)
    T, x0, sp = task.problem.horizon, jnp.asarray(task.x0), solver_params()
    runs = {
        v: make_solver(task.problem, SolverConfig(v, box="boxqp", max_iterations=80))(
            x0, jnp.zeros((T, 1)), task.params, sp
        )
        for v in ("ddp", "sddp")
    }
    assert int(runs["ddp"].iterations) == int(runs["sddp"].iterations)
    np.testing.assert_allclose(runs["sddp"].U, runs["ddp"].U, atol=1e-10)
    assert int(runs["sddp"].status) == CONVERGED

    problem = _sin_noise_problem()
    solver = make_solver(problem, SolverConfig("sddp", max_iterations=60))
    X0, U0 = jnp.array([[0.0], [0.4], [-0.6]]), jnp.zeros((40, 1))
    batch = jax.vmap(solver, in_axes=(0, None, None, None))(X0, U0, {}, sp)
    compact = make_batch_solver(problem, SolverConfig("sddp", max_iterations=60))
    out = compact(X0, U0, {}, sp)
    for i in range(3):
        single = solver(X0[i], U0, {}, sp)
        np.testing.assert_allclose(batch.U[i], single.U, atol=1e-9)
        np.testing.assert_allclose(out.U[i], single.U, atol=1e-8)
        assert int(batch.status[i]) == int(out.status[i]) == int(single.status)
    assert int(batch.status[0]) == CONVERGED


def test_auto_derivatives_and_box_follow_the_problem():
    """SolverConfig's defaults (derivatives="auto", box="auto") resolve per
    problem: pure-JAX dynamics -> autodiff, an MJX step with a native model ->
    MuJoCo's finite differences on CPU (first or second order by variant), an
    RK4 model (which mjd_transitionFD refuses) -> mjx_autodiff; the box-QP only
    where the controls are bounded. Explicit settings are kept."""
    from pijax.trajopt import NativeModel

    assert jax.default_backend() == "cpu"
    free = unicycle().problem
    mj = pendulum().problem
    assert free.native is None and not free.bounded
    assert mj.native is not None and mj.bounded
    rk4_model = mj.native.model.__copy__()
    rk4_model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    rk4 = dataclasses.replace(mj, native=NativeModel(rk4_model))
    expect = {
        ("ilqr", "free"): ("autodiff", "none"),
        ("ddp", "free"): ("autodiff", "none"),
        ("ilqr", "mj"): ("native_fd", "boxqp"),
        ("ilqg", "mj"): ("native_fd", "boxqp"),
        ("ddp", "mj"): ("native_fd2", "boxqp"),
        ("sddp", "mj"): ("native_fd2", "boxqp"),
        ("ilqr", "rk4"): ("mjx_autodiff", "boxqp"),
        ("ddp", "rk4"): ("mjx_autodiff", "boxqp"),
    }
    problems = {"free": free, "mj": mj, "rk4": rk4}
    for (variant, name), (derivatives, box) in expect.items():
        cfg = SolverConfig(variant).for_problem(problems[name])
        assert (cfg.derivatives, cfg.box) == (derivatives, box), (variant, name)
    kept = SolverConfig("ilqr", derivatives="autodiff", box="clamp_step")
    assert kept.for_problem(mj) == kept
    with pytest.raises(ValueError, match="valid: auto, none, boxqp, clamp_step"):
        SolverConfig(box="clamp")
    with pytest.raises(ValueError, match="box='boxqp' needs a problem with control"):
        make_solver(free, SolverConfig(box="boxqp"))


def test_extrapolated_steps_reach_the_newton_optimum_in_fewer_iterations(monkeypatch):
    """Pendulum swing-up (T = 150): iLQR's Gauss-Newton model is more curved
    than the objective along its steps (the dropped V_x f_xx terms), so its
    full steps are too short and reduce the cost by about twice the model's
    expectation. The line search's extrapolation (doubling an accepted full
    step while the quadratic fit says doubling lowers the cost) must reach
    the same certified optimum (DDP's, from the exact Newton model, to 1e-6;
    and no farther from it than without) in at most half the iterations of
    the search without it (``_DOUBLINGS = 0``: the step sizes capped at 1)."""
    from pijax.trajopt import solver as solver_module

    task = pendulum(dynamics="jax", horizon=150)
    x0, U0, sp = jnp.asarray(task.x0), jnp.zeros((150, 1)), solver_params()

    def run(variant):
        return make_solver(task.problem, SolverConfig(variant))(x0, U0, task.params, sp)

    ext, newton = run("ilqr"), run("ddp")
    monkeypatch.setattr(solver_module, "_DOUBLINGS", 0)  # read when traced
    plain = run("ilqr")
    for res in (ext, newton, plain):
        assert int(res.status) == CONVERGED
    J = float(newton.cost)
    assert float(ext.cost) == pytest.approx(J, rel=1e-6)
    assert abs(float(ext.cost) - J) <= abs(float(plain.cost) - J)
    assert 2 * int(ext.iterations) <= int(plain.iterations)  # measured: 45 vs 143
