# @package algo
# reinforce on gap_jump: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# python -m pijax.experiments.gap_jump --tune (results/gap_jump/tuning.json): the
# grid of configs/sweep/tune_viapoint.yaml (noise 0.003-1 x lr 1e-8-1e-1),
# seed 1, 3 runs x 100 roll-outs (10 per update) per point, then the best 4
# for 10 runs; lowest mean final cost: 395 (lr >= 1e-5 ends above the initial cost)
noise: 0.03
lr: 1.0e-6
