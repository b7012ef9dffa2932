# Robot-dog gap jump, thesis 6.4.4 (eqs 6.34-6.37): a LittleDog-like 12-DOF
# quadruped (envs/gap_jump_model.py, built with MjSpec) jumps a gap; one DMP of
# 50 basis functions per DOF, seeded by a spline demonstration. PI2: 10
# roll-outs for the first update, then the best 5 re-evaluated + 5 new
# (configs/tuned/pi2_gap_jump.yaml); 19 updates = 100 roll-outs.
# The runner's defaults keep issue 14's unstated constants (tau = 1 s,
# alpha_x = 4, goal 0.442 m beyond the far edge, a1 as printed): with them
# every default learns (PI2: 1170 -> 169 over 10 runs). Issue 30's rules
# (envs/gap_jump.py module doc; the library's GapJumpSettings defaults:
# lab2010 time constants, a1 unit factor 1e-4 by the 20 % rule, the goal line
# from the model's geometry) are one override away,
#   task.alpha_x=null task.time_constant=null task.goal_beyond=null task.a1_unit=1e-4
# and are what results/gap_jump/ measures: under them no learner lowers the
# cost (PI2 3.08 -> 307; results/gap_jump/README.md), so they are not the
# default. Running terms are weighted by dmp_dt / 0.01 s (1 at 10 ms).
# The DMPs, PI2 and the running cost use dmp_dt; the PD servo and the
# physics run at dt.
name: gap_jump
updates: 19
physics: native         # native | mjx
duration: 1.0           # s (not stated in the thesis)
dt: 0.002               # servo and physics step: 500 Hz
dmp_dt: 0.01            # DMP, PI2 and running-cost step (CLMC PI2 code: 10 ms); 100 steps
n_basis: 50             # thesis: 50 basis functions per DOF
alpha_x: 4.0            # issue 14 (issue 30's rule 2, null: alpha_z / 3)
time_constant: 1.0      # s, issue 14 (rule 2, null: duration / 0.5)
formulation: ijspeert2013   # g = y0 for a jump: the thesis form degenerates
gap: 0.14               # m, thesis Fig. 6.5
goal_beyond: 0.442      # m beyond the far edge, issue 14: 15 cm past the demo's nose (rule 4, null: the resting body's length, 0.30 m)
start_x: -0.13          # body centre; front feet 2.7 cm behind the near edge
kp: 30.0                # PD gains of every joint (N m/rad, N m s/rad)
kd: 0.3
torque_limit: 5.0       # N m per joint
a1: 1.0e-6              # eq. 6.34, squared DMP forcing term (printed)
a1_unit: 1.0            # issue 14: a1 as printed (rule 3: 1e-4, envs.gap_jump.a1_unit_by_rule)
a2: 1.0e-8              # eq. 6.34, 0.5 a2 theta^T theta
w_roll: 100.0           # eq. 6.35
roll_max: 0.3
w_yaw: 100.0            # eq. 6.36
yaw_max: 0.1
w_goal: 50000.0         # eq. 6.37
init_noise: 0.0
