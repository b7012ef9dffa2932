# PI^BB (Stulp & Sigaud 2012/2013): PI2 reduced to black-box search, one
# weight per roll-out from the total cost (eq. 6.27 temperature), constant
# exploration per roll-out, covariance adaptation from the same weights.
# Defaults follow dmpbbo's PI^BB updater (h 10, diagonal, lr 1, bound 0.01).
defaults:
  - _pibb  # every key with its library default (generated: runner/schema.py)
  - _self_

name: pibb
