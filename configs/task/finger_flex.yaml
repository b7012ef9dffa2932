# Tendon-driven index finger, flexing (thesis 8.4.1): (0, 0, pi/10) -> (0, pi/2, pi/12) in 400 ms.
# Model: envs/finger.py (MJX, 3 hinges + 7 fixed tendons with eq. 8.10 tension dynamics).
# Derivatives are the algo's: algo.derivatives=auto gives native_fd (mjd_transitionFD,
# the CPU path) for ilqr/ilqg; algo.derivatives=autodiff differentiates through mjx.step.
# The runner's x64 flag (x64=true) is recommended: the bones' inertias are ~1e-6 kg m^2.
defaults:
  - _finger_flex  # every key with its library default (generated: runner/schema.py)
  - _self_
  # the default algorithm of this task: iLQG, as the thesis's finger study, 8.4 (algo=... chooses another)
  - override /algo@_global_.algo: ilqg

name: finger_flex
updates: 1                      # unused by trajopt (the root config interpolates it)
