# @package algo
# pi2 on rhythmic_viapoint: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# rhythmic_viapoint: 0.1 goes unstable after ~400 updates (issue 16's runs);
# mean cost after 200 updates (runner, seed 0; initial ~3100): noise 0.03:
# 1080 (3 runs), 0.05: 1161 (5 runs), 0.1: 1821 (5 runs), 0.3: 6081 (3 runs)
noise: 0.05
# as tuned above: 15 new roll-outs, constant noise (issue 29: not re-measured
# with the lab schedule)
rollouts: 15
reuse: 0
anneal: none
