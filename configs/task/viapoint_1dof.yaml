# 1-DOF via-point, thesis 6.4.2, eq. 6.29 (G = 0.25 at 300 ms).
name: viapoint_1dof
updates: 1000
duration: 0.5
dt: 0.01
n_basis: 10
alpha_z: 25.0
beta_z: 6.25
alpha_x: 4.0
formulation: ijspeert2013
init_noise: 0.1
goal: 1.0
via: 0.25
via_time: 0.3
