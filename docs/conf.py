"""Sphinx configuration of pijax's documentation site (docs/).

Build (README "Documentation"; CI runs it with warnings as errors):

    python -m sphinx -W --keep-going -b html docs docs/_build/html

Pages are MyST Markdown; tutorials are jupytext py:percent scripts
(``docs/tutorials/*.py``, every one picked up by the tutorials page's glob)
that myst-nb executes at every build, their plots embedded. The API reference
is generated from the docstrings: one page per module of :data:`API_MODULES`
that imports (so a module still being written elsewhere joins the reference
the day it lands, with no edit here), written to ``docs/api/generated/``.
"""

from __future__ import annotations

import importlib
import inspect
import pathlib
import re
import sys
import types

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))  # the checkout's pijax, also without an install

project = "pijax"
author = "pijax contributors"
copyright = "2026, pijax contributors"  # noqa: A001 (Sphinx's name)
release = version = "0.1.0"

extensions = [
    "myst_nb",  # MyST Markdown pages and executed notebooks (jupytext)
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",  # Google-style docstrings (Args / Returns / Attributes)
    "sphinx.ext.viewcode",
    "sphinx.ext.mathjax",
]
source_suffix = {".md": "myst-nb", ".py": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = [
    "_build",
    "conf.py",
    "tutorials/_*",
    "api/generated/_*",
    "**/.ipynb_checkpoints",
]
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# --- tutorials: jupytext scripts, executed at every build -------------------
nb_custom_formats = {".py": ["jupytext.reads", {"fmt": "py:percent"}]}
nb_execution_mode = "force"
nb_execution_timeout = 600  # seconds per cell (myst-nb); CI has its own limit
nb_execution_raise_on_error = True  # an exception in a tutorial fails the build
nb_execution_show_tb = True
nb_merge_streams = True

# --- API reference -----------------------------------------------------------
# Every public module; a module that does not import (not written yet) is left
# out of the reference, not an error. pijax.learners and pijax.mjcf come from
# issue 31's other parts.
API_MODULES = [
    "pijax",
    "pijax.dmp",
    "pijax.dmp_task",
    "pijax.task",
    "pijax.learner",
    "pijax.learners",
    "pijax.engine",
    "pijax.exploration",
    "pijax.weighting",
    "pijax.pi2",
    "pijax.pi2_cma",
    "pijax.pibb",
    "pijax.cmaes",
    "pijax.policy_gradient",
    "pijax.fd",
    "pijax.reinforce",
    "pijax.gpomdp",
    "pijax.enac",
    "pijax.power",
    "pijax.rhythmic",
    "pijax.trajopt",
    "pijax.trajopt.problem",
    "pijax.trajopt.solver",
    "pijax.trajopt.fddp",
    "pijax.trajopt.loop",
    "pijax.trajopt.backward",
    "pijax.trajopt.boxqp",
    "pijax.trajopt.linalg",
    "pijax.trajopt.derivatives",
    "pijax.trajopt.mpc",
    "pijax.trajopt.memory",
    "pijax.memory",
    "pijax.pi_control",
    "pijax.mppi",
    "pijax.mjcf",
    "pijax.provenance",
]
# Modules whose page lists their re-exports instead of documenting them again
# (each object is documented once, in the module that defines it).
REEXPORTING = {"pijax", "pijax.trajopt"}

autodoc_default_options = {"members": True, "show-inheritance": False}
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = False  # "Attributes:" as attribute entries (names kept whole)
napoleon_attr_annotations = False  # types are in the signatures already
napoleon_use_rtype = False


def _skip(app, what, name, obj, skip, options):
    """Leave out NamedTuple field aliases (their class docstring lists them)."""
    doc = getattr(obj, "__doc__", None) or ""
    if doc.startswith("Alias for field number"):
        return True
    return skip


def _importable(name: str) -> bool:
    try:
        importlib.import_module(name)
    except ModuleNotFoundError as err:
        if err.name and (err.name == name or name.startswith(err.name + ".")):
            return False
        raise  # a module that exists but fails to import is a real error
    return True


def _summary(obj) -> str:
    """The first line of ``obj``'s docstring as Markdown table text."""
    doc = inspect.getdoc(obj) or ""
    line = doc.strip().split("\n\n")[0].replace("\n", " ")
    line = re.sub(r":[a-z]+:`~?([^`<]*?)(?: <[^>]*>)?`", r"`\1`", line)  # RST roles
    return line.replace("|", "\\|")


def _reexports(name: str) -> str:
    """A table of ``name.__all__``: each name linked to its documentation."""
    module = importlib.import_module(name)
    rows = ["| name | defined in | summary |", "|---|---|---|"]
    for attr in module.__all__:
        obj = getattr(module, attr)
        if isinstance(obj, types.ModuleType):
            link, home = f"{{py:mod}}`{attr} <{obj.__name__}>`", obj.__name__
        elif getattr(obj, "__module__", name) != name and hasattr(obj, "__qualname__"):
            home = obj.__module__
            link = f"{{py:obj}}`{attr} <{home}.{obj.__qualname__}>`"
        else:  # a constant: documented (if at all) in the module's text
            link, home = f"`{attr}`", name
        documented = callable(obj) or isinstance(obj, types.ModuleType)
        summary = _summary(obj) if documented else ""
        rows.append(f"| {link} | `{home}` | {summary} |")
    return "\n".join(rows)


def write_api_pages(app) -> None:
    """One page per importable module of :data:`API_MODULES`, and the API
    index's toctree in that order (``api/generated/``, not committed)."""
    out = HERE / "api" / "generated"
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.md"):
        old.unlink()
    names = [m for m in API_MODULES if _importable(m)]
    for name in names:
        if name in REEXPORTING:
            body = (
                f"```{{eval-rst}}\n.. automodule:: {name}\n   :no-members:\n```\n\n"
                f"`{name}.__all__`, each name linked to where it is documented:\n\n"
                f"{_reexports(name)}\n"
            )
        else:
            body = f"```{{eval-rst}}\n.. automodule:: {name}\n```\n"
        (out / f"{name}.md").write_text(f"# `{name}`\n\n{body}")
    entries = "\n".join(f"{name} <generated/{name}>" for name in names)
    (out / "_toctree.md").write_text(
        f"```{{toctree}}\n:maxdepth: 1\n\n{entries}\n```\n"
    )


def setup(app):
    app.connect("builder-inited", write_api_pages)
    app.connect("autodoc-skip-member", _skip)


# --- HTML --------------------------------------------------------------------
html_theme = "furo"
html_title = "pijax"
html_static_path: list[str] = []
