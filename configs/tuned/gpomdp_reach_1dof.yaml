# @package algo
# gpomdp on reach_1dof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# WRITTEN by `python -m pijax.experiments.repro.tune_all --configs` from
# results/tuning/reach_1dof*_gpomdp.json (rule: results/tuning/README.md).
noise: 0.3
lr: 0.0001
