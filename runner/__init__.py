"""The ``pijax-run`` app: Hydra entry, config checks, run folders, grid, plots.

The app wing sits between the library (``pijax``, with its tasks
``pijax.envs``) and the thesis studies (``pijax.experiments``): it imports the
library, never the studies, and the library never imports it. Hydra is
imported here and nowhere in the library. In the repository this is the
folder ``runner/``; installed, it is the subpackage ``pijax.runner``
(``pyproject.toml``'s ``package-dir``), so the wheel adds one top-level name.
"""
