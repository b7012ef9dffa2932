# 1-DOF reaching, thesis 6.4.1, eq. 6.28.
# preset: lab2010 (the CLMC lab's constants: runPI2Learning.m, dcp.m) or
# pijax2026 (the earlier well-conditioned scaling); each constant and its
# source is documented in envs/kinematic.py (PRESETS). A key left null takes
# the preset's value; set it to override (e.g. task.alpha_x=4).
defaults:
  - _reach_1dof  # every key with its library default (generated: runner/schema.py)
  - _self_

name: reach_1dof
updates: 1000           # thesis: 1000 updates of 15 rollouts
