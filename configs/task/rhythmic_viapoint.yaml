# 2-DOF rhythmic DMP (thesis eqs 6.4-6.6) imitating a circle, learning to pass
# a via-point once per cycle with an acceleration cost. Not a thesis
# experiment; constants documented in envs/rhythmic.py.
defaults:
  - _rhythmic_viapoint  # every key with its library default (generated: runner/schema.py)
  - _self_

name: rhythmic_viapoint
updates: 200
