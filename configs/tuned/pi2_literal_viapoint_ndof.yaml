# @package algo
# pi2_literal on viapoint_ndof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# WRITTEN by `python -m pijax.experiments.repro.tune_all --configs` from
# results/tuning/viapoint_ndof*_pi2_literal.json (rule: results/tuning/README.md).
per_dof:  # by task.dof; other DOF counts take the 10-DOF values
  dof2: {noise: 0.3}
  dof10: {noise: 0.03}
  dof50: {noise: 0.01}
noise: ${oc.select:algo.per_dof.dof${task.dof}.noise,0.03}
