# PI^BB (Stulp & Sigaud 2012/2013): PI2 reduced to black-box search, one
# weight per roll-out from the total cost (eq. 6.27 temperature), constant
# exploration per roll-out, covariance adaptation from the same weights.
# Defaults follow dmpbbo's PI^BB updater (h 10, diagonal, lr 1, bound 0.01).
name: pibb
rollouts: 15
h: 10.0
covar_update: diag        # diag | full | none (fixed exploration)
covar_lr: 1.0
lower_relative: 0.01
lower_absolute: 1.0e-12   # eigenvalues >= this (variance; float32 guard, std 1e-6)
upper_absolute: null
noise: 0.1
