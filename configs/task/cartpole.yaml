# MJX cart-pole swing-up (envs/assets/cartpole.xml), |force| <= 10.
defaults:
  # the default algorithm of this task: iLQG, the thesis's method of chapter 8 (algo=... chooses another)
  - override /algo@_global_.algo: ilqg

name: cartpole
updates: 1              # unused by trajopt (the root config interpolates it)
horizon: 200            # steps of dt = 0.02 s
control_weight: 0.01
state_weight: 0.0
terminal_weight: 100.0
noise_scale: 0.1        # control-multiplicative noise (ilqg, sddp)
additive_noise: 0.0
