# @package algo
# enac on viapoint_ndof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# python -m experiments.repro.tune_all <task> [task.dof=d]: grid of
# configs/sweep/tune_viapoint*.yaml, preset lab2010, 1 run x 200 updates,
# score: area under the log-cost curve (results/tuning/*.json).
# untuned DOF counts (50): the 10-DOF values
per_dof:  # by task.dof; other DOF counts take the values below
  dof2: {noise: 0.03, lr: 0.01}
  dof10: {noise: 0.003, lr: 0.1}
noise: ${oc.select:algo.per_dof.dof${task.dof}.noise,0.003}
lr: ${oc.select:algo.per_dof.dof${task.dof}.lr,0.1}
