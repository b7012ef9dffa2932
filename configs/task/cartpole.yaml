# MJX cart-pole swing-up (envs/assets/cartpole.xml), |force| <= 10.
defaults:
  - _cartpole  # every key with its library default (generated: runner/schema.py)
  - _self_
  # the default algorithm of this task: iLQG, the thesis's method of chapter 8 (algo=... chooses another)
  - override /algo@_global_.algo: ilqg

name: cartpole
updates: 1              # unused by trajopt (the root config interpolates it)
