# MPPI, information-theoretic MPC (Williams et al. 2017), closed loop on a
# trajopt task: re-plan over `horizon` steps at every control step, apply the
# first control, shift (warm start). The path cost is the task's own cost of the
# sampled controls; the temperature is chosen per step for an effective sample
# size of `ess * samples` (ess: 0 -> the fixed temperature `lam`).
name: mppi
samples: 256            # K sampled control sequences per update
horizon: 50             # planning horizon (control steps)
iterations: 1           # updates per control step
steps: null             # closed-loop steps (null: the task's horizon)
smoothing: 0            # Savitzky-Golay window on the update (odd >= 5; 0: off)
knot_spacing: 10        # smooth exploration: noise between knots every 10 steps (0: white)
noise: 1.0              # exploration std (per task: configs/tuned/mppi_<task>.yaml)
lam: 1.0                # fixed temperature (used when ess = 0 and h = 0)
ess: 0.1                # target effective sample size, fraction of samples
h: 0.0                  # > 0 (and ess = 0): PI2's temperature (max S - min S) / h
