# CMA-ES (Hansen) from evosax, on the flattened theta [D x B] with one full
# covariance; evosax's default CMA-ES parameters for the dimension and
# population. `noise`: initial step size (a per-block list becomes a
# coordinate scale, see pijax/cmaes.py).
defaults:
  - _cmaes  # every key with its library default (generated: runner/schema.py)
  - _self_

name: cmaes
