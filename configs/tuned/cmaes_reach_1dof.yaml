# @package algo
# cmaes on reach_1dof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# initial std: PI2's tuned noise (configs/algo/pi2.yaml), not re-tuned
noise: 0.01
