# Path-integral control for general systems, thesis Table 4.1 / 4.6 / 4.7.
# The exploration noise is not free: lambda R^-1 = Sigma_eps (the path-integral
# condition), so `lam` sets it together with the task's R (pendulum: std 0.7 Nm,
# cart-pole: 3.9 N). The temperature of the weights is chosen every iteration
# for an effective sample size of `ess * samples` (ess: 0 -> the exact
# path-integral temperature lambda of eq. 4.27, whose weights collapse to one
# sample on the swing-ups), exploration is smooth (knots every `knot_spacing`
# steps) and annealed (lambda_i = lam * decay^(2 i)).
name: pi_control
samples: 512            # K sampled trajectories per iteration
iterations: 120         # final cost, seeds 0-2, 60 its (ess 0.04, old) / 100 / 120 (ess 0.025):
                        # pendulum 0.403/0.430/0.413, 0.396/0.385/0.390, 0.380/0.377/0.385
                        # (iLQG 0.335); cart-pole 0.450/0.517/0.430, 0.415/0.367/0.314,
                        # 0.405/0.363/0.311 (iLQG 0.109)
mode: iterative         # iterative (4.6) | passive (Table 4.1, sample the passive dynamics)
plan_weights: path      # path (S(tau_0) for every step) | cost_to_go (Table 4.1 literally; biased)
lam: 1.0                # lambda (per task: configs/tuned/pi_control_<task>.yaml)
ess: 0.025              # target effective sample size, fraction of samples (0: off);
                        # 0.04 (120 iterations): pendulum 0.389/0.411/0.397, seed 1 > 1.2x iLQG
h: 0.0                  # > 0 (and ess = 0): eq. 6.27-style temperature (max S - min S) / h
knot_spacing: 10        # smooth exploration: knots every 10 steps (0: white, needs ess or h)
decay: 0.95             # annealing of lambda per iteration (1: off)
covariance: fixed       # fixed | adapted: the knots' covariance follows the weighted
                        # samples (rank-mu update, trace kept; needs ess or h > 0)
cov_rate: 0.0           # adapted: learning rate of the rank-mu update, in (0, 1)
risk_sensitive: false   # 4.7: use the task's noise matrix as disturbance C (needs ess = h = 0, knot_spacing = 0)
gamma: null             # risk parameter (null: risk neutral); checked against eq. 4.58
state_dependent_G: true
