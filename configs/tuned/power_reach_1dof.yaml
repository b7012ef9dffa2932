# @package algo
# power on reach_1dof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# WRITTEN by `python -m pijax.experiments.repro.tune_all --configs` from
# results/tuning/reach_1dof*_power.json (rule: results/tuning/README.md).
# noise: 0.1 (tuned, equal to the inherited default: not restated)
# lam: 10000.0 (tuned, equal to the inherited default: not restated)
