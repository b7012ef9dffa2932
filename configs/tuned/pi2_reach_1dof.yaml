# @package algo
# pi2 on reach_1dof: tuned values, applied through the root config's
# defaults list (optional tuned: ${algo}_${task}); command-line overrides win.
# kinematic tasks: python -m experiments.repro.tune_all <task> [task.dof=d]
# (configs/sweep/tune_viapoint_pi2.yaml, preset lab2010, 1 run x 200 updates,
# score: area under the log-cost curve; results/tuning/*.json), per DOF count.
noise: 1.0
