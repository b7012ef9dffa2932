# @package algo
# pi2_cma on arm3_waypoints: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# initial std: PI2's tuned noise (configs/algo/pi2.yaml), not re-tuned
rollouts: 4
noise: [0.1, 0.1, 0.1, 1.0, 1.0, 1.0]
