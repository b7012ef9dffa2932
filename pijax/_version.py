"""pijax's version: the one statement of it (``pyproject.toml`` reads it as
its dynamic ``version``; ``pijax.__version__`` and the provenance record
re-export it)."""

__version__ = "0.1.0"
