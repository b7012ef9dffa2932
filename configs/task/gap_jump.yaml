# Robot-dog gap jump, thesis 6.4.4 (eqs 6.34-6.37): a LittleDog-like 12-DOF
# quadruped (envs/gap_jump_model.py, built with MjSpec) jumps a gap; one DMP of
# 50 basis functions per DOF, seeded by a spline demonstration. PI2: 10
# roll-outs for the first update, then the best 5 re-evaluated + 5 new
# (configs/algo/pi2.yaml `tuned.gap_jump`); 19 updates = 100 roll-outs.
# The DMPs, PI2 and the running cost use dmp_dt (the thesis absorbs dt into the
# cost weights, so the step sets their weight against the terminal term); the
# PD servo and the physics run at dt. results/gap_jump/README.md: on this grid
# the noise grid 0.03/0.1/0.3/1 (3 runs) is best at algo.noise=0.1.
name: gap_jump
updates: 19
physics: native         # native | mjx
duration: 1.0           # s (not stated in the thesis)
dt: 0.002               # servo and physics step: 500 Hz
dmp_dt: 0.01            # DMP, PI2 and running-cost step (CLMC PI2 code: 10 ms); 100 steps
n_basis: 50             # thesis: 50 basis functions per DOF
alpha_x: 4.0
formulation: ijspeert2013   # g = y0 for a jump: the thesis form degenerates
gap: 0.14               # m, thesis Fig. 6.5
goal_beyond: 0.442      # goal line beyond the far edge (m): 15 cm past the demo's nose
start_x: -0.13          # body centre; front feet 2.7 cm behind the near edge
kp: 30.0                # PD gains of every joint (N m/rad, N m s/rad)
kd: 0.3
torque_limit: 5.0       # N m per joint
a1: 1.0e-6              # eq. 6.34, squared DMP forcing term
a2: 1.0e-8              # eq. 6.34, 0.5 a2 theta^T theta
w_roll: 100.0           # eq. 6.35
roll_max: 0.3
w_yaw: 100.0            # eq. 6.36
yaw_max: 0.1
w_goal: 50000.0         # eq. 6.37
init_noise: 0.0
