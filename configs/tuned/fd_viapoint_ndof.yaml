# @package algo
# fd on viapoint_ndof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# python -m experiments.repro.tune_all <task> [task.dof=d]: grid of
# configs/sweep/tune_viapoint*.yaml, preset lab2010, 1 run x 200 updates,
# score: area under the log-cost curve (results/tuning/*.json).
# untuned DOF counts: the 10-DOF values
per_dof:  # by task.dof; other DOF counts take the values below
  dof10: {noise: 0.003, lr: 1.0e-7}
noise: ${oc.select:algo.per_dof.dof${task.dof}.noise,0.003}
lr: ${oc.select:algo.per_dof.dof${task.dof}.lr,1.0e-7}
