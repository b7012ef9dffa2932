"""Dynamic Movement Primitives (thesis section 6.1).

Conventions used everywhere in pijax:

* ``D`` DOF (or parameter blocks), ``B`` basis functions, ``N`` integration
  steps. Time index ``i = 0 .. N-1`` is the step at which ``theta + eps_i`` is
  applied; states are reported at ``t_0 .. t_N`` (``N + 1`` points), so the
  state at 300 ms with ``dt = 0.01`` is ``y[30]``.
* Parameters ``theta: [D, B]``; time-varying (noisy) parameters
  ``theta_t: [N, D, B]`` (thesis Table 6.1, ``theta + eps_t``).
* Integration is semi-implicit Euler (velocity first, then position) with a
  ``lax.scan`` over time; it is differentiable (``jax.grad`` through a rollout).

Formulations of the discrete (point-attractor) system, selected by
``DMPConfig.formulation``:

``"thesis"`` (alias ``"ijspeert2003"``), thesis eqs 6.1-6.3::

    tau z' = alpha_z (beta_z (g - y) - z) + f          # eq. 6.1
    tau y' = z
    tau x' = -alpha_x x
    f = sum_i psi_i theta_i x / sum_i psi_i * (g - y0)  # eq. 6.2
    psi_i = exp(-0.5 h_i (x - c_i)^2)                    # eq. 6.3

  The forcing term is scaled by the amplitude ``g - y0``: the primitive is
  spatially invariant but degenerates when ``g ~ y0`` (the basis vector, and
  so PI2's projection ``M_t``, vanishes).

``"ijspeert2013"``, the modified transformation system (Hoffmann et al. 2009,
Pastor et al. 2009) presented in Ijspeert et al. 2013::

    tau z' = K (g - y) - D z - K (g - y0) x + K f,   K = alpha_z beta_z, D = alpha_z
    f = sum_i psi_i theta_i x / sum_i psi_i          # no (g - y0) scaling

  The ``- K (g - y0) x`` term removes the initial jump of the spring, and the
  forcing no longer depends on ``g - y0``, so a movement with ``g = y0`` can
  still be shaped and a goal change does not mirror the learned shape. Weights
  of the two forms differ by the factor ``K / (g - y0)`` and the offset term.

The rhythmic (limit-cycle) primitive, eqs 6.4-6.6, uses the phase oscillator
``tau phi' = 1`` with a Hopf-like amplitude oscillator ``(v1, v2)`` and von
Mises kernels ``psi_i = exp(h_i (cos(phi - c_i) - 1))``; its period is
``2 pi tau``.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

FORMULATIONS = ("thesis", "ijspeert2003", "ijspeert2013")


@dataclasses.dataclass(frozen=True)
class DMPConfig:
    """Static (shape-fixing, hashable) settings of a discrete DMP.

    Attributes:
        n_dof: number of DOF ``D``.
        n_basis: number of Gaussian kernels ``B``.
        duration: movement duration in seconds.
        dt: integration step in seconds.
        time_constant: ``tau`` of eq. 6.1 in seconds; ``None`` means
            ``tau = duration``. The CLMC lab's ``dcp.m`` (Schaal 2007) runs its
            constants for a nominal 0.5 s movement, ``tau_lab = 0.5 / duration``
            multiplying the derivatives, i.e. ``time_constant = duration / 0.5``
            (1 s for the thesis's 0.5 s movements).
        alpha_z, beta_z: spring-damper constants of eq. 6.1 (critically damped
            for ``beta_z = alpha_z / 4``).
        alpha_x: canonical-system decay; ``x(duration) = exp(-alpha_x)``.
        width: kernel overlap factor; ``h_i = (width * (c_{i+1} - c_i))^-2``.
        formulation: ``"thesis"`` / ``"ijspeert2003"`` or ``"ijspeert2013"``.
    """

    n_dof: int = 1
    n_basis: int = 10
    duration: float = 0.5
    dt: float = 0.01
    alpha_z: float = 25.0
    beta_z: float = 6.25
    alpha_x: float = 25.0 / 3.0
    width: float = 0.55
    formulation: str = "thesis"
    time_constant: float | None = None

    def __post_init__(self):
        if self.formulation not in FORMULATIONS:
            raise ValueError(
                f"unknown DMP formulation {self.formulation!r}; "
                f"valid: {', '.join(FORMULATIONS)}"
            )
        if self.n_dof < 1:
            raise ValueError(f"n_dof must be >= 1, got {self.n_dof}")
        if self.n_basis < 2:
            raise ValueError(f"n_basis must be >= 2, got {self.n_basis}")
        if not (self.dt > 0 and self.duration > self.dt):
            raise ValueError("need 0 < dt < duration")
        if self.time_constant is not None and not self.time_constant > 0:
            raise ValueError(f"time_constant must be > 0, got {self.time_constant}")

    @property
    def n_steps(self) -> int:
        """Number of integration steps ``N``."""
        return int(round(self.duration / self.dt))

    @property
    def tau(self) -> float:
        """``tau`` of eq. 6.1 (``time_constant``, or ``duration`` when unset)."""
        return self.duration if self.time_constant is None else self.time_constant

    @property
    def modified(self) -> bool:
        """Whether the forcing uses Ijspeert 2013's modified transformation
        system (``formulation="ijspeert2013"``)."""
        return self.formulation == "ijspeert2013"


def config_from(settings, n_dof: int) -> DMPConfig:
    """A :class:`DMPConfig` for ``n_dof`` DOF whose other fields come from
    ``settings`` (any object with some of the same attribute names)."""
    names = [f.name for f in dataclasses.fields(DMPConfig) if f.name != "n_dof"]
    kw = {k: getattr(settings, k) for k in names if hasattr(settings, k)}
    return DMPConfig(n_dof=n_dof, **kw)


class DMPTrajectory(NamedTuple):
    """One DMP rollout.

    Attributes:
        y, yd, ydd: positions, velocities, accelerations ``[N + 1, D]`` at
            ``t_0 .. t_N`` (``ydd[N]`` repeats the last step).
        x: canonical phase ``[N + 1]``.
        f: forcing term applied at each step ``[N, D]`` (``g_t^T theta_t``).
        psi: raw kernel activations ``[N, B]`` (eq. 6.3), the time-averaging
            weights of eq. 6.25.
        basis: PI2's basis vectors ``g_t`` ``[N, D, B]`` (eq. 6.11), so that
            ``f[i, d] = basis[i, d] @ theta_t[i, d]``.
    """

    y: jax.Array
    yd: jax.Array
    ydd: jax.Array
    x: jax.Array
    f: jax.Array
    psi: jax.Array
    basis: jax.Array


def kernel_centres(cfg: DMPConfig) -> tuple[np.ndarray, np.ndarray]:
    """Kernel centres ``c`` and bandwidths ``h`` (eq. 6.3), each ``[B]``.

    Centres are equally spaced in time over the movement, mapped through the
    canonical system, ``c_i = exp(-alpha_x t_i / tau)``, ``t_i`` from 0 to
    ``duration`` (as ``dcp.m``: ``t = linspace(0, 0.5)`` for its nominal
    0.5 s movement); widths ``h_i = (width (c_{i+1} - c_i))^-2``, the last
    repeated.
    """
    t = np.linspace(0.0, cfg.duration, cfg.n_basis)
    c = np.exp(-cfg.alpha_x * t / cfg.tau)
    dc = np.abs(np.diff(c))
    dc = np.append(dc, dc[-1])
    h = 1.0 / (cfg.width * dc) ** 2
    return c, h


def phase(cfg: DMPConfig) -> jax.Array:
    """Canonical system ``x`` at ``t_0 .. t_N`` (Euler-integrated, ``[N + 1]``)."""
    decay = 1.0 - cfg.dt * cfg.alpha_x / cfg.tau
    return jnp.asarray(decay ** np.arange(cfg.n_steps + 1))


def activations(cfg: DMPConfig) -> jax.Array:
    """Kernel activations ``psi`` at ``t_0 .. t_{N-1}``, ``[N, B]`` (eq. 6.3)."""
    c, h = kernel_centres(cfg)
    x = phase(cfg)[:-1, None]
    return jnp.exp(-0.5 * h * (x - c) ** 2)


def basis_vectors(cfg: DMPConfig, y0: jax.Array, goal: jax.Array) -> jax.Array:
    """PI2's basis vectors ``g_t`` ``[N, D, B]`` (eqs 6.2, 6.11)."""
    psi = activations(cfg)
    x = phase(cfg)[:-1, None]
    normalised = psi * x / jnp.sum(psi, axis=-1, keepdims=True)  # [N, B]
    if cfg.modified:
        scale = jnp.full_like(
            jnp.asarray(goal, dtype=psi.dtype), cfg.alpha_z * cfg.beta_z
        )
    else:
        scale = goal - y0
    return normalised[:, None, :] * scale[None, :, None]


def _broadcast_theta(cfg: DMPConfig, theta: jax.Array) -> jax.Array:
    theta = jnp.asarray(theta)
    if theta.ndim == 2:
        theta = jnp.broadcast_to(theta, (cfg.n_steps,) + theta.shape)
    expected = (cfg.n_steps, cfg.n_dof, cfg.n_basis)
    if theta.shape != expected:
        raise ValueError(f"theta must be [D, B] or {list(expected)}, got {theta.shape}")
    return theta


def rollout(
    cfg: DMPConfig, y0: jax.Array, goal: jax.Array, theta: jax.Array
) -> DMPTrajectory:
    """Integrate a multi-DOF discrete DMP.

    Args:
        cfg: static settings.
        y0: start positions ``[D]``.
        goal: goals ``[D]``.
        theta: weights ``[D, B]`` or time-varying weights ``[N, D, B]``.

    Returns:
        The ``DMPTrajectory``.

    Example:
        >>> cfg = DMPConfig(n_dof=2)
        >>> traj = rollout(cfg, jnp.zeros(2), jnp.ones(2), jnp.zeros((2, 10)))
    """
    y0 = jnp.asarray(y0, dtype=jnp.result_type(float))
    goal = jnp.asarray(goal, dtype=y0.dtype)
    theta_t = _broadcast_theta(cfg, theta)
    basis = basis_vectors(cfg, y0, goal)  # [N, D, B]
    forcing = jnp.einsum("ndb,ndb->nd", basis, theta_t)  # f_t = g_t^T theta_t
    return rollout_forcing(cfg, y0, goal, forcing)  # the one integrator, eq. 6.1


def fit(
    cfg: DMPConfig,
    y_demo: jax.Array,
    goal: jax.Array | None = None,
    ridge: float = 0.0,
) -> jax.Array:
    """Weights that make the DMP reproduce a demonstration (imitation).

    The forcing targets are obtained by inverting the discrete integrator, so a
    trajectory produced by :func:`rollout` is recovered exactly; any other
    demonstration is fitted in the least-squares sense.

    Args:
        cfg: static settings; the demonstration must have ``N + 1`` samples
            spaced ``cfg.dt`` apart, start at rest.
        y_demo: ``[N + 1, D]`` positions; ``y0 = y_demo[0]``.
        goal: ``[D]`` goal of the primitive; defaults to ``y_demo[-1]`` (pass the
            true goal when the demonstration has not converged to it).
        ridge: optional Tikhonov regulariser (absolute, on ``theta``); 0 gives
            the plain least-squares solution.

    Returns:
        ``theta: [D, B]``.
    """
    y_demo = jnp.asarray(y_demo, dtype=jnp.result_type(float))
    if y_demo.ndim == 1:
        y_demo = y_demo[:, None]
    if y_demo.shape != (cfg.n_steps + 1, cfg.n_dof):
        raise ValueError(
            f"demonstration must be [{cfg.n_steps + 1}, {cfg.n_dof}], "
            f"got {y_demo.shape}"
        )
    y0 = y_demo[0]
    goal = y_demo[-1] if goal is None else jnp.asarray(goal, dtype=y0.dtype)
    tau, dt = cfg.tau, cfg.dt
    K, Dz = cfg.alpha_z * cfg.beta_z, cfg.alpha_z
    z_next = tau * jnp.diff(y_demo, axis=0) / dt  # z_1 .. z_N
    z = jnp.concatenate([jnp.zeros_like(y0)[None], z_next[:-1]], axis=0)  # z_0..z_{N-1}
    y = y_demo[:-1]
    zdot = tau * (z_next - z) / dt
    x = phase(cfg)[:-1, None]
    target = zdot - (K * (goal - y) - Dz * z)
    if cfg.modified:
        target = target + K * (goal - y0) * x
    basis = basis_vectors(cfg, y0, goal)  # [N, D, B]

    def solve(G, t):
        if ridge > 0:
            G = jnp.concatenate([G, jnp.sqrt(ridge) * jnp.eye(G.shape[1])], axis=0)
            t = jnp.concatenate([t, jnp.zeros(G.shape[1])])
        return jnp.linalg.lstsq(G, t)[0]

    return jax.vmap(solve, in_axes=(1, 1))(basis, target)


def min_jerk(y0, goal, duration: float, dt: float) -> np.ndarray:
    """Minimum-jerk trajectory ``[N + 1, D]`` from rest at ``y0`` to rest at goal."""
    y0 = np.atleast_1d(np.asarray(y0, dtype=float))
    goal = np.atleast_1d(np.asarray(goal, dtype=float))
    n = int(round(duration / dt))
    s = np.arange(n + 1)[:, None] / n
    shape = 10 * s**3 - 15 * s**4 + 6 * s**5
    return y0 + (goal - y0) * shape


# ----------------------------------------------------------------- rhythmic


@dataclasses.dataclass(frozen=True)
class RhythmicDMPConfig:
    """Static settings of a rhythmic (limit-cycle) DMP, eqs 6.4-6.6.

    Attributes:
        n_dof, n_basis: shapes.
        period: oscillation period in seconds; ``tau = period / (2 pi)``.
        duration, dt: integration horizon and step.
        alpha_z, beta_z: transformation-system constants (eq. 6.1).
        mu: convergence rate of the Hopf-like amplitude oscillator (eq. 6.4).
        width: von Mises concentration ``h`` of every kernel.
    """

    n_dof: int = 1
    n_basis: int = 10
    period: float = 1.0
    duration: float = 4.0
    dt: float = 0.002
    alpha_z: float = 25.0
    beta_z: float = 6.25
    mu: float = 1.0
    width: float = 2.5

    @property
    def n_steps(self) -> int:
        """Number of integration steps ``N``."""
        return int(round(self.duration / self.dt))

    @property
    def tau(self) -> float:
        """Time constant ``tau = period / (2 pi)`` of the phase oscillator."""
        return self.period / (2.0 * np.pi)


class RhythmicTrajectory(NamedTuple):
    """``y, yd, ydd: [N + 1, D]``, ``phi: [N + 1]``, ``v: [N + 1, 2]``,
    ``f: [N, D]``, ``psi: [N, B]``, ``basis: [N, D, B]``."""

    y: jax.Array
    yd: jax.Array
    ydd: jax.Array
    phi: jax.Array
    v: jax.Array
    f: jax.Array
    psi: jax.Array
    basis: jax.Array


def rhythmic_rollout(
    cfg: RhythmicDMPConfig,
    y0: jax.Array,
    anchor: jax.Array,
    theta: jax.Array,
    amplitude: float | jax.Array = 1.0,
    v_start: float = 1.0,
) -> RhythmicTrajectory:
    """Integrate a rhythmic DMP (eqs 6.4-6.6) from rest at ``y0``.

    Args:
        y0: ``[D]`` start; anchor: ``[D]`` set point ``g`` of the oscillation.
        theta: ``[D, B]`` weights (or ``[N, D, B]``).
        amplitude: ``r`` of the amplitude oscillator (scales the forcing).
        v_start: initial radius of ``(v1, v2)`` as a fraction of ``r`` (1: on the
            limit cycle; any value > 0 converges to it).
    """
    y0 = jnp.asarray(y0, dtype=jnp.result_type(float))
    anchor = jnp.asarray(anchor, dtype=y0.dtype)
    theta = jnp.asarray(theta, dtype=y0.dtype)
    if theta.ndim == 2:
        theta = jnp.broadcast_to(theta, (cfg.n_steps,) + theta.shape)
    c = jnp.linspace(0.0, 2 * jnp.pi, cfg.n_basis, endpoint=False)
    tau, dt, r = cfg.tau, cfg.dt, amplitude
    K, Dz = cfg.alpha_z * cfg.beta_z, cfg.alpha_z

    def step(carry, th):
        phi, v, y, z = carry
        psi = jnp.exp(cfg.width * (jnp.cos(phi - c) - 1.0))  # von Mises kernels
        g_vec = psi / jnp.sum(psi) * r  # eq. 6.6 basis
        f = th @ g_vec  # [D]
        rho = jnp.sqrt(jnp.sum(v**2))
        radial = -cfg.mu * (rho - r) / rho  # eqs 6.4-6.5: radial part ...
        # ... integrated by Euler, the rotational part (v1' = -v2, v2' = v1)
        # exactly, so that the limit cycle has radius r and period 2 pi tau.
        c_, s_ = jnp.cos(dt / tau), jnp.sin(dt / tau)
        v_rot = jnp.stack([c_ * v[0] - s_ * v[1], s_ * v[0] + c_ * v[1]])
        v_next = v_rot * (1.0 + dt * radial / tau)
        zdot = K * (anchor - y) - Dz * z + f
        z_new = z + dt * zdot / tau
        y_new = y + dt * z_new / tau
        new = (phi + dt / tau, v_next, y_new, z_new)
        out = (phi + dt / tau, v_next, y_new, z_new / tau, zdot / tau**2, f, psi)
        return new, out + (jnp.broadcast_to(g_vec, th.shape),)

    v0 = jnp.stack([jnp.asarray(v_start, y0.dtype) * r, jnp.zeros((), y0.dtype)])
    zero = jnp.zeros_like(y0)
    init = (jnp.zeros((), y0.dtype), v0, y0, zero)
    _, (phis, vs, ys, yds, ydds, fs, psis, gs) = jax.lax.scan(step, init, theta)
    cat = lambda a0, a: jnp.concatenate([a0[None], a], axis=0)
    return RhythmicTrajectory(
        y=cat(y0, ys),
        yd=cat(zero, yds),
        ydd=jnp.concatenate([ydds, ydds[-1:]], axis=0),
        phi=cat(init[0], phis),
        v=cat(v0, vs),
        f=fs,
        psi=psis,
        basis=gs,
    )


# ----------------------------------------------------- forcing-driven rollout


def rollout_forcing(
    cfg: DMPConfig, y0: jax.Array, goal: jax.Array, forcing: jax.Array
) -> DMPTrajectory:
    """:func:`rollout` driven by its forcing term ``f_t = g_t^T theta_t``.

    The basis ``g_t`` of a discrete DMP depends only on the phase, so the
    forcing ``[N, D]`` determines the motion; PI2's structured-noise fast path
    (:mod:`pijax.pi2`) computes it from ``[K, D, B]`` held noise and never
    forms ``theta_t: [N, D, B]``. :func:`rollout` computes the forcing of its
    ``theta_t`` and calls this function: one integrator (eq. 6.1).

    Args:
        cfg: static settings; y0, goal: ``[D]``; forcing: ``[N, D]``.
    """
    y0 = jnp.asarray(y0, dtype=jnp.result_type(float))
    goal = jnp.asarray(goal, dtype=y0.dtype)
    forcing = jnp.asarray(forcing, y0.dtype)
    x = phase(cfg)
    K, Dz, tau, dt = cfg.alpha_z * cfg.beta_z, cfg.alpha_z, cfg.tau, cfg.dt
    offset = K * (goal - y0)

    def step(carry, inputs):
        y, z = carry
        f, x_i = inputs
        zdot = K * (goal - y) - Dz * z + f  # eq. 6.1, times tau
        if cfg.modified:
            zdot = zdot - offset * x_i  # Hoffmann/Pastor 2009 term
        z_new = z + dt * zdot / tau
        y_new = y + dt * z_new / tau  # semi-implicit Euler
        return (y_new, z_new), (y_new, z_new / tau, zdot / tau**2)

    zero = jnp.zeros_like(y0)
    _, (ys, yds, ydds) = jax.lax.scan(step, (y0, zero), (forcing, x[:-1]))
    y = jnp.concatenate([y0[None], ys], axis=0)
    yd = jnp.concatenate([zero[None], yds], axis=0)
    ydd = jnp.concatenate([ydds, ydds[-1:]], axis=0)
    basis = basis_vectors(cfg, y0, goal)
    return DMPTrajectory(y, yd, ydd, x, forcing, activations(cfg), basis)
