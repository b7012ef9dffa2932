"""The studies' shared kit: what every thesis study imports.

``configs`` (Hydra compose of ``pijax-run``'s configs, the tuning grids),
``runs`` (runs of one algorithm on one task through
:func:`pijax.engine.run_batched`), ``metrics`` (roll-outs to a fraction of
the initial cost and to settle near the best final cost, final cost, ratios),
``optimum`` (the exact optimum of a noiseless cost), ``figures`` and
``report`` (the reproductions' PNGs and Markdown, the thesis's table).
"""
