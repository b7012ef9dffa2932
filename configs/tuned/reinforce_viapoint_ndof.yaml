# @package algo
# reinforce on viapoint_ndof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# WRITTEN by `python -m pijax.experiments.repro.tune_all --configs` from
# results/tuning/viapoint_ndof*_reinforce.json (rule: results/tuning/README.md).
per_dof:  # by task.dof; other DOF counts take the 10-DOF values
  dof2: {noise: 0.0009, lr: 1.0e-07}
  dof10: {noise: 8.1e-05, lr: 1.0e-07}
  dof50: {noise: 0.003, lr: 1.0e-08}
noise: ${oc.select:algo.per_dof.dof${task.dof}.noise,8.1e-05}
lr: ${oc.select:algo.per_dof.dof${task.dof}.lr,1.0e-07}
