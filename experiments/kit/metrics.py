"""Learning-speed measures on the thesis's axes (roll-outs, fraction of the
initial cost)."""

from __future__ import annotations

import numpy as np

FRACTIONS = (0.1, 0.01)  # "roll-outs to reach 10 % / 1 % of the initial cost"


def rollouts_to(curve: np.ndarray, rollouts: np.ndarray, level: float) -> float:
    """First roll-out count at which the mean of ``curve [R, U + 1]`` over
    runs is <= ``level`` (``inf``: never)."""
    hit = np.flatnonzero(np.mean(curve, axis=0) <= level)
    return float(rollouts[hit[0]]) if hit.size else float("inf")


def rollouts_to_fraction(curve, rollouts, fraction: float) -> float:
    """Roll-outs until the mean cost is ``fraction`` of the mean initial cost."""
    return rollouts_to(curve, rollouts, fraction * float(np.mean(curve[:, 0])))


def rollouts_to_settle(curve, rollouts, level: float) -> float:
    """Roll-outs from which the mean of ``curve [R, U + 1]`` over runs stays
    ``<= level`` to the end of the run (``inf``: it ends above it). The
    thesis's speed reading (Figs 6.1c, 6.2, 6.3: curves shifted on a log
    roll-out axis) with ``level`` a multiple of the best final cost."""
    above = np.flatnonzero(~(np.mean(curve, axis=0) <= level))
    if above.size == 0:
        return float(rollouts[0])
    if above[-1] == len(rollouts) - 1:
        return float("inf")
    return float(rollouts[above[-1] + 1])


def final_cost(curve, fraction: float = 0.1) -> float:
    """Mean over runs of the mean cost over the last ``fraction`` of the
    updates of ``curve [R, U + 1]`` (at least the last one)."""
    c = np.asarray(curve, float)
    n = max(1, int(round(fraction * (c.shape[1] - 1))))
    return float(np.mean(c[:, -n:]))


def log_auc(curve: np.ndarray) -> float:
    """Mean over runs and updates of ``log(cost / initial cost)`` (lower: faster)."""
    c = np.asarray(curve, float)
    return float(np.mean(np.log(c / c[:, :1])))


def ratio(n: float, n_ref: float) -> float:
    """``n / n_ref`` (``inf`` where ``n`` never reached the level)."""
    if not np.isfinite(n):
        return float("inf")
    return n / n_ref if n_ref > 0 and np.isfinite(n_ref) else float("nan")
