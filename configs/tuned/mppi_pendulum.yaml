# @package algo
# mppi on pendulum: tuned values, applied through the root config's defaults
# list (optional tuned: ${algo}_${task}); command-line overrides win.
# exploration std (control units), about half the box
# noise: 1.0 (tuned, equal to the inherited default: not restated)
