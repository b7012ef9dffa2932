# MJX cart-pole swing-up (envs/assets/cartpole.xml), |force| <= 10.
name: cartpole
updates: 1              # unused by trajopt (the root config interpolates it)
horizon: 200            # steps of dt = 0.02 s
control_weight: 0.01
state_weight: 0.0
terminal_weight: 100.0
noise_scale: 0.1        # control-multiplicative noise (ilqg, sddp)
additive_noise: 0.0
