# MPPI, information-theoretic MPC (Williams et al. 2017), closed loop on a
# trajopt task: re-plan over `horizon` steps at every control step, apply the
# first control, shift (warm start). The path cost is the task's own cost of the
# sampled controls.
#
# The library's defaults (configs/algo/_mppi.yaml, generated from pijax.mppi:
# samples 256, 1 iteration per step, no smoothing, white noise, fixed
# temperature lam) are Williams et al.'s; the runner deviates as follows.
defaults:
  - _mppi  # every key with its library default (generated: runner/schema.py)
  - _self_

name: mppi
noise: 1.0              # exploration std: the library has no default (per task: configs/tuned/mppi_<task>.yaml)
knot_spacing: 10        # smooth exploration: noise between knots every 10 steps (0: white)
ess: 0.1                # temperature chosen per step for an effective sample size of ess * samples (0: lam)
