"""pijax: batched path-integral and DDP trajectory optimisation in JAX.

Theodorou's thesis (2011), *Iterative Path Integral Stochastic Optimal
Control*, as pure functions over explicit states (``init`` / ``ask`` /
``tell``): DMPs and PI2 with its baselines, iLQR / iLQG / DDP / SDDP,
path-integral control and MPPI. Each name below has its own ``help()``.

Episodic learning (thesis ch. 5-6)::

    task = pijax.DMPTask(pijax.DMPConfig(n_dof=2), y0, goal, cost_fn, R)
    learner = pijax.make_learner("pi2", task)        # any name of LEARNERS
    params = pijax.default_params("pi2", task, noise=sigma)  # theta's units
    state = learner.init(key, task.initial_theta(key), params)
    state, info = jax.jit(pijax.make_run(learner, task, 100))(state, params)

* tasks: ``DMPTask``, ``DMPConfig``, ``EpisodicTask`` (your own), ``TaskSpec``,
  ``noiseless_cost``; DMPs in :mod:`pijax.dmp`.
* learners: ``LEARNERS``, ``make_learner``, ``default_params`` (a ``Learner``);
  one update ``update`` (``ask``, ``make_batch``, ``tell``), ``make_run``
  (``lax.scan``), ``tell_costs`` (costs measured outside JAX). Each learner's
  own constructor and params builder: ``make_pi2`` / ``pi2_params``,
  ``make_pi2_cma`` / ``make_pibb`` / ``covar_params``, ``make_cmaes`` /
  ``cmaes_params``, ``make_power`` / ``power_params``, ``make_fd`` /
  ``make_reinforce`` / ``make_gpomdp`` / ``make_enac`` / ``pg_params``.
* many runs at once: ``run_batched``, ``init_runs``, ``stack_params``
  (:mod:`pijax.engine`).
* model-based (:mod:`pijax.trajopt`): ``Problem``, ``SolverConfig``,
  ``solver_params``, ``make_solver``, ``solve``, ``make_mpc``;
  :mod:`pijax.pi_control` and :mod:`pijax.mppi`.
* environment: ``check_mujoco_versions``, ``import_mjx``, ``provenance``.

Records (NamedTuples: params, states, results) are importable from here but
documented in their modules, out of this page: ``Learner``, ``PI2Params``,
``PI2State``, ``PI2Info``, ``CovarParams``, ``PGParams``, ``PoWERParams``,
``Samples``, ``Batch``, ``HeldNoise``, ``StepInfo``, ``RolloutResult``,
``RunResult``, ``RunState``, ``SolverParams``, ``TrajOptResult``,
``PIControlParams``, ``MPPIParams``, ``DMPTrajectory``, ``RhythmicTrajectory``;
so are the learners' and controllers' config dataclasses (``PI2Config``,
``PGConfig``, ``SolverConfig``, ...): ``pijax.RECORDS`` lists them all.

Importing pijax sets ``XLA_FLAGS=--xla_cpu_use_fusion_emitters=false`` unless
the user set ``XLA_FLAGS`` (:mod:`pijax._xla`). It imports neither MJX
(``pijax.import_mjx()`` does, quietly, after ``check_mujoco_versions()``) nor
evosax (on the first CMA-ES build).
"""

from pijax import (
    _xla,  # noqa: F401  (first: sets XLA_FLAGS before JAX's backend starts)
    dmp,
    mppi,
    pi_control,
    provenance,
    trajopt,
)

