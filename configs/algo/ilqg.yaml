# iLQG: first-order dynamics + control/state-dependent noise terms (thesis eqs 8.6-8.7).
# Every setting is the library's: configs/algo/_solver.yaml, generated from
# pijax.trajopt.SolverConfig and solver_params (python -m pijax.runner.schema).
# Defaults worth knowing: derivatives=auto (autodiff for pure-JAX dynamics; on
# an MJX task on CPU MuJoCo's finite differences, native_fd for ilqr/ilqg and
# native_fd2 for ddp/sddp; mjx_autodiff on an accelerator or an RK4 model),
# box=auto (boxqp on a task with control bounds, none without),
# max_iterations=1000, x64=true (float64, as crocoddyl). Override any of them:
# algo.box=clamp_step algo.derivatives=mjx_autodiff.
defaults:
  - _solver  # every key with its library default (generated: runner/schema.py)
  - _self_

name: ilqg
