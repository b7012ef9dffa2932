# @package algo
# pi_control on cartpole: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# lambda (with the task's R it sets the exploration, lambda R^-1 = Sigma)
lam: 0.003
