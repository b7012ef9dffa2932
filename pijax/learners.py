"""One way to make any learner: a registry from names to learners.

Every episodic learner the CLI knows is an entry of :data:`LEARNERS` (its
config dataclass, its constructor and its params builder), so a script swaps
learners by changing one name::

    for name in pijax.LEARNERS:
        learner = pijax.make_learner(name, task)           # static settings
        params = pijax.default_params(name, task)          # sweepable numbers
        state = learner.init(key, task.initial_theta(key), params)
        state, info = jax.jit(pijax.make_run(learner, task, 50))(state, params)

``make_learner(name, task, **settings)`` takes the fields of the learner's
config dataclass (``n_rollouts``, ``noise_mode``, ...);
``default_params(name, task, **overrides)`` the arguments of its params
builder (``noise``, ``h``, ``lr``, ...). Both are the library's one source of
each default (as evosax's ``default_params``); an unknown name or setting is
refused in one line that lists the valid ones. The CLI
(``runner/registry.py``) builds its learners through the same two calls.

The params builders work under ``jax.jit`` / ``jax.vmap``: values that are
tracers are not validated (a sweep over a setting)::

    noises = jnp.array([0.05, 0.1, 0.2])
    params = jax.vmap(lambda n: pijax.default_params("pi2", task, noise=n))(noises)

The defaults of ``noise`` (all), ``lr`` (the gradient learners) and ``lam``
(PoWER) are the CLI's untuned ones: they depend on the task's scale of
``theta`` and of the cost, and the thesis tuned them per task and learner
(6.4; ``configs/tuned/`` holds pijax's tuned values).
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable
from typing import Any

from pijax import cmaes, enac, fd, gpomdp, pi2, pi2_cma, pibb, power, reinforce
from pijax.learner import THESIS_ROLLOUTS, Learner
from pijax.policy_gradient import PGConfig, pg_params
from pijax.task import EpisodicTask, check_task

# arguments of a params builder that are not settings: default_params fills them
_FILLED = ("task", "config", "algo")


@dataclasses.dataclass(frozen=True)
class LearnerEntry:
    """How to make one learner.

    Attributes:
        config: the static settings dataclass (``make_learner``'s settings are
            its fields).
        make: ``(config, task) -> Learner``.
        params: the params builder; its keyword arguments but ``task``,
            ``config`` and ``algo`` (filled in by :func:`default_params`) are
            the overrides.
        doc: one line for listings.
        defaults: config fields whose defaults differ from the dataclass's
            (``pi2_literal``: PI2 read literally).
        params_config: config fields the params depend on (CMA-ES: evosax's
            weights depend on the population ``n_rollouts``), which
            :func:`default_params` accepts too.
    """

    config: type
    make: Callable[[Any, EpisodicTask], Learner]
    params: Callable[..., Any]
    doc: str
    defaults: dict = dataclasses.field(default_factory=dict)
    params_config: tuple[str, ...] = ()

    def settings(self) -> tuple[str, ...]:
        """The names ``make_learner`` accepts (the config's fields)."""
        return tuple(f.name for f in dataclasses.fields(self.config))

    def overrides(self) -> tuple[str, ...]:
        """The names ``default_params`` accepts."""
        sig = inspect.signature(self.params).parameters
        names = tuple(n for n in sig if n not in _FILLED)
        return names + self.params_config


def _pg(make, doc: str) -> LearnerEntry:
    return LearnerEntry(PGConfig, make, pg_params, doc)


LEARNERS: dict[str, LearnerEntry] = {
    "pi2": LearnerEntry(
        pi2.PI2Config,
        pi2.make_pi2,
        pi2.pi2_params,
        "PI2, thesis Table 6.1, as the lab runs it (reuse, linear annealing)",
    ),
    "pi2_literal": LearnerEntry(
        pi2.PI2Config,
        pi2.make_pi2,
        pi2.pi2_params,
        "PI2, thesis Table 6.1 read literally (constant noise, no reuse)",
        defaults={"n_rollouts": THESIS_ROLLOUTS, "n_reuse": 0, "anneal": "none"},
    ),
    "pi2_cma": LearnerEntry(
        pi2_cma.PI2CMAConfig,
        pi2_cma.make_pi2_cma,
        pi2_cma.covar_params,
        "PI2-CMA, PI2 with covariance adaptation (Stulp & Sigaud 2012)",
    ),
    "pibb": LearnerEntry(
        pibb.PIBBConfig,
        pibb.make_pibb,
        pi2_cma.covar_params,
        "PI^BB, black-box PI2 (Stulp & Sigaud 2012/2013)",
    ),
    "cmaes": LearnerEntry(
        cmaes.CMAESConfig,
        cmaes.make_cmaes,
        cmaes.cmaes_params,
        "CMA-ES (Hansen), from evosax",
        params_config=("n_rollouts",),
    ),
    "power": LearnerEntry(
        power.PoWERConfig,
        power.make_power,
        power.power_params,
        "PoWER (Kober & Peters), reward exp(-R / lambda)",
    ),
    "fd": _pg(fd.make_fd, "finite-difference gradient by regression, 5.1"),
    "reinforce": _pg(
        reinforce.make_reinforce, "episodic REINFORCE, opt. baseline, 5.2"
    ),
    "gpomdp": _pg(gpomdp.make_gpomdp, "GPOMDP, time-dependent optimal baseline, 5.3"),
    "enac": _pg(enac.make_enac, "episodic Natural Actor-Critic, eq. 5.16"),
}


def register_learner(name: str, entry: LearnerEntry) -> None:
    """Add (or replace) the learner ``name`` in :data:`LEARNERS`."""
    LEARNERS[name] = entry


def learner_entry(name: str) -> LearnerEntry:
    """The :class:`LearnerEntry` of ``name``; one line listing the valid ones."""
    if not isinstance(name, str) or name not in LEARNERS:
        raise ValueError(
            f"unknown learner {name!r}; valid learners: {', '.join(LEARNERS)}"
        )
    return LEARNERS[name]


def _refuse_unknown(what: str, name: str, given, valid) -> None:
    unknown = [k for k in given if k not in valid]
    if unknown:
        raise ValueError(
            f"{what}({name!r}): unknown setting {unknown[0]!r}; valid: "
            f"{', '.join(valid)}"
        )


def _check_type(name: str, key: str, value, default) -> None:
    """A setting of the type of its default (a bool for a bool, ...)."""
    if isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(default, str):
        ok = isinstance(value, str)
    else:
        ok = True
    if not ok:
        raise ValueError(
            f"make_learner({name!r}): {key} must be a {type(default).__name__} "
            f"like its default {default!r}, got {value!r}"
        )


def learner_config(name: str, **settings):
    """The config dataclass of ``name`` with its defaults and ``settings``.

    Raises:
        ValueError: unknown learner or setting, a setting of the wrong type, or
            one the config refuses (one line each).
    """
    entry = learner_entry(name)
    _refuse_unknown("make_learner", name, settings, entry.settings())
    fields = {f.name: f.default for f in dataclasses.fields(entry.config)}
    for key, value in settings.items():
        _check_type(name, key, value, fields[key])
    return entry.config(**{**entry.defaults, **settings})


def make_learner(name: str, task: EpisodicTask, **settings) -> Learner:
    """Build the learner ``name`` for ``task``.

    Args:
        name: a key of :data:`LEARNERS` (``pi2``, ``pi2_literal``,
            ``pi2_cma``, ``pibb``, ``cmaes``, ``power``, ``fd``,
            ``reinforce``, ``gpomdp``, ``enac``).
        task: an episodic task (:class:`pijax.DMPTask` or your own
            :class:`pijax.EpisodicTask`); its shapes are checked first
            (:func:`pijax.task.check_task`).
        **settings: fields of the learner's config dataclass
            (``LEARNERS[name].config``), e.g. ``n_rollouts=20``.

    Returns:
        The :class:`pijax.Learner` (``init``, ``ask``, ``tell``,
        ``tell_costs``).

    Raises:
        ValueError: one line naming the unknown name or setting and the valid
            ones, or the shape a task array should have.

    Example:
        >>> learner = pijax.make_learner("pibb", task, n_rollouts=20)
        >>> params = pijax.default_params("pibb", task, noise=0.5)
    """
    config = learner_config(name, **settings)
    check_task(task, f"make_learner({name!r})")
    return learner_entry(name).make(config, task)


def default_params(name: str, task: EpisodicTask, **overrides):
    """The params pytree of learner ``name`` with the library's defaults.

    Args:
        name: a key of :data:`LEARNERS`.
        task: the task (the noise's shape is checked against its DOF and basis).
        **overrides: arguments of the learner's params builder
            (``LearnerEntry.overrides()``: e.g. ``noise``, ``h``, ``lr``);
            for CMA-ES also ``n_rollouts``, the population the learner is made
            with. Tracers (inside ``jit`` / ``vmap``) pass unchecked.

    Returns:
        The learner's params (:class:`pijax.PI2Params`, :class:`CovarParams`,
        :class:`PGParams`, :class:`PoWERParams` or CMA-ES's params).

    Raises:
        ValueError: unknown learner or override (one line listing the valid
            ones), or an impossible value.
    """
    entry = learner_entry(name)
    _refuse_unknown("default_params", name, overrides, entry.overrides())
    config_keys = {k: overrides.pop(k) for k in entry.params_config if k in overrides}
    filled = {"task": task, "algo": name}
    if "config" in inspect.signature(entry.params).parameters:
        filled["config"] = learner_config(name, **config_keys)
    sig = inspect.signature(entry.params).parameters
    kwargs = {k: v for k, v in filled.items() if k in sig}
    return entry.params(**kwargs, **overrides)
