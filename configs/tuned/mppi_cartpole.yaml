# @package algo
# mppi on cartpole: tuned values, applied through the root config's defaults
# list (optional tuned: ${algo}_${task}); command-line overrides win.
# exploration std (control units), about half the box
noise: 5.0
