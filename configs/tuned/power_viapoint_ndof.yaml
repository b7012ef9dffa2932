# @package algo
# power on viapoint_ndof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# WRITTEN by `python -m pijax.experiments.repro.tune_all --configs` from
# results/tuning/viapoint_ndof*_power.json (rule: results/tuning/README.md).
per_dof:  # by task.dof; other DOF counts take the 10-DOF values
  dof2: {noise: 0.3, lam: 100.0}
  dof10: {noise: 0.03, lam: 10.0}
  dof50: {noise: 0.01, lam: 10.0}
noise: ${oc.select:algo.per_dof.dof${task.dof}.noise,0.03}
lam: ${oc.select:algo.per_dof.dof${task.dof}.lam,10.0}
