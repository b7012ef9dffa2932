# @package algo
# reinforce on viapoint_1dof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# python -m experiments.repro.tune_all <task> [task.dof=d]: grid of
# configs/sweep/tune_viapoint*.yaml, preset lab2010, 1 run x 200 updates,
# score: area under the log-cost curve (results/tuning/*.json).
noise: 0.03
lr: 1.0e-7
