# 3-DOF Phantom-like arm through joint-space way-points, thesis 6.6.1 (eq. 6.38).
# Trajectories and gains learned together (6 blocks). Model: envs/assets/phantom3.xml.
name: arm3_waypoints
updates: 100            # thesis: 100 updates of 4 noisy rollouts + 1 noiseless test
physics: native         # native (mujoco.rollout, fastest on CPU) | mjx (GPU, gradients)
duration: 2.0           # s: 1000 steps at the 500 Hz servo rate
dt: 0.002
n_basis: 10             # DMP kernels = gain-schedule kernels per joint
alpha_x: 4.0
formulation: ijspeert2013
damping_ratio: 1.0      # K_D = xi sqrt(K_P), xi = 2 zeta sqrt(M_jj)
q_start: [0.0, 0.3, 2.0]
q_goal: [-0.6, 0.8, 1.4]
via_times: [0.4, 0.8, 1.2]     # SR at 0.4 s, SFE at 0.8 s, EB at 1.2 s
via_angles: [-0.2, 0.4, 1.5]
init_gain: 6.0          # N m / rad
k_min: 1.0              # gain bounds (thesis: "pre-specified", values not given)
k_max: 30.0
w_int: 2000.0           # w_gain = w_acc = 1/N
