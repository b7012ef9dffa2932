# Cart-double-pendulum balance (envs/assets/cart_double_pendulum.xml, RK4),
# |force| <= 30: hold both links upright from a 0.1 rad tilt.
defaults:
  # the default algorithm of this task: FDDP from the start state held (iLQR's
  # single-shooting start falls and ends in a swing-around, README)
  - override /algo@_global_.algo: fddp

name: cart_double_pendulum
updates: 1              # unused by trajopt (the root config interpolates it)
horizon: 100            # steps of dt = 0.02 s
dynamics: jax           # jax: the MJCF's pure-JAX twin (autodiff); mjx: mjx.step (mjx_autodiff)
tilt: 0.1               # rad, first link at the start
position_weight: 1.0
angle_weight: 10.0
velocity_weight: 0.1
control_weight: 0.01
terminal_weight: 100.0
