# N-DOF planar via-point, thesis 6.4.3, eqs 6.30-6.33 (thesis: dof = 2, 10, 50).
name: viapoint_ndof
updates: 1000
dof: 10
duration: 0.5
dt: 0.01
n_basis: 10
alpha_z: 25.0
beta_z: 6.25
alpha_x: 4.0
formulation: ijspeert2013
init_noise: 0.1
via: [0.5, 0.5]
via_time: 0.3
