# 7-DOF arm pushing open a door with static friction, thesis 6.7.1 (CBi).
# 14 blocks; PI2: 5 new + 5 reused elite rollouts, noise decay 0.99 (see
# configs/algo/pi2.yaml `tuned.door`). Model: envs/assets/door7.xml.
name: door
updates: 100
physics: native         # native | mjx
duration: 2.0           # s (not stated in the thesis): 1000 steps at 500 Hz
dt: 0.002
n_basis: 10
alpha_x: 4.0
formulation: ijspeert2013
damping_ratio: 1.0
q_start: [0.0, 0.0, 0.0, 1.5708, 0.0, 0.0, 0.0]   # upper arm down, forearm forward
q_goal: [0.8, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0]       # hand pushed through the door plane
default_gains: [300.0, 300.0, 150.0, 150.0, 50.0, 50.0, 50.0]  # also the maximum gains
gain_fraction: 0.1      # gains start at a tenth of the defaults
k_min: 5.0              # thesis: minimum gain 5
psi_max: 0.3            # rad
w_door: 10000.0         # phi = 1e4 (psi_max - psi_N)