# `X as X`: importable from pijax, left out of __all__ (see RECORDS below)
from pijax._mujoco import MujocoVersionError as MujocoVersionError
from pijax._mujoco import check_versions as check_mujoco_versions
from pijax._mujoco import import_mjx, install_quiet_warp_import
from pijax._version import __version__ as __version__
from pijax.cmaes import CMAESConfig as CMAESConfig
from pijax.cmaes import cmaes_params, make_cmaes
from pijax.dmp import (
    DMPConfig,
    min_jerk,
)
from pijax.dmp import DMPTrajectory as DMPTrajectory
from pijax.dmp import RhythmicDMPConfig as RhythmicDMPConfig
from pijax.dmp import RhythmicTrajectory as RhythmicTrajectory
from pijax.dmp_task import DMPTask
from pijax.enac import make_enac
from pijax.engine import RunResult as RunResult
from pijax.engine import RunState as RunState
from pijax.engine import init_runs, run_batched, stack_params
from pijax.exploration import (
    NOISE_MODES,
    make_held_sampler,
    make_sampler,
    noise_pattern,
    sample_eps,
)
from pijax.fd import make_fd
from pijax.gpomdp import make_gpomdp
from pijax.learner import Batch as Batch
from pijax.learner import HeldNoise as HeldNoise
from pijax.learner import Learner as Learner
from pijax.learner import Samples as Samples
from pijax.learner import StepInfo as StepInfo
from pijax.learner import (
    make_batch,
    make_run,
    tell_costs,
    update,
)
from pijax.learners import (
    LEARNERS,
    default_params,
    learner_config,
    make_learner,
    register_learner,
)
from pijax.learners import LearnerEntry as LearnerEntry
from pijax.mppi import MPPIConfig as MPPIConfig
from pijax.mppi import MPPIParams as MPPIParams
from pijax.mppi import make_mppi, mppi_params
from pijax.pi2 import PI2Config as PI2Config
from pijax.pi2 import PI2Info as PI2Info
from pijax.pi2 import PI2Params as PI2Params
from pijax.pi2 import PI2State as PI2State
from pijax.pi2 import (
    make_pi2,
    pi2_delta,
    pi2_params,
    pi2_weights,
)
from pijax.pi2_cma import CovarParams as CovarParams
from pijax.pi2_cma import PI2CMAConfig as PI2CMAConfig
from pijax.pi2_cma import (
    covar_params,
    make_pi2_cma,
)
from pijax.pi_control import PIControlConfig as PIControlConfig
from pijax.pi_control import PIControlParams as PIControlParams
from pijax.pi_control import (
    make_pi_control,
    pi_control_params,
)
from pijax.pibb import PIBBConfig as PIBBConfig
from pijax.pibb import make_pibb
from pijax.policy_gradient import PGConfig as PGConfig
from pijax.policy_gradient import PGParams as PGParams
from pijax.policy_gradient import pg_params
from pijax.power import PoWERConfig as PoWERConfig
from pijax.power import PoWERParams as PoWERParams
from pijax.power import make_power, power_params
from pijax.reinforce import make_reinforce
from pijax.task import (
    EpisodicTask,
    TaskSpec,
    batch_rollouts,
    control_cost,
    noiseless_cost,
    trajectory_cost,
)
from pijax.task import ForcingTask as ForcingTask
from pijax.task import RolloutResult as RolloutResult
from pijax.trajopt import (  # noqa: E402
    Problem,
    make_mpc,
    make_solver,
    solve,
    solver_params,
)
from pijax.trajopt import SolverConfig as SolverConfig
from pijax.trajopt import SolverParams as SolverParams
from pijax.trajopt import TrajOptResult as TrajOptResult

install_quiet_warp_import()  # a later plain `from mujoco import mjx` prints nothing

# What help(pijax) shows: functions and the classes a user builds. The
# records (NamedTuples) and the config dataclasses of the learners and
# controllers are importable from here too (module doc), documented in their
# modules.
__all__ = [
    # DMPs (thesis 6.1) and episodic tasks
    "dmp",
    "DMPConfig",
    "DMPTask",
    "min_jerk",
    "EpisodicTask",
    "TaskSpec",
    "batch_rollouts",
    "control_cost",
    "noiseless_cost",
    "trajectory_cost",
    # one way to make any learner
    "LEARNERS",
    "make_learner",
    "default_params",
    "learner_config",
    "register_learner",
    # the learner interface: one update, a run, costs from outside JAX
    "update",
    "make_batch",
    "make_run",
    "tell_costs",
    # exploration
    "NOISE_MODES",
    "make_held_sampler",
    "make_sampler",
    "noise_pattern",
    "sample_eps",
    # the run engine: runs (and grids) vmapped, chunked, sharded
    "run_batched",
    "init_runs",
    "stack_params",
    # each learner's constructor and params builder (thesis 6.3, ch. 5;
    # PI2-CMA, PI^BB, CMA-ES and PoWER beyond the thesis)
    "make_pi2",
    "pi2_params",
    "pi2_delta",
    "pi2_weights",
    "make_pi2_cma",
    "make_pibb",
    "covar_params",
    "make_cmaes",
    "cmaes_params",
    "make_power",
    "power_params",
    "make_fd",
    "make_reinforce",
    "make_gpomdp",
    "make_enac",
    "pg_params",
    # model-based: the DDP family (pijax.trajopt) and path-integral control
    "trajopt",
    "Problem",
    "solver_params",
    "make_solver",
    "solve",
    "make_mpc",
    "pi_control",
    "pi_control_params",
    "make_pi_control",
    "mppi",
    "mppi_params",
    "make_mppi",
    # the environment: MuJoCo / MJX version pair, quiet MJX import, provenance
    "check_mujoco_versions",
    "import_mjx",
    "provenance",
]

# Importable from pijax, documented in their modules (module doc).
RECORDS = (
    "Learner",
    "SolverConfig",
    "Batch",
    "HeldNoise",
    "Samples",
    "StepInfo",
    "RolloutResult",
    "RunResult",
    "RunState",
    "PI2Info",
    "PI2Params",
    "PI2State",
    "CovarParams",
    "PGParams",
    "PoWERParams",
    "SolverParams",
    "TrajOptResult",
    "PIControlParams",
    "MPPIParams",
    "DMPTrajectory",
    "RhythmicTrajectory",
    "RhythmicDMPConfig",
    "ForcingTask",
    "LearnerEntry",
    "PI2Config",
    "PI2CMAConfig",
    "PIBBConfig",
    "CMAESConfig",
    "PoWERConfig",
    "PGConfig",
    "PIControlConfig",
    "MPPIConfig",
    "MujocoVersionError",
)


def __getattr__(name: str):
    """``pijax.mjcf`` on first use: importing it loads MuJoCo's model
    compiler, which ``import pijax`` alone does not need."""
    if name == "mjcf":
        import importlib

        return importlib.import_module("pijax.mjcf")
    raise AttributeError(f"module 'pijax' has no attribute {name!r}")
