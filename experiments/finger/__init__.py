"""Reproduce thesis Figs 8.1-8.19: the tendon-driven index finger under iLQG.

Usage::

    python -m pijax.experiments.finger                      # both tasks, both models
    python -m pijax.experiments.finger --tasks finger_flex --models A --no-compare

Each case is built as the runner builds it (Hydra config ``task=<task>
algo=ilqg task.moment_arms=<A|B>``, float64) and solved by iLQG with the
box-QP on the non-negative tendon commands, with ``--derivatives`` (default
``native_fd``, the CPU path; ``--compare`` also solves with the other of
``native_fd`` / ``autodiff`` through ``mjx.step`` and reports both). Writes into
``--out``, per task and model: ``<task>_<model>_postures.png`` (Figs 8.1 / 8.6
/ 8.12 / 8.16), ``_excursions.png`` (8.2 / 8.7 / 8.13 / 8.17),
``_tensions.png`` (all seven, extensors and flexors: 8.3-8.4 / 8.8-8.10 /
8.14 / 8.18), ``_torques.png`` (8.5 / 8.11 / 8.15 / 8.19); per task
``<task>_closed_loop.png`` (terminal-error distributions of 100 noisy
rollouts, closed vs open loop); ``metrics.json`` and ``README.md`` (the
comparison of the two models).

``--starts N`` (or ``--start-ids``) first runs the multi-start study of
``--algos`` (iLQG by default; DDP and SDDP get their dynamics Hessians from
``native_fd2``) and merges it into ``multistart_<precision>.json``.

The study in three modules: :mod:`~pijax.experiments.finger.study` (the cases
and the multi-start study), :mod:`~pijax.experiments.finger.report` (the two
Markdown reports), :mod:`~pijax.experiments.finger.figures` (the plots); the
command line is its ``__main__``.
"""
