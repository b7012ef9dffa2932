# 6-DOF KUKA-LWR-like arm, end effector through [0.7, 0.3, 0.1] at 0.5 s, thesis
# 6.6.2 (eqs 6.38, 6.39). 12 blocks. Model: envs/assets/kuka6.xml.
defaults:
  - _arm6_waypoint  # every key with its library default (generated: runner/schema.py)
  - _self_

name: arm6_waypoint
updates: 100            # thesis: 100 updates of 4 noisy rollouts
