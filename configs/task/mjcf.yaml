# Your own MuJoCo model (pijax.mjcf, envs/mjcf_task.py) for the model-based
# solvers, MPPI and path-integral control, e.g.
#   pijax-run task=mjcf task.model=/abs/path/reacher.xml \
#     '+task.body_targets.fingertip=[0.1,-0.1,0.01]' task.integrator=euler algo=ilqr
# Cost (pijax.mjcf.cost): with e(x) the summed squared distances of the
# targeted sites / bodies / joints, l = 1/2 (target_weight e + r |u|^2 +
# velocity_weight |qvel|^2) per unit time, h = 1/2 terminal_weight (e +
# terminal_velocity_weight |qvel|^2) at the end. Null weights: the library's.
defaults:
  # the default algorithm of this task: iLQG, the thesis's method of chapter 8 (algo=... chooses another)
  - override /algo@_global_.algo: ilqg

name: mjcf
updates: 1              # unused by trajopt (the root config interpolates it)
model: null             # null: envs/assets/arm2.xml (2-link arm; demo target tip -> (0.3, 0, -0.1)); a bare name: envs/assets/<name>; else an absolute path to an .xml
integrator: null        # null: the model's; euler | rk4 | implicitfast (native_fd refuses rk4)
horizon: 100            # control steps of the model's opt.timestep
qpos0: null             # start positions [nq] (null: the model's qpos0)
qvel0: null             # start velocities [nv] (null: zero)
site_targets: null      # {site: [x, y, z]}, e.g. '+task.site_targets.tip=[0.3,0,0.2]'
body_targets: null      # {body: [x, y, z]} (a body frame's origin)
joint_targets: null     # {joint: q} (hinge angle in rad, slide position)
control_weight: null    # r > 0: a number or one per actuator
velocity_weight: null   # on |qvel|^2 along the way
target_weight: null     # on e(x) along the way (0: only at the end)
terminal_weight: null
terminal_velocity_weight: null
