# PoWER (Kober & Peters), reward Q = exp(-R / lambda) (thesis 6.4.2), with an
# importance-sampling pool of the n_best lowest-cost rollouts seen so far.
# noise and lam default to the values tuned per task (configs/tuned/power_<task>.yaml).
name: power
rollouts: 15            # K new rollouts per update
n_best: 10              # importance-sampling pool size
noise_mode: active_basis
decay: 1.0
noise: 0.1
lam: 1.0e4
