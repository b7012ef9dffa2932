# @package algo
# reinforce on viapoint_1dof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# WRITTEN by `python -m pijax.experiments.repro.tune_all --configs` from
# results/tuning/viapoint_1dof*_reinforce.json (rule: results/tuning/README.md).
noise: 0.01
# lr: 1.0e-07 (tuned, equal to the inherited default: not restated)
