# 1-DOF reaching, thesis 6.4.1, eq. 6.28. Constants the thesis leaves open are
# documented in envs/kinematic.py.
name: reach_1dof
updates: 1000           # thesis: 1000 updates of 15 rollouts
duration: 0.5           # s
dt: 0.01                # s (not stated in the thesis)
n_basis: 10
alpha_z: 25.0
beta_z: 6.25
alpha_x: 4.0            # not stated in the thesis
formulation: ijspeert2013
init_noise: 0.1         # std of the per-run perturbation of the min-jerk weights
goal: 1.0
