# MJX pendulum swing-up (envs/assets/pendulum.xml), |torque| <= 2 < m g l.
defaults:
  # the default algorithm of this task: iLQG, the thesis's method of chapter 8 (algo=... chooses another)
  - override /algo@_global_.algo: ilqg

name: pendulum
updates: 1              # unused by trajopt (the root config interpolates it)
horizon: 200            # steps of dt = 0.02 s
dynamics: mjx           # mjx (one mjx.step) | jax (identical pure-JAX step)
control_weight: 0.1
velocity_weight: 0.01
terminal_weight: 100.0
noise_scale: 0.1        # control-multiplicative noise (ilqg, sddp)
additive_noise: 0.0
