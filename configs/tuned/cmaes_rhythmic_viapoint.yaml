# @package algo
# cmaes on rhythmic_viapoint: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# initial std: PI2's tuned noise (configs/algo/pi2.yaml), not re-tuned
# as for PI2 (see experiments/compare_beyond.py)
noise: 0.05
