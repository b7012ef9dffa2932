# Finite-difference gradient by regression on parameter perturbations, thesis 5.1.
# noise and lr: these defaults, or the values tuned per task in
# configs/tuned/fd_<task>.yaml (viapoint_ndof per DOF count), as the thesis tuned both per algorithm
# and task (6.4). Redo the tuning: python -m pijax.experiments.reproduce tune, or
# pijax-run -m +sweep=tune_viapoint algo=fd.
defaults:
  - _pg  # every key with its library default (generated: runner/schema.py)
  - _self_

name: fd
