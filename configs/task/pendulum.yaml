# MJX pendulum swing-up (envs/assets/pendulum.xml), |torque| <= 2 < m g l.
defaults:
  - _pendulum  # every key with its library default (generated: runner/schema.py)
  - _self_
  # the default algorithm of this task: iLQG, the thesis's method of chapter 8 (algo=... chooses another)
  - override /algo@_global_.algo: ilqg

name: pendulum
updates: 1              # unused by trajopt (the root config interpolates it)
