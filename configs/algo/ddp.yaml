# DDP: second-order dynamics terms (thesis eq. 2.92 with eqs 2.44-2.46).
name: ddp
max_iterations: 200
derivatives: mjx_autodiff   # autodiff | mjx_autodiff | native_fd (first order only)
box: boxqp                  # none | boxqp (Tassa 2014) | clamp_step (thesis Table 8.1)
eig_fix: false              # thesis 8.2 eigenvalue fix of H (then + eig_lambda)
eig_lambda: 1.0e-6
mu_init: 0.0                # state-space regulariser Quu + mu B^T B (Tassa 2012)
mu_min: 1.0e-6
mu_max: 1.0e10
mu_factor: 1.6
alphas: [1.0, 0.5, 0.25, 0.1, 0.05, 0.01, 0.005, 0.001]  # evaluated in parallel
accept_ratio: 0.1           # accept when actual / expected reduction exceeds this
tol_fun: 1.0e-5             # converged when a step gains less than this fraction
tol_grad: 1.0e-5            # converged when mean max |k| / (|u| + 1) is below
boxqp_iterations: 25
mjx_batch_size: 50
