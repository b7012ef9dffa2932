# Tendon-driven index finger, tapping (thesis 8.4.2): (5pi/6, pi/2, pi/10) -> (7pi/6, pi/4, pi/12) in 300 ms.
# The first angle is the proximal link's absolute orientation: MCP joint angle + pi.
# Model: envs/finger.py (MJX, 3 hinges + 7 fixed tendons with eq. 8.10 tension dynamics).
# Derivatives are the algo's: algo.derivatives=auto gives native_fd (mjd_transitionFD,
# the CPU path) for ilqr/ilqg; algo.derivatives=autodiff differentiates through mjx.step.
# The runner's x64 flag (x64=true) is recommended: the bones' inertias are ~1e-6 kg m^2.
defaults:
  # the default algorithm of this task: iLQG, as the thesis's finger study, 8.4 (algo=... chooses another)
  - override /algo@_global_.algo: ilqg

name: finger_tap
updates: 1                      # unused by trajopt (the root config interpolates it)
moment_arms: A                  # A (An et al. 1983) | B (Valero-Cuevas 1998) | 3x7 list [mm]
max_forces: null                # null: the model's; or 7 maximal tendon forces [N]
gravity: false                  # the thesis's planar model has none (true: -z)
joint_limits: true              # physiological ranges (MJX constraint solver; ~5x slower)
damping: 0.005                  # joint damping [N m s / rad]
tau: 0.04                       # tension time constant of eq. 8.10 [s]
timestep: 0.005                 # dt [s]
duration: null                  # null: the thesis's movement time
control_weight: 1.0             # r: 1/2 r |u|^2, u = tension / max force in [0, 1]
terminal_weight: 1000.0         # w_T: 1/2 w_T |q_T - q*|^2
terminal_velocity_weight: 1.0   # w_v: 1/2 w_v |qd_T|^2 (0: the thesis's posture only)
limit_weight: 1000.0             # w_L: 1/2 w_L |e(q)|^2, e = angles beyond the joint ranges (with joint_limits)
noise_scale: 0.1                # motor noise u + (s u + a) xi in the commands (ilqg)
additive_noise: 0.0
