"""Reproductions of thesis section 6.4: Figs 6.1-6.3, the multi-DOF table, tuning.

Usage::

    python -m pijax.experiments.repro fig6_1      # reach_1dof, 15 and 2 roll-outs
    python -m pijax.experiments.repro fig6_2      # viapoint_1dof, all algorithms
    python -m pijax.experiments.repro fig6_3      # viapoint_ndof 2/10/50 DOF + table
    python -m pijax.experiments.repro all         # the three and results/summary.md
    python -m pijax.experiments.repro summary     # summary.md from the saved curves
    python -m pijax.experiments.repro tune --task viapoint_ndof --dof 10
    python -m pijax.experiments.repro.tune_all viapoint_ndof task.dof=10

Options: ``--runs 10 --updates 1000 --seed 0 --out results``.
``python -m pijax.experiments.reproduce ...`` is the same command (its older
name, kept: the committed ``results/`` and ``configs/`` comments name it).

Modules: ``study`` (the runs and figures of Figs 6.1-6.3), ``summary`` (the
claims measured, ``results/summary.md``), ``tuning`` (vmapped grid search on
the final cost) and ``tune_all`` (every method at every task, the
``configs/tuned/`` files); the pieces every study shares are
:mod:`pijax.experiments.kit`.
"""
