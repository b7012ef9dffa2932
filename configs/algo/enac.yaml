# Episodic Natural Actor-Critic, regression of eq. 5.16 (needs rollouts >= B + 1).
# noise and lr: these defaults, or the values tuned per task in
# configs/tuned/enac_<task>.yaml (viapoint_ndof per DOF count), as the thesis tuned both per algorithm
# and task (6.4). Redo the tuning: python -m pijax.experiments.reproduce tune, or
# pijax-run -m +sweep=tune_viapoint algo=enac.
name: enac
rollouts: 15            # K new rollouts per update (thesis: 15)
noise_mode: active_basis  # noise on the most active basis function (6.4)
optimizer: sgd          # optax optimizer: sgd (thesis), momentum, adam, rmsprop
per_block: true         # fd / enac: one regression per DOF (block-diagonal Fisher)
score: projected        # per-step score: projected (eq. 5.9, M_t eps_t / sigma^2) or parameter
decay: 1.0              # noise annealing sigma * decay^n
noise: 0.1
lr: 1.0e-7
