# PI2-CMA (Stulp & Sigaud, ICML 2012): PI2's mean update, exploration
# covariance per DOF re-estimated from the same weights. `noise` is the
# initial exploration std (default: configs/tuned/pi2_cma_<task>.yaml).
defaults:
  - _pi2_cma  # every key with its library default (generated: runner/schema.py)
  - _self_

name: pi2_cma
