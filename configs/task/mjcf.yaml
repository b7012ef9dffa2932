# Your own MuJoCo model (pijax.mjcf, envs/mjcf_task.py) for the model-based
# solvers, MPPI and path-integral control, e.g.
#   pijax-run task=mjcf task.model=/abs/path/reacher.xml \
#     '+task.body_targets.fingertip=[0.1,-0.1,0.01]' task.integrator=euler algo=ilqr
# Cost (pijax.mjcf.cost): with e(x) the summed squared distances of the
# targeted sites / bodies / joints, l = 1/2 (target_weight e + r |u|^2 +
# velocity_weight |qvel|^2) per unit time, h = 1/2 terminal_weight (e +
# terminal_velocity_weight |qvel|^2) at the end. Null weights: the library's.
defaults:
  - _mjcf  # every key with its library default (generated: runner/schema.py)
  - _self_
  # the default algorithm of this task: iLQG, the thesis's method of chapter 8 (algo=... chooses another)
  - override /algo@_global_.algo: ilqg

name: mjcf
updates: 1              # unused by trajopt (the root config interpolates it)
