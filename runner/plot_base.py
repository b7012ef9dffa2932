"""Plotting primitives of the runner and the studies: styles, pyplot, saving.

The one module :mod:`pijax.runner.plots` (the runner's figures) and
:mod:`pijax.runner.plots_arms` (the arm tasks' figures) both import, so that
neither imports the other back (``tests/test_layout.py``: no circles).

The first figure drawn selects matplotlib's Agg (file) backend unless the user
chose one (``MPLBACKEND``, a matplotlibrc, or ``matplotlib.use`` before);
importing this module changes nothing. ``from pijax.runner.plots import plt``
(or from this module) gives pyplot with that choice made.
"""

from __future__ import annotations

import pathlib

import numpy as np
from pijax.runner.io import _atomic_write  # temp name, umask, cleanup: one place

DASHES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)), (0, (1, 1)))
BAND_QUANTILES = (0.1, 0.9)

# One colour and line style per algorithm in every figure of the repository
# (issue 29): the reproductions, the runner's plots, compare_beyond, the arms.
# Keys are the registry's names (and "initial" for the movement before
# learning); grey (C7) is left for reference lines.
ALGO_STYLES: dict[str, dict] = {
    "initial": {"color": "0.45", "ls": (0, (3, 2))},
    "pi2": {"color": "C0", "ls": "-"},
    "pi2_literal": {"color": "C9", "ls": (0, (5, 1, 1, 1))},
    "reinforce": {"color": "C1", "ls": "--"},
    "gpomdp": {"color": "C2", "ls": "-."},
    "enac": {"color": "C3", "ls": ":"},
    "fd": {"color": "C4", "ls": (0, (1, 1))},
    "power": {"color": "C5", "ls": (0, (8, 2))},
    "pi2_cma": {"color": "C6", "ls": "--"},
    "pibb": {"color": "C8", "ls": "-."},
    "cmaes": {"color": "k", "ls": ":"},
    "mppi": {"color": "C1", "ls": "-"},
    "pi_control": {"color": "C2", "ls": "-"},
    "ilqr": {"color": "C3", "ls": "-"},
    "ilqg": {"color": "C4", "ls": "-"},
    "ddp": {"color": "C5", "ls": "-"},
    "sddp": {"color": "C6", "ls": "-"},
}
ALGO_LABELS: dict[str, str] = {
    "initial": "initial",
    "pi2": "PI2",
    "pi2_literal": "PI2 (literal: constant noise, no reuse)",
    "reinforce": "REINFORCE",
    "gpomdp": "GPOMDP (PG)",
    "enac": "eNAC",
    "fd": "FD",
    "power": "PoWER",
    "pi2_cma": "PI2-CMA",
    "pibb": "PI^BB",
    "cmaes": "CMA-ES",
}


def pyplot():
    """``matplotlib.pyplot``, Agg selected first unless a backend was chosen."""
    import matplotlib  # lazy: matplotlib (0.3 s) only when a figure is drawn

    if matplotlib.rcParams._get_backend_or_none() is None:  # nobody chose one
        matplotlib.use("Agg")
    import matplotlib.pyplot  # lazy: after the backend choice above

    return matplotlib.pyplot


def __getattr__(name: str):
    if name == "plt":  # ``from pijax.runner.plots import plt``
        return pyplot()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def line_style(k: int, n: int, algo: str | None = None) -> dict:
    """Matplotlib kwargs of curve ``k`` of ``n`` that may lie on top of each other.

    Colour and dash pattern: the algorithm's own (:data:`ALGO_STYLES`) when
    ``algo`` names one, else ``C{k}`` and ``DASHES[k]``; a width decreasing
    with ``k`` (later, thinner curves are drawn above earlier, wider ones).
    """
    width = 1.2 + 1.6 * (n - 1 - k) / max(n - 1, 1)
    own = ALGO_STYLES.get(algo) if algo is not None else None
    return {
        "color": own["color"] if own else f"C{k % 10}",
        "ls": own["ls"] if own else DASHES[k % len(DASHES)],
        "lw": width,
        "zorder": 2 + k,
    }


def band(curve: dict, log: bool) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper edge of a learning curve's spread over runs.

    With per-run curves ``curve["runs"]: [R, U+1]``: the ``BAND_QUANTILES``
    (10 % and 90 %) over runs, positive wherever the costs are. Else from
    ``mean`` and ``std``: ``mean +- std`` on a linear axis; on a log axis the
    same spread in log space, ``mean / (1 + std / mean) .. mean (1 + std /
    mean)``, which stays above zero where ``mean - std`` would not.
    """
    if curve.get("runs") is not None:
        runs = np.asarray(curve["runs"], float)
        lo, hi = np.nanquantile(runs, BAND_QUANTILES, axis=0)
        return lo, hi
    m, s = np.asarray(curve["mean"], float), np.asarray(curve["std"], float)
    if log:
        factor = 1.0 + s / np.abs(m)
        return m / factor, m * factor
    return np.maximum(m - s, 0.0 if np.all(m >= 0) else -np.inf), m + s


def save_figure(fig, path) -> None:
    """Save a figure atomically and close it."""
    path = pathlib.Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    try:
        _atomic_write(
            path, lambda fh: fig.savefig(fh, format=fmt, dpi=110, bbox_inches="tight")
        )
    finally:
        pyplot().close(fig)
