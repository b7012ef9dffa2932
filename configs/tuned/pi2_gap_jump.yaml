# @package algo
# pi2 on gap_jump: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# gap_jump (6.4.4): 10 roll-outs for the first update, then 5 best kept + 5 new
# noise: best final cost of 0.03/0.1/0.3/1, 3 runs: on the 10 ms task with
# its demonstration 389 / 142 / 1297 / 7639 (results/gap_jump/README.md); 0.3
# was the best on the earlier 2 ms task
rollouts: 5
reuse: 5
noise: 0.1
