# Robot-dog gap jump, thesis 6.4.4 (eqs 6.34-6.37): a LittleDog-like 12-DOF
# quadruped (envs/gap_jump_model.py, built with MjSpec) jumps a gap; one DMP of
# 50 basis functions per DOF, seeded by a spline demonstration. PI2: 10
# roll-outs for the first update, then the best 5 re-evaluated + 5 new
# (configs/tuned/pi2_gap_jump.yaml); 19 updates = 100 roll-outs.
# The unstated constants follow issue 30's rules (envs/gap_jump.py module doc,
# results/gap_jump/README.md "The rules"): lab2010 DMP time constants
# (time_constant = duration / 0.5, alpha_x = alpha_z / 3), running terms times
# dmp_dt / 0.01 s, a1 times the unit factor a1_unit of the 20 % rule, the goal
# line from the model's geometry. The DMPs, PI2 and the running cost use
# dmp_dt; the PD servo and the physics run at dt.
name: gap_jump
updates: 19
physics: native         # native | mjx
duration: 1.0           # s (not stated in the thesis)
dt: 0.002               # servo and physics step: 500 Hz
dmp_dt: 0.01            # DMP, PI2 and running-cost step (CLMC PI2 code: 10 ms); 100 steps
n_basis: 50             # thesis: 50 basis functions per DOF
alpha_x: null           # rule 2: alpha_z / 3 (lab2010, dcp.m)
time_constant: null     # rule 2: duration / 0.5 s (lab2010, dcp.m)
formulation: ijspeert2013   # g = y0 for a jump: the thesis form degenerates
gap: 0.14               # m, thesis Fig. 6.5
goal_beyond: null       # rule 4: m beyond the far edge; null: the resting body's length (0.30 m)
start_x: -0.13          # body centre; front feet 2.7 cm behind the near edge
kp: 30.0                # PD gains of every joint (N m/rad, N m s/rad)
kd: 0.3
torque_limit: 5.0       # N m per joint
a1: 1.0e-6              # eq. 6.34, squared DMP forcing term (printed)
a1_unit: 1.0e-4         # rule 3: unit factor of a1 (envs.gap_jump.a1_unit_by_rule)
a2: 1.0e-8              # eq. 6.34, 0.5 a2 theta^T theta
w_roll: 100.0           # eq. 6.35
roll_max: 0.3
w_yaw: 100.0            # eq. 6.36
yaw_max: 0.1
w_goal: 50000.0         # eq. 6.37
init_noise: 0.0
