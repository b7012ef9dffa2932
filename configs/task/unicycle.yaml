# crocoddyl's unicycle (ActionModelUnicycle), the anchor of benchmarks/trajopt_crocoddyl.py:
# x = [x, y, theta], u = [v, w], dt = 0.1, no control bounds, pure-JAX dynamics
# (so the solvers default to autodiff derivatives and no box: algo.derivatives=auto,
# algo.box=auto).
defaults:
  - _unicycle  # every key with its library default (generated: runner/schema.py)
  - _self_
  # the default algorithm of this task: crocoddyl's benchmark anchor; no noise model (algo=... chooses another)
  - override /algo@_global_.algo: ilqr

name: unicycle
updates: 1              # unused by trajopt (the root config interpolates it)
