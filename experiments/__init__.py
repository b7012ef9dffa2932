"""The thesis studies: scripts that reproduce Theodorou (2011)'s figures.

The studies wing imports the app (``pijax.runner``) and the library
(``pijax``, ``pijax.envs``); nothing imports it back. In the repository this
is the folder ``experiments/``; installed, it is ``pijax.experiments``.
"""
