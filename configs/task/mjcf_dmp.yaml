# Your own MuJoCo model (pijax.mjcf.dmp_task) for PI2 and the other episodic
# learners: one DMP per actuator whose output is that actuator's control,
# normalised to its ctrlrange (-1 .. 1 spans it; algo.noise is in these
# units). Model, targets and cost as configs/task/mjcf.yaml, e.g.
#   pijax-run task=mjcf_dmp task.model=/abs/path/reacher.xml \
#     '+task.body_targets.fingertip=[0.1,-0.1,0.01]' task.integrator=euler algo=pi2
defaults:
  - _mjcf_dmp  # every key with its library default (generated: runner/schema.py)
  - _self_

name: mjcf_dmp
updates: 100
