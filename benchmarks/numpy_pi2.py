"""A plain NumPy implementation of one PI2 update on a kinematic DMP task.

Written independently of pijax's JAX code, straight from thesis Table 6.1 and
eqs 6.1-6.3 / 6.22-6.27, as the reference for ``benchmarks/pi2_throughput.py``
and for ``tests/test_pi2.py``: vectorised over rollouts and DOF, a Python loop
over time steps (how one would write it in NumPy).
"""

from __future__ import annotations

import numpy as np


def dmp_rollouts(
    theta_t, y0, goal, *, dt, tau, alpha_z, beta_z, alpha_x, centres, widths, modified
):
    """Integrate ``K`` multi-DOF DMPs; ``theta_t: [K, N, D, B]``.

    Returns ``y [K, N+1, D]``, ``f [K, N, D]``, ``basis [N, D, B]``, ``psi [N, B]``.
    """
    K, N, D, B = theta_t.shape
    x = (1.0 - dt * alpha_x / tau) ** np.arange(N + 1)
    psi = np.exp(-0.5 * widths * (x[:N, None] - centres) ** 2)
    norm = psi * x[:N, None] / psi.sum(axis=1, keepdims=True)
    scale = np.full(D, alpha_z * beta_z) if modified else goal - y0
    basis = norm[:, None, :] * scale[None, :, None]
    y = np.empty((K, N + 1, D))
    f = np.empty((K, N, D))
    y[:, 0] = y0
    z = np.zeros((K, D))
    k_spring = alpha_z * beta_z
    for i in range(N):
        f[:, i] = np.sum(basis[i] * theta_t[:, i], axis=-1)
        zdot = k_spring * (goal - y[:, i]) - alpha_z * z + f[:, i]
        if modified:
            zdot -= k_spring * (goal - y0) * x[i]
        z = z + dt * zdot / tau
        y[:, i + 1] = y[:, i] + dt * z / tau
    return y, f, basis, psi


def viapoint_ndof_costs(y, f, *, via_idx, via=(0.5, 0.5)):
    """State costs ``q [K, N]`` of eqs 6.30-6.32 (phi = 0, eq. 6.33)."""
    K, _, D = y.shape
    w = np.arange(D, 0, -1, dtype=float)
    w /= w.sum()
    q = 0.1 * np.sum(w * f**2, axis=-1)
    ang = np.cumsum(y[:, via_idx], axis=-1)
    ee = np.stack([np.cos(ang).sum(-1), np.sin(ang).sum(-1)], axis=-1) / D
    q[:, via_idx] += 1e8 * np.sum((np.asarray(via) - ee) ** 2, axis=-1)
    return q, np.zeros(K), w


def pi2_update(theta, eps, q, phi, basis, psi, R, h=10.0):
    """One PI2 parameter update (Table 6.1), ``theta [D, B]``, ``eps [K, N, D, B]``."""
    K, N, D, B = eps.shape
    gg = np.sum(basis**2, axis=-1, keepdims=True)  # [N, D, 1]
    m_eps = basis * np.sum(basis * eps, axis=-1, keepdims=True) / gg  # M_t eps_t
    ctrl = 0.5 * R[None, None, :] * np.sum((theta + m_eps) ** 2, axis=-1)  # [K, N, D]
    S = np.zeros((K, N, D))
    acc = phi[:, None].repeat(D, axis=1)
    for i in range(N - 1, -1, -1):  # cost-to-go, eq. 6.23
        acc = acc + q[:, i, None] + ctrl[:, i]
        S[:, i] = acc
    s_min, s_max = S.min(axis=0), S.max(axis=0)
    span = np.where(s_max > s_min, s_max - s_min, 1.0)
    P = np.exp(-h * (S - s_min) / span)  # eq. 6.27
    P /= P.sum(axis=0)  # eq. 6.22
    dtheta_t = np.einsum("knd,kndb->ndb", P, m_eps)  # eq. 6.24
    wts = (N - np.arange(N))[:, None] * psi  # [N, B], eq. 6.25
    return np.einsum("nb,ndb->db", wts, dtheta_t) / wts.sum(axis=0)


def viapoint_ndof_update(task, theta, eps):
    """One full PI2 update on pijax's ``viapoint_ndof`` task in NumPy: the
    rollouts of ``theta + eps`` and eqs 6.22-6.27; returns the new ``theta``.

    Only the task's constants are read from the pijax object; the kernels
    (eq. 6.3, centres equally spaced in time through the canonical system,
    widths from the spacing) are rebuilt here.
    """
    s, d = task.settings, task.dmp
    theta, eps = np.asarray(theta, float), np.asarray(eps, float)
    centres = np.exp(-s.alpha_x * np.linspace(0.0, 1.0, s.n_basis))
    spacing = np.abs(np.diff(centres))
    widths = 1.0 / (d.width * np.append(spacing, spacing[-1])) ** 2
    y, f, basis, psi = dmp_rollouts(
        theta + eps,
        np.asarray(task.y0),
        np.asarray(task.goal),
        dt=s.dt,
        tau=d.tau,
        alpha_z=s.alpha_z,
        beta_z=s.beta_z,
        alpha_x=s.alpha_x,
        centres=centres,
        widths=widths,
        modified=d.modified,
    )
    q, phi, w = viapoint_ndof_costs(y, f, via_idx=int(round(0.3 / s.dt)))
    return theta + pi2_update(theta, eps, q, phi, basis, psi, w)
