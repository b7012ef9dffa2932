# 6-DOF KUKA-LWR-like arm, end effector through [0.7, 0.3, 0.1] at 0.5 s, thesis
# 6.6.2 (eqs 6.38, 6.39). 12 blocks. Model: envs/assets/kuka6.xml.
name: arm6_waypoint
updates: 100            # thesis: 100 updates of 4 noisy rollouts
physics: native         # native | mjx
duration: 1.0           # s: 500 steps
dt: 0.002
n_basis: 10
alpha_x: 4.0
formulation: ijspeert2013
damping_ratio: 1.0
q_start: [-0.2, 0.6, 0.0, -0.6, 0.0, 0.8]
q_goal: [1.0, 1.5, 0.0, -0.9, 0.0, 1.2]
via: [0.7, 0.3, 0.1]
via_time: 0.5
init_gains: [60.0, 60.0, 60.0, 60.0, 25.0, 6.0]
k_min: [6.0, 6.0, 6.0, 6.0, 2.5, 0.6]      # a tenth of the initial gains
k_max: [300.0, 300.0, 300.0, 300.0, 125.0, 30.0]
w_int: 2000.0
