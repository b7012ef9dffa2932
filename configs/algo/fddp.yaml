# FDDP: feasibility-driven DDP (Mastalli et al. 2020; crocoddyl's SolverFDDP,
# with box=boxqp on a bounded task its SolverBoxFDDP): multiple shooting from
# an initial state trajectory, the gaps closed during the solve, iLQR's
# Gauss-Newton model (pijax.trajopt.fddp).
# Every solver setting is the library's: configs/algo/_solver.yaml, generated
# from pijax.trajopt.SolverConfig and solver_params (python -m pijax.runner.schema).
defaults:
  - _solver  # every key with its library default (generated: runner/schema.py)
  - _self_

name: fddp
# the initial state trajectory (the runner's, runner/trajopt.py): task (the
# task's guess where it has one, e.g. cart_double_pendulum's start state held;
# else the roll-out), rollout (of the zero controls: single shooting's start),
# start (x0 at every node) or goal (the goal at every node)
init_states: task
