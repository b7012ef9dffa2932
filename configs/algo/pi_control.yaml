# Path-integral control for general systems, thesis Table 4.1 / 4.6 / 4.7.
# The exploration noise is not free: lambda R^-1 = Sigma_eps (the path-integral
# condition), so `lam` (temperature) sets it together with the task's R; it is
# tuned per task below (cost after 100 iterations of 512-1024 samples).
name: pi_control
samples: 1024           # K sampled trajectories per iteration
iterations: 100
mode: iterative         # iterative (4.6) | passive (Table 4.1, sample the passive dynamics)
tuned:
  pendulum: {lam: 0.001}
  cartpole: {lam: 0.0001}
lam: ${oc.select:algo.tuned.${task.name}.lam,1.0}   # lambda
h: 0.0                  # > 0: eq. 6.27-style normalised temperature instead of 1/lambda
risk_sensitive: false   # 4.7: use the task's noise matrix as disturbance C
gamma: null             # risk parameter (null: risk neutral); checked against eq. 4.58
state_dependent_G: true
