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
defaults:
  - _gap_jump  # every key with its library default (generated: runner/schema.py)
  - _self_

name: gap_jump
updates: 19
alpha_x: 4.0            # issue 14 (issue 30's rule 2, null: alpha_z / 3)
time_constant: 1.0      # s, issue 14 (rule 2, null: duration / 0.5)
goal_beyond: 0.442      # m beyond the far edge, issue 14: 15 cm past the demo's nose (rule 4, null: the resting body's length, 0.30 m)
a1_unit: 1.0            # issue 14: a1 as printed (rule 3: 1e-4, envs.gap_jump.a1_unit_by_rule)
