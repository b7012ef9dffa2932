# @package algo
# fd on reach_1dof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# WRITTEN by `python -m pijax.experiments.repro.tune_all --configs` from
# results/tuning/reach_1dof*_fd.json (rule: results/tuning/README.md).
noise: 0.00027
lr: 1.0e-05
