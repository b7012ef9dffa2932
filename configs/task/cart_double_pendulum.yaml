# Cart-double-pendulum balance (envs/assets/cart_double_pendulum.xml, RK4),
# |force| <= 30: hold both links upright from a 0.1 rad tilt.
defaults:
  - _cart_double_pendulum  # every key with its library default (generated: runner/schema.py)
  - _self_
  # the default algorithm of this task: FDDP from the start state held (iLQR's
  # single-shooting start falls and ends in a swing-around, README)
  - override /algo@_global_.algo: fddp

name: cart_double_pendulum
updates: 1              # unused by trajopt (the root config interpolates it)
