# @package algo
# pi2 on door: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# arm tasks (envs/arms.py): noise per block, [DMP blocks x J, gain blocks x J];
# thesis 6.6: 4 noisy rollouts per update; 6.7.1: 5 new + 5 reused, gamma 0.99
rollouts: 5
# reuse: 5 (tuned, equal to the inherited default: not restated)
noise: [0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 60.0, 60.0, 30.0, 30.0, 10.0, 10.0, 10.0]
decay: 0.99
# 6.7.1: sigma decay^n (issue 29: kept, not the lab's linear schedule)
anneal: geometric
