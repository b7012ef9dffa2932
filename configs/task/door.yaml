# 7-DOF arm pushing open a door with static friction, thesis 6.7.1 (CBi).
# 14 blocks; PI2: 5 new + 5 reused elite rollouts, noise decay 0.99 (see
# configs/algo/pi2.yaml `tuned.door`). Model: envs/assets/door7.xml.
defaults:
  - _door  # every key with its library default (generated: runner/schema.py)
  - _self_

name: door
updates: 100
