# @package algo
# power on gap_jump: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# python -m pijax.experiments.gap_jump --tune (results/gap_jump/tuning.json): the
# grid of configs/sweep/tune_viapoint_power.yaml (noise 0.01-1 x lam 1e2-1e7),
# seed 1, 3 runs x 100 roll-outs (10 per update) per point, then the best 4
# for 10 runs; lowest mean final cost: 157 (lam at the grid's lower edge)
# noise: 0.1 (tuned, equal to the inherited default: not restated)
lam: 100.0
