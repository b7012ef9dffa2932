# @package _global_
# Redo the per-task tuning of thesis 6.4 ("exploration noise and learning
# rates were tuned for every individual algorithm") for a gradient learner:
#
#   pijax-run -m +sweep=tune_viapoint algo=reinforce          # 1-DOF via-point
#   pijax-run -m +sweep=tune_viapoint algo=enac task=viapoint_ndof task.dof=10
#
# Each job writes metrics.json (final_cost_mean, diverged_runs, nan_rollouts)
# under multirun/tune/<task>/<algo>/<overrides>; pick the lowest final cost
# among jobs with no NaN rollouts, for every seed. PI2 and PoWER have their own
# grids: +sweep=tune_viapoint_pi2, +sweep=tune_viapoint_power. The same grid
# runs vmapped in one call with `python -m experiments.reproduce tune`.
defaults:
  - override /task: viapoint_1dof

runs: 3
progress: false

hydra:
  sweep:
    dir: multirun/tune/${task.name}/${algo.name}
    subdir: ${hydra:job.override_dirname}
  sweeper:
    params:
      algo.noise: 0.01,0.03,0.1,0.3,1.0,3.0
      # REINFORCE / GPOMDP / FD use 1e-8..1e-5, eNAC 1e-6..1e-1
      algo.lr: 1e-8,1e-7,1e-6,1e-5,1e-4,1e-3,1e-2,1e-1
      seed: 0,1
