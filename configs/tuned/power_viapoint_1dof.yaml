# @package algo
# power on viapoint_1dof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# WRITTEN by `python -m pijax.experiments.repro.tune_all --configs` from
# results/tuning/viapoint_1dof*_power.json (rule: results/tuning/README.md).
noise: 1.0
lam: 1.0e+07
