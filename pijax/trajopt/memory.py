"""Memory estimates of a trajectory-optimisation solve, from its tensor shapes.

A guard for callers (the ``pijax-run`` runner refuses a run above its memory
limit before compiling anything): the bytes of the arrays a solve holds per
horizon step, times the horizon. ``n`` states, ``m`` controls, ``T`` steps.

Per step of the model-based solvers (:func:`pijax.trajopt.make_solver`):
the dynamics and cost derivatives ``f_x, f_u`` (``n (n + m)``) and
``l_xx, l_xu, l_uu`` (``(n + m)^2``), the second-order dynamics terms of DDP /
SDDP (thesis eq. 2.92, ``n (n + m)^2``), the gains ``K, k`` (``m n + m``) and the
trajectory ``x, u`` (``n + m``); a parallel line search holds all of these for
every step size at once. Path-integral control (thesis Table 4.1) holds
``samples`` trajectories ``[K, T, n + m]``. Both times :data:`TEMPORARIES` for
XLA's temporaries.
"""

from __future__ import annotations

# intermediate copies XLA keeps next to each array (a measured upper bound)
TEMPORARIES = 4
# variants whose backward pass uses the second-order dynamics terms
SECOND_ORDER = ("ddp", "sddp")


def solver_bytes(
    n: int,
    m: int,
    T: int,
    *,
    variant: str,
    line_search: str = "sequential",
    n_alphas: int | None = None,
    itemsize: int = 8,
) -> tuple[int, str]:
    """Bytes of one solve of ``variant`` and the formula, for a message.

    Args:
        n, m, T: state and control sizes, horizon.
        variant: ``ilqr`` / ``ilqg`` / ``ddp`` / ``sddp`` / ``fddp``.
        line_search: ``"parallel"`` evaluates every step size at once.
        n_alphas: the number of line-search step sizes (``None``: the
            default of :func:`pijax.trajopt.solver_params`).
        itemsize: bytes of a number (8 in float64).
    """
    per_step = n * (n + m) + (n + m) ** 2 + m * n + m + n + m
    if variant in SECOND_ORDER:
        per_step += n * (n + m) ** 2
    if line_search == "parallel":
        if n_alphas is None:
            from pijax.trajopt.solver import solver_params  # lazy: builds arrays

            n_alphas = len(solver_params().alphas)
        per_step *= n_alphas
    formula = (
        f"T={T} x derivatives of n={n}, m={m} x step sizes x {TEMPORARIES} x bytes"
    )
    return TEMPORARIES * itemsize * T * per_step, formula


def pi_control_bytes(
    n: int, m: int, T: int, *, samples: int, itemsize: int = 8
) -> tuple[int, str]:
    """Bytes of path-integral control's ``samples`` trajectories and the formula."""
    formula = f"samples x T={T} x (n + m)={n + m} x {TEMPORARIES} x bytes"
    return TEMPORARIES * itemsize * T * samples * (n + m), formula
