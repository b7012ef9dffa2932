# @package algo
# pi2 on gap_jump: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# gap_jump (6.4.4): 10 roll-outs for the first update, then 5 best kept + 5 new
# noise: python -m pijax.experiments.gap_jump --tune (results/gap_jump/tuning.json):
# the grid of configs/sweep/tune_viapoint_pi2.yaml, seed 1, 3 runs per point
# (best 0.3: 98, 0.1: 250), then the best 4 for 10 runs: 0.1: 178, 0.3: 265,
# 0.03: 400, 0.01: 432. Three runs alone pick 0.1 on seed 0 and 0.3 on seed 1.
rollouts: 5
# reuse: 5 (tuned, equal to the inherited default: not restated)
# noise: 0.1 (tuned, equal to the inherited default: not restated)
# constant noise as tuned above (issue 29: not re-measured with annealing;
# issue 30: not retuned under its constants, results/gap_jump/README.md)
anneal: none
