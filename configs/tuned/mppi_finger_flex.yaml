# @package algo
# mppi on finger_flex: applied through the root config's defaults list (optional
# tuned: ${algo}_${task}); command-line overrides win.
# exploration std (control units), about half the box, the rule of
# mppi_pendulum.yaml and mppi_cartpole.yaml: the finger's commands lie in [0, 1]
# (finger_flex, closed-loop cost against the zero commands' 1235, measured:
# noise 1.0, mppi.yaml's, 15102; this 0.5, 9042: MPPI's defaults still do
# worse than doing nothing on the finger, tests/test_defaults.py)
noise: 0.5
