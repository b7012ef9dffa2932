"""pijax: batched path-integral and DDP trajectory optimisation in JAX.

Importing pijax sets ``XLA_FLAGS=--xla_cpu_use_fusion_emitters=false`` unless
the user set ``XLA_FLAGS`` (see :mod:`pijax._xla`).
"""

from pijax import (
    _xla,  # noqa: F401  (first: sets XLA_FLAGS before JAX's backend starts)
    dmp,
)
from pijax.dmp import (
    DMPConfig,
    DMPTrajectory,
    RhythmicDMPConfig,
    RhythmicTrajectory,
    min_jerk,
)
from pijax.dmp_task import DMPTask
from pijax.exploration import NOISE_MODES, make_sampler, sample_eps
from pijax.learner import (
    Batch,
    Learner,
    Samples,
    StepInfo,
    make_batch,
    make_run,
    update,
)
from pijax.pi2 import (
    PI2Config,
    PI2Info,
    PI2Params,
    PI2State,
    make_pi2,
    pi2_delta,
    pi2_params,
    pi2_weights,
)
from pijax.task import (
    EpisodicTask,
    RolloutResult,
    TaskSpec,
    batch_rollouts,
    control_cost,
    noiseless_cost,
    trajectory_cost,
)

__version__ = "0.1.0"

__all__ = [
    # DMPs (thesis 6.1): dmp.rollout, dmp.fit, dmp.rhythmic_rollout, ...
    "dmp",
    "DMPConfig",
    "DMPTrajectory",
    "RhythmicDMPConfig",
    "RhythmicTrajectory",
    "min_jerk",
    "DMPTask",
    # exploration
    "NOISE_MODES",
    "make_sampler",
    "sample_eps",
    # the learner interface
    "Batch",
    "Learner",
    "Samples",
    "StepInfo",
    "make_batch",
    "make_run",
    "update",
    # PI2 (thesis 6.3, Table 6.1)
    "PI2Config",
    "PI2Info",
    "PI2Params",
    "PI2State",
    "make_pi2",
    "pi2_delta",
    "pi2_params",
    "pi2_weights",
    # the task interface
    "EpisodicTask",
    "RolloutResult",
    "TaskSpec",
    "batch_rollouts",
    "control_cost",
    "noiseless_cost",
    "trajectory_cost",
]
