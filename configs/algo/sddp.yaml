# Stochastic DDP: eq. 2.89 with all noise terms.
name: sddp
x64: true                   # float64 (as crocoddyl); false: float32 unless the root
                            #   x64=true. float32 stalls 1.2e-5 (pendulum) and 3.2e-5
                            #   (cartpole ilqr) above the optimum, where float32 cannot
                            #   measure the decreases left (README, DDP family)
max_iterations: 200
derivatives: mjx_autodiff   # autodiff | mjx_autodiff | native_fd (first order only) | native_fd2 (MuJoCo FD, second order; the finger's choice)
box: boxqp                  # none | boxqp (Tassa 2014) | clamp_step (thesis Table 8.1)
eig_fix: false              # thesis 8.2 eigenvalue fix of H (then + eig_lambda)
eig_lambda: 1.0e-6
mu_init: 0.0                # control regulariser H = Q_uu + mu I (crocoddyl)
mu_min: 1.0e-6
mu_max: 1.0e10
mu_factor: 1.6              # delta_0 of the Tassa 2012 mu schedule
alphas: null                # null: 2^-k, k = 0..9 (crocoddyl's), largest first
accept_ratio: 0.1           # accept a real decrease >= this fraction of the expected
tol_fun: null               # converged: expected reduction <= tol_fun |J| at mu <= mu_min
tol_grad: null              #   and max |Q_u| <= tol_grad (null: 1e-9, 1e-5 in float64;
                            #   1e-7, 1e-5 in float32, pijax.trajopt.DEFAULT_TOLERANCES)
boxqp_iterations: 25
mjx_batch_size: 50
unroll: null                # time steps per trip of the scans over time (null: the solver's default)
line_search: sequential     # sequential (largest step first) | parallel (vmap)
