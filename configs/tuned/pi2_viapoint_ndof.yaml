# @package algo
# pi2 on viapoint_ndof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# kinematic tasks: python -m experiments.repro.tune_all <task> [task.dof=d]
# (configs/sweep/tune_viapoint_pi2.yaml, preset lab2010, 1 run x 200 updates,
# score: area under the log-cost curve; results/tuning/*.json).
per_dof:  # by task.dof; other DOF counts take the values below
  dof2: {noise: 1.0}
  dof10: {noise: 0.3}
  dof50: {noise: 0.1}
noise: ${oc.select:algo.per_dof.dof${task.dof}.noise,0.3}
