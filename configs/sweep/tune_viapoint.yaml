# @package _global_
# Per-task tuning of a gradient learner (thesis 6.4: "exploration noise and
# learning rates were tuned for every individual algorithm"), on learning
# speed (roll-outs to reach 10 % of the initial cost, then the mean log cost):
#
#   pijax-run -m +sweep=tune_viapoint algo=reinforce          # 1-DOF via-point
#   pijax-run -m +sweep=tune_viapoint algo=enac task=viapoint_ndof task.dof=10
#
# Each job writes metrics.json under multirun/tune/<task>/<algo>/<overrides>.
# The same grid (the algo.* entries below, the one source) runs vmapped in one
# call, with common random numbers: python -m pijax.experiments.reproduce tune.
# PI2 and PoWER have their own grids: tune_viapoint_pi2, tune_viapoint_power.
defaults:
  - override /task: viapoint_1dof

runs: 1
updates: 200
progress: false

hydra:
  sweep:
    dir: multirun/tune/${task.name}/${algo.name}
    subdir: ${hydra:job.override_dirname}
  sweeper:
    params:
      algo.noise: 0.003,0.01,0.03,0.1,0.3,1.0
      algo.lr: 1e-8,1e-7,1e-6,1e-5,1e-4,1e-3,1e-2,1e-1
