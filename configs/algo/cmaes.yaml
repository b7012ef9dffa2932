# CMA-ES (Hansen) from evosax, on the flattened theta [D x B] with one full
# covariance; evosax's default CMA-ES parameters for the dimension and
# population. `noise`: initial step size (a per-block list becomes a
# coordinate scale, see pijax/cmaes.py).
name: cmaes
rollouts: 15  # population size
std_min: 1.0e-8           # step-size floor (evosax's 0 underflows in float32)
noise: 0.1
