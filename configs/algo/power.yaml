# PoWER (Kober & Peters), reward Q = exp(-R / lambda) (thesis 6.4.2), with an
# importance-sampling pool of the n_best lowest-cost rollouts seen so far.
# noise and lam default to the values tuned per task (configs/tuned/power_<task>.yaml).
defaults:
  - _power  # every key with its library default (generated: runner/schema.py)
  - _self_

name: power
