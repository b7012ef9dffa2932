# 3-DOF Phantom-like arm through joint-space way-points, thesis 6.6.1 (eq. 6.38).
# Trajectories and gains learned together (6 blocks). Model: envs/assets/phantom3.xml.
defaults:
  - _arm3_waypoints  # every key with its library default (generated: runner/schema.py)
  - _self_

name: arm3_waypoints
updates: 100            # thesis: 100 updates of 4 noisy rollouts + 1 noiseless test
