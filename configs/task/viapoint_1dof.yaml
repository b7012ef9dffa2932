# 1-DOF via-point, thesis 6.4.2, eq. 6.29 (G = 0.25 at 300 ms).
# preset and null keys: see configs/task/reach_1dof.yaml and envs/kinematic.py.
defaults:
  - _viapoint_1dof  # every key with its library default (generated: runner/schema.py)
  - _self_

name: viapoint_1dof
updates: 1000
