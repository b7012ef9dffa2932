"""MuJoCo set-up for the MuJoCo tasks: :func:`quiet_mujoco` (a leaf module).

Re-exported as :func:`pijax.envs.quiet_mujoco`. It lives here, not in the
package's ``__init__``, so that :mod:`pijax.envs.physics` and
:mod:`pijax.envs.brax_envs` take it without importing their own package's
``__init__`` (which imports them: an arrow back up, ``tests/test_layout.py``).
"""

from __future__ import annotations

import logging

from pijax._mujoco import import_mjx

# MuJoCo's C warnings go to the tasks' logger (the name they always had).
log = logging.getLogger("pijax.envs")


def quiet_mujoco() -> None:
    """Import MJX with its notices off stdout and route MuJoCo's warnings to logging.

    Checks first that ``mujoco`` and ``mujoco-mjx`` are the same release
    (:func:`pijax.check_mujoco_versions`; a mismatch raises
    :class:`pijax.MujocoVersionError`, a ``ValueError`` of one line).
    ``mujoco.mjx`` prints "Failed to import warp" on stdout when the optional
    Warp backend is missing: :func:`pijax.import_mjx` sends it to the
    ``pijax`` logger at DEBUG level. MuJoCo's C warnings ("the simulation is
    unstable") would go to stdout and to ``MUJOCO_LOG.TXT`` in the working
    directory: they go to the ``pijax.envs`` logger instead (instability
    itself is detected per roll-out, see :mod:`pijax.envs.physics`).
    Idempotent.
    """
    import mujoco  # lazy: `import pijax.envs` stays free of MuJoCo (0.2 s)

    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(lambda msg: log.debug("MuJoCo: %s", msg))
    import_mjx()
