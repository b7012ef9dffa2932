# @package algo
# pi2_literal on viapoint_1dof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# WRITTEN by `python -m pijax.experiments.repro.tune_all --configs` from
# results/tuning/viapoint_1dof*_pi2_literal.json (rule: results/tuning/README.md).
# noise: 0.1 (tuned, equal to the inherited default: not restated)
