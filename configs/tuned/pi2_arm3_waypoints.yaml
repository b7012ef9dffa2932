# @package algo
# pi2 on arm3_waypoints: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# arm tasks (envs/arms.py): noise per block, [DMP blocks x J, gain blocks x J];
# thesis 6.6: 4 noisy rollouts per update; 6.7.1: 5 new + 5 reused, gamma 0.99
rollouts: 4
noise: [0.1, 0.1, 0.1, 1.0, 1.0, 1.0]
# not re-measured with the lab schedule (issue 29): constant noise, no reuse
reuse: 0
anneal: none
