# crocoddyl's unicycle (ActionModelUnicycle), the anchor of benchmarks/trajopt_crocoddyl.py:
# x = [x, y, theta], u = [v, w], dt = 0.1, no control bounds, pure-JAX dynamics
# (so the solvers default to autodiff derivatives and no box: algo.derivatives=auto,
# algo.box=auto).
defaults:
  # the default algorithm of this task: crocoddyl's benchmark anchor; no noise model (algo=... chooses another)
  - override /algo@_global_.algo: ilqr

name: unicycle
updates: 1              # unused by trajopt (the root config interpolates it)
horizon: 100            # steps of dt = 0.1 s
state_weight: 10.0      # w_x: per-step cost 1/2 (w_x^2 |x|^2 + w_u^2 |u|^2)
control_weight: 1.0     # w_u
x0: [-1.0, -1.0, 1.0]   # start state; the goal is the origin
