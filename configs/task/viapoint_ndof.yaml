# N-DOF planar via-point, thesis 6.4.3, eqs 6.30-6.33 (thesis: dof = 2, 10, 50).
# preset and null keys: see configs/task/reach_1dof.yaml and envs/kinematic.py.
defaults:
  - _viapoint_ndof  # every key with its library default (generated: runner/schema.py)
  - _self_

name: viapoint_ndof
updates: 1000
