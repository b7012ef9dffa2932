# Your own MuJoCo model (pijax.mjcf.dmp_task) for PI2 and the other episodic
# learners: one DMP per actuator whose output is that actuator's control,
# normalised to its ctrlrange (-1 .. 1 spans it; algo.noise is in these
# units). Model, targets and cost as configs/task/mjcf.yaml, e.g.
#   pijax-run task=mjcf_dmp task.model=/abs/path/reacher.xml \
#     '+task.body_targets.fingertip=[0.1,-0.1,0.01]' task.integrator=euler algo=pi2
name: mjcf_dmp
updates: 100
model: null             # null: envs/assets/arm2.xml and its demo target
integrator: null
horizon: 100            # DMP steps = control steps of opt.timestep
qpos0: null
qvel0: null
site_targets: null
body_targets: null
joint_targets: null
control_weight: null
velocity_weight: null
target_weight: null
terminal_weight: null
terminal_velocity_weight: null
n_basis: 10             # kernels per actuator
init_noise: 0.0         # std of the per-run perturbation of the zero initial weights
theta_weight: 0.0       # R of Table 6.1 on the DMP weights (the control cost is in r)
