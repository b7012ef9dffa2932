# PI2 read literally (thesis Table 6.1, eq. 6.11): 15 new roll-outs per
# update, no reuse, constant exploration noise. The same learner as algo=pi2
# (pijax.pi2) with the lab's two "tricks" (6.4.1, after Fig. 6.1d) off.
defaults:
  - _pi2_literal  # every key with its library default (generated: runner/schema.py)
  - _self_

name: pi2_literal
