# @package algo
# pi_control on cartpole: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# lambda (with the task's R it sets the exploration, lambda R^-1 = Sigma)
lam: 0.003
# Exploration covariance adapted to the weighted samples (rank-mu, PI2-CMA-like):
# isotropic exploration crawls along the swing-up's narrow valley (3.8x iLQG's
# cost). Chosen by a rule fixed before the numbers (benchmarks/pi_control_vs_ilqg.py
# docstring): the only setting with every seed 0-2 within 1.5x iLQG in 512 x 100.
# Final cost, seeds 0/1/2: 0.1435/0.1560/0.1534 (iLQG 0.1091); with 120
# iterations and decay 0.95 (the isotropic schedule) 0.1331/0.1907/0.1448.
# The pendulum keeps the isotropic default: adapted there (same settings) it
# ends at 0.402/0.471/0.501 against 0.38 isotropic.
covariance: adapted
cov_rate: 0.5
decay: 0.96
ess: 0.04               # effective sample size 20 of 512
iterations: 100         # 512 x 100 keeps the wall time within 5x iLQG's
