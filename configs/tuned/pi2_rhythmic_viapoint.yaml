# @package algo
# pi2 on rhythmic_viapoint: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# rhythmic_viapoint: 0.1 goes unstable after ~400 updates (issue 16's runs)
noise: 0.05
