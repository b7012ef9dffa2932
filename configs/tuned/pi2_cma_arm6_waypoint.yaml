# @package algo
# pi2_cma on arm6_waypoint: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# initial std: PI2's tuned noise (configs/algo/pi2.yaml), not re-tuned
rollouts: 4
noise: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 10.0, 10.0, 10.0, 10.0, 4.0, 1.0]
