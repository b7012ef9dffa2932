"""MuJoCo and MJX: the version pair, and ``mujoco.mjx`` imported without notices.

MuJoCo (``mujoco``, since 4.0 a meta-package over ``mujoco-core``) and MJX
(``mujoco-mjx``) are released together from one repository under one version
number: every MJX release X.Y.Z on PyPI has its MuJoCo release X.Y.Z (3.0.0 to
3.17.0, patch releases such as 3.1.1-3.1.6, 3.3.1-3.3.7 and 3.8.1 included;
4.1.0, 4.2.0; MuJoCo 4.0.0 and 4.0.1 had no MJX). MJX X.Y.Z reads MuJoCo
X.Y.Z's ``mjModel`` field by field, and MuJoCo's patch releases have changed
that struct too (3.1.5 added ``mesh_scale``), so the *whole* version must
agree, not only major.minor. The packages do not enforce it (mujoco-mjx 4.2.0
asks for ``mujoco-core>=4.2.0``, with no upper bound), which is how ``pip
install`` came to pair mujoco 4.2.0 with mujoco-mjx 3.17.0, whose
``put_model`` then fails with ``AttributeError: ... geom_solmix`` (issue 28).
:func:`check_versions` refuses such a pair with one line naming both versions
and the fix; it raises :class:`MujocoVersionError`, a ``ValueError``, which
the runner reports as one line on stderr and exit code 2.

``import pijax`` does not import MJX: that would add 0.8-1.1 s to every script,
including those that use no physics, where ``import pijax`` itself takes
1.6-1.9 s (wall time and ``python -X importtime``, 2 CPU cores: ``mujoco``
0.18 s and ``mujoco.mjx`` 0.78 s more). A script that uses MJX directly
imports it through :func:`import_mjx` (``pijax.import_mjx``),
which checks the pair first and imports ``mujoco.mjx`` with its "Failed to
import warp: ..." / "Failed to import mujoco_warp: ..." notices (``print``
calls in ``mujoco/mjx/warp/__init__.py`` when the optional Warp backend is
missing) sent to this module's logger (``pijax._mujoco``, under ``pijax``) at
DEBUG level instead of stdout::

    import pijax

    mjx = pijax.import_mjx()  # the same module as `from mujoco import mjx`

Once imported, later ``from mujoco import mjx`` statements print nothing.
And ``import pijax`` installs :class:`QuietWarpFinder`, an import hook that
costs nothing until MJX's Warp module is first imported: from then on a plain
``from mujoco import mjx`` anywhere in the process (a user's script, brax) is
quiet as well, its notices logged the same way.
"""

from __future__ import annotations

import contextlib
import io
import logging
import sys
from importlib import metadata
from types import ModuleType

log = logging.getLogger(__name__)

# How to get the tested pair back (from a pijax source tree).
LOCK_FIX = "pip install -e . -c requirements.lock"


class MujocoVersionError(ValueError):
    """MuJoCo and MJX are missing or installed at different versions (one line)."""


def _installed_version(dist: str) -> str | None:
    """The installed version of distribution ``dist``; ``None`` when absent."""
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def check_versions() -> dict[str, str]:
    """Check that ``mujoco`` and ``mujoco-mjx`` are installed at the same version.

    ``mujoco-core`` (MuJoCo 4's library, which ``mujoco`` pins exactly) is
    checked too where it is installed.

    Returns:
        ``{"mujoco": version, "mujoco-mjx": version}``.

    Raises:
        MujocoVersionError: one line naming the versions found and the fix
            (install the matching ``mujoco-mjx`` / ``mujoco``, or reinstall
            pijax with its lock file).
    """
    mujoco = _installed_version("mujoco")
    core = _installed_version("mujoco-core")
    mjx = _installed_version("mujoco-mjx")
    lock = f"or reinstall with the lock file: {LOCK_FIX}"
    if mujoco is None:
        if mjx is None:
            raise MujocoVersionError(
                f"mujoco and mujoco-mjx are not installed; fix: {LOCK_FIX}"
            )
        raise MujocoVersionError(
            f"mujoco is not installed (mujoco-mjx {mjx} is); fix: "
            f'pip install "mujoco=={mjx}", {lock}'
        )
    if mjx is None:
        raise MujocoVersionError(
            f"mujoco-mjx is not installed (mujoco {mujoco} is); fix: "
            f'pip install "mujoco-mjx=={mujoco}", {lock}'
        )
    if mujoco != mjx or (core is not None and core != mujoco):
        core_note = f" (mujoco-core {core})" if core not in (None, mujoco) else ""
        raise MujocoVersionError(
            f"mujoco {mujoco}{core_note} and mujoco-mjx {mjx} do not match (MJX "
            "needs the MuJoCo release of its own version); fix: "
            f'pip install "mujoco-mjx=={mujoco}", {lock}'
        )
    return {"mujoco": mujoco, "mujoco-mjx": mjx}


def import_mjx(check: bool = True) -> ModuleType:
    """``mujoco.mjx``, imported without its notices on stdout.

    Args:
        check: run :func:`check_versions` first (a mismatched pair fails
            later, inside ``mjx.put_model``, with an ``AttributeError``).

    Returns:
        The ``mujoco.mjx`` module. Lines it printed while importing go to
        this module's logger at DEBUG level. Idempotent: a second call (or
        an MJX already imported) only checks the versions.

    Raises:
        MujocoVersionError: see :func:`check_versions`.
    """
    if check:
        check_versions()
    install_quiet_warp_import()  # the one place the notices are captured
    from mujoco import mjx

    return mjx


_WARP = "mujoco.mjx.warp"


class _QuietLoader:
    """Runs ``loader``'s module code with stdout captured to the logger."""

    def __init__(self, loader):
        self._loader = loader

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module):
        buf = io.StringIO()
        try:
            with contextlib.redirect_stdout(buf):
                self._loader.exec_module(module)
        finally:
            for line in buf.getvalue().splitlines():
                if line.strip():
                    log.debug("mujoco.mjx: %s", line)

    def __getattr__(self, name):  # get_source, is_package, ... of the real loader
        return getattr(self._loader, name)


class QuietWarpFinder:
    """``sys.meta_path`` hook: ``mujoco.mjx.warp`` (which prints "Failed to import
    warp" when Warp is missing) is found as usual and executed with its stdout
    sent to this module's logger at DEBUG level. Every other import is left to
    the next finder."""

    @staticmethod
    def find_spec(fullname, path=None, target=None):
        if fullname != _WARP:
            return None
        from importlib.machinery import PathFinder

        spec = PathFinder.find_spec(fullname, path, target)
        if spec is not None and spec.loader is not None:
            spec.loader = _QuietLoader(spec.loader)
        return spec


def install_quiet_warp_import() -> None:
    """Put :class:`QuietWarpFinder` first on ``sys.meta_path`` (idempotent)."""
    if not any(f is QuietWarpFinder for f in sys.meta_path):
        sys.meta_path.insert(0, QuietWarpFinder)
