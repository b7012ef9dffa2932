# Path-integral control for general systems, thesis Table 4.1 / 4.6 / 4.7.
# The exploration noise is not free: lambda R^-1 = Sigma_eps (the path-integral
# condition), so `lam` sets it together with the task's R (pendulum: std 0.7 Nm,
# cart-pole: 3.9 N).
#
# The library's defaults (configs/algo/_pi_control.yaml, generated from
# pijax.pi_control) are the thesis's algorithm as written: white exploration,
# the exact path-integral temperature lambda of eq. 4.27, no annealing. On the
# swing-ups those weights collapse to one sample, so the runner deviates as
# follows (and only here): the temperature is chosen every iteration for an
# effective sample size of `ess * samples`, exploration is smooth (knots every
# `knot_spacing` steps) and annealed (lambda_i = lam * decay^(2 i)).
# Literal Table 4.1 / 4.6: algo.ess=0 algo.knot_spacing=0 algo.decay=1.
# Other keys (mode, plan_weights, h, covariance, cov_rate, risk_sensitive,
# gamma, state_dependent_G): see pijax.pi_control.PIControlConfig and
# pi_control_params.
defaults:
  - _pi_control  # every key with its library default (generated: runner/schema.py)
  - _self_

name: pi_control
samples: 512            # K sampled trajectories per iteration
iterations: 120         # final cost, seeds 0-2, 60 its (ess 0.04, old) / 100 / 120 (ess 0.025):
                        # pendulum 0.403/0.430/0.413, 0.396/0.385/0.390, 0.380/0.377/0.385
                        # (iLQG 0.335); cart-pole 0.450/0.517/0.430, 0.415/0.367/0.314,
                        # 0.405/0.363/0.311 (iLQG 0.109)
lam: 1.0                # lambda: the library has no default (per task: configs/tuned/pi_control_<task>.yaml)
ess: 0.025              # target effective sample size, fraction of samples (0: off);
                        # 0.04 (120 iterations): pendulum 0.389/0.411/0.397, seed 1 > 1.2x iLQG
knot_spacing: 10        # smooth exploration: knots every 10 steps (0: white, needs ess or h)
decay: 0.95             # annealing of lambda per iteration (1: off)
