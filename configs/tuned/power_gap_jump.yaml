# @package algo
# power on gap_jump: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# python -m experiments.repro.tune_all <task> [task.dof=d]: grid of
# configs/sweep/tune_viapoint*.yaml, preset lab2010, 1 run x 200 updates,
# score: area under the log-cost curve (results/tuning/*.json).
# 2 runs x 100 roll-outs; lam 1e2 diverged
noise: 0.3
lam: 1000.0
