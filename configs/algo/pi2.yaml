# PI2, thesis Table 6.1, as the CLMC lab runs it (runPI2Learning.m): the
# library's defaults (configs/algo/_pi2.yaml, generated from pijax.pi2:
# 10 new + 5 reused roll-outs per update, the exploration std annealed
# linearly, max(0.1, (U - n - 1) / U), over the run's `updates`). The literal
# constant-noise PI2 of eq. 6.11: algo=pi2_literal. `noise` is the initial
# exploration std: the library's untuned default 0.1, tuned per task in
# configs/tuned/pi2_<task>.yaml (as the thesis tuned noise per task).
defaults:
  - _pi2  # every key with its library default (generated: runner/schema.py)
  - _self_

name: pi2
