# GPOMDP / policy-gradient theorem, time-dependent optimal baseline, eqs 5.10-5.13.
# noise and lr: these defaults, or the values tuned per task in
# configs/tuned/gpomdp_<task>.yaml (viapoint_ndof per DOF count), as the thesis tuned both per algorithm
# and task (6.4). Redo the tuning: python -m pijax.experiments.reproduce tune, or
# pijax-run -m +sweep=tune_viapoint algo=gpomdp.
name: gpomdp
rollouts: 15            # K new rollouts per update (thesis: 15)
noise_mode: active_basis  # noise on the most active basis function (6.4)
optimizer: sgd          # optax optimizer: sgd (thesis), momentum, adam, rmsprop
per_block: true         # fd / enac: one regression per DOF (block-diagonal Fisher)
score: projected        # per-step score: projected (eq. 5.9, M_t eps_t / sigma^2) or parameter
cost_to_go: average     # eq. 5.10: average (R_i = 1/(N-i) sum r, thesis) or sum
decay: 1.0              # noise annealing sigma * decay^n
noise: 0.1
lr: 1.0e-7
