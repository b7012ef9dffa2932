"""Pieces of ``python -m pijax.experiments.reproduce`` (thesis section 6.4).

``configs`` (Hydra compose of task and algorithm configs, the tuning grids),
``optimum`` (the exact optimum of a noiseless cost), ``metrics`` (roll-outs to
a fraction of the initial cost and to settle near the best final cost, the
final cost, ratios), ``runs`` (runs through :func:`pijax.engine.run_batched`),
``tuning`` (vmapped grid search on the final cost),
``figures`` and ``report`` (PNGs and Markdown).
"""
