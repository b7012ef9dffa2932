# PI2-CMA (Stulp & Sigaud, ICML 2012): PI2's mean update, exploration
# covariance per DOF re-estimated from the same weights. `noise` is the
# initial exploration std (default: configs/tuned/pi2_cma_<task>.yaml).
name: pi2_cma
rollouts: 15  # K roll-outs per update
h: 10.0                   # eq. 6.27
covar_update: full        # full ([B, B] per DOF) | diag | none
covar_weights: per_step   # per_step (time-averaged, N - i) | total (one per roll-out)
covar_lr: 1.0             # low-pass filter Sigma <- (1 - lr) Sigma + lr Sigma_new
lower_relative: 0.01      # eigenvalues >= 0.01 x the largest (dmpbbo's default)
lower_absolute: 1.0e-12   # eigenvalues >= this (variance; float32 guard, std 1e-6)
upper_absolute: null      # eigenvalues <= this (null: no bound)
noise: 0.1
