# @package algo
# pi_control on cartpole: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# lambda (with the task's R it sets the exploration, lambda R^-1 = Sigma)
lam: 0.003
# Exploration covariance adapted to the weighted samples (rank-mu, PI2-CMA-like):
# isotropic exploration crawls along the swing-up's narrow valley (3.8x iLQG's
# 0.1091). Chosen by rules fixed before the numbers (benchmark docstring), 512 x
# 100 so that the wall time stays within 5x iLQG's. Final cost per seed:
#   this setting, seeds 0-5 (screening): 0.1570 0.1738 0.1560 0.1606 0.1555 0.1571
#   fresh seeds 6-8:                     0.1576 0.1488 0.1112   (1.5x iLQG: 0.1637)
#   ess 0.025 instead, seeds 0-5: 0.1435 0.1560 0.1534 0.2033 0.1239 0.1876
# The pendulum keeps the isotropic default: adapted there (cov_rate 0.5, decay
# 0.96, 100 its) it ends at 0.402/0.471/0.501 (seeds 0-2) against 0.396/0.385/0.390.
covariance: adapted
cov_rate: 0.5
decay: 0.96
ess: 0.04               # effective sample size 20 of 512
iterations: 100
