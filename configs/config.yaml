# Root config of `pijax-run` / `python -m pijax.runner.run`.
defaults:
  # the algorithm first, so that a task can pick its own default algorithm
  # (the trajopt tasks: `override /algo@_global_.algo: ilqg`); algo=... on the
  # command line wins over both
  - algo: pi2
  - task: viapoint_ndof
  # per-(algorithm, task) tuned values: configs/tuned/<algo>_<task>.yaml, when
  # one exists (the thesis tuned exploration and learning rates per task)
  - optional tuned: ${algo}_${task}
  - _self_

seed: 0                 # fixes every random draw (initial parameters, exploration); 0 <= seed < 2**31
runs: 10                # independent runs, vmapped inside one jit-compiled call
updates: ${task.updates}  # learning updates per run (task default: the thesis's)
resume: false           # continue from checkpoint.npz in the run dir (none there: start afresh, with a note)
overwrite: false        # replace a finished or interrupted run in the run dir (else refused)
checkpoint_every: 50    # updates between checkpoints (also the jit chunk length)
x64: false              # run in float64 (jax_enable_x64)
progress: true          # progress bar on stderr
memory_limit_gb: null   # refuse runs whose roll-out tensors exceed this (null: half the RAM)
# JAX's persistent compilation cache: a second identical run loads its compiled
# solver from disk. auto: $XDG_CACHE_HOME/pijax/jax (or ~/.cache/pijax/jax),
# or a folder; null turns it off
compile_cache: auto
divergence_ratio: 1000.0  # a run whose final cost exceeds this x its initial cost diverged (exit 4)
debug:
  stop_after: null      # stop after this many updates as if killed (tests resume)

hydra:
  run:
    dir: outputs/${task.name}/${algo.name}/${hydra:job.override_dirname}
  sweep:
    dir: multirun
    # task and algo are part of every job's folder, so no two jobs share one
    subdir: ${task.name}/${algo.name}/${hydra:job.override_dirname}
  job:
    config:
      override_dirname:
        exclude_keys: [resume, overwrite, progress, task, algo, debug.stop_after]
