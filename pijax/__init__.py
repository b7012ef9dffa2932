"""pijax: batched path-integral and DDP trajectory optimisation in JAX.

Importing pijax sets ``XLA_FLAGS=--xla_cpu_use_fusion_emitters=false`` unless
the user set ``XLA_FLAGS`` (see :mod:`pijax._xla`). It does not import MJX:
``pijax.import_mjx()`` does, after ``pijax.check_mujoco_versions()``, without
MJX's "Failed to import warp" notices (see :mod:`pijax._mujoco`); an import hook
keeps a later plain ``from mujoco import mjx`` quiet too.
``pijax.provenance.provenance()`` records versions, devices and precision.
"""

from pijax import (
    _xla,  # noqa: F401  (first: sets XLA_FLAGS before JAX's backend starts)
    dmp,
    mppi,
    pi_control,
    provenance,
    trajopt,
)
from pijax._mujoco import MujocoVersionError, import_mjx, install_quiet_warp_import
from pijax._mujoco import check_versions as check_mujoco_versions
from pijax.dmp import (
    DMPConfig,
    DMPTrajectory,
    RhythmicDMPConfig,
    RhythmicTrajectory,
    min_jerk,
)
from pijax.dmp_task import DMPTask
from pijax.enac import make_enac
from pijax.engine import RunResult, RunState, init_runs, run_batched, stack_params
from pijax.exploration import (
    NOISE_MODES,
    make_held_sampler,
    make_sampler,
    noise_pattern,
    sample_eps,
)
from pijax.fd import make_fd
from pijax.gpomdp import make_gpomdp
from pijax.learner import (
    Batch,
    HeldNoise,
    Learner,
    Samples,
    StepInfo,
    make_batch,
    make_run,
    update,
)
from pijax.mppi import MPPIConfig, MPPIParams, make_mppi, mppi_params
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
from pijax.pi2_cma import (
    CovarParams,
    PI2CMAConfig,
    covar_params,
    make_pi2_cma,
)
from pijax.pi_control import (
    PIControlConfig,
    PIControlParams,
    make_pi_control,
    pi_control_params,
)
from pijax.pibb import PIBBConfig, make_pibb
from pijax.policy_gradient import PGConfig, PGParams, pg_params
from pijax.power import PoWERConfig, PoWERParams, make_power, power_params
from pijax.reinforce import make_reinforce
from pijax.task import (
    EpisodicTask,
    ForcingTask,
    RolloutResult,
    TaskSpec,
    batch_rollouts,
    control_cost,
    noiseless_cost,
    trajectory_cost,
)
from pijax.trajopt import (  # noqa: E402
    Problem,
    SolverConfig,
    SolverParams,
    TrajOptResult,
    make_mpc,
    make_solver,
    solve,
    solver_params,
)

__version__ = "0.1.0"

install_quiet_warp_import()  # a later plain `from mujoco import mjx` prints nothing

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
    "make_held_sampler",
    "make_sampler",
    "noise_pattern",
    "sample_eps",
    # the learner interface
    "Batch",
    "HeldNoise",
    "Learner",
    "Samples",
    "StepInfo",
    "make_batch",
    "make_run",
    "update",
    # the run engine: runs (and grids) vmapped, chunked, sharded
    "run_batched",
    "init_runs",
    "RunResult",
    "RunState",
    "stack_params",
    # PI2 (thesis 6.3, Table 6.1)
    "PI2Config",
    "PI2Info",
    "PI2Params",
    "PI2State",
    "make_pi2",
    "pi2_delta",
    "pi2_params",
    "pi2_weights",
    # beyond the thesis: PI2-CMA, PI^BB (Stulp & Sigaud), CMA-ES (pijax.cmaes,
    # needs evosax), rhythmic imitation (pijax.rhythmic)
    "CovarParams",
    "PI2CMAConfig",
    "covar_params",
    "make_pi2_cma",
    "PIBBConfig",
    "make_pibb",
    # policy-gradient baselines (thesis ch. 5) and PoWER
    "PGConfig",
    "PGParams",
    "pg_params",
    "make_fd",
    "make_reinforce",
    "make_gpomdp",
    "make_enac",
    "PoWERConfig",
    "PoWERParams",
    "power_params",
    "make_power",
    # model-based: the DDP family (pijax.trajopt) and path-integral control
    "trajopt",
    "Problem",
    "SolverConfig",
    "SolverParams",
    "TrajOptResult",
    "solver_params",
    "make_solver",
    "solve",
    "make_mpc",
    "pi_control",
    "PIControlConfig",
    "PIControlParams",
    "pi_control_params",
    "make_pi_control",
    "mppi",
    "MPPIConfig",
    "MPPIParams",
    "mppi_params",
    "make_mppi",
    # the task interface
    "EpisodicTask",
    "ForcingTask",
    "RolloutResult",
    "TaskSpec",
    "batch_rollouts",
    "control_cost",
    "noiseless_cost",
    "trajectory_cost",
    # the environment: MuJoCo / MJX version pair, quiet MJX import, provenance
    "MujocoVersionError",
    "check_mujoco_versions",
    "import_mjx",
    "provenance",
]
