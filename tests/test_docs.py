"""The documentation site's wiring (issue 31), checked without building it.

The build itself (Sphinx with warnings as errors, every tutorial executed) runs
in CI after the tests (``.ci/run``); these checks keep its inputs complete: the
API reference names every public module, every tutorial is a script the build
executes, and CI runs the build command the README documents.
"""

from __future__ import annotations

import ast
import pkgutil
import re

from helpers import ROOT

import pijax

DOCS = ROOT / "docs"


def _api_modules() -> list[str]:
    """``API_MODULES`` of docs/conf.py, read without running the file."""
    tree = ast.parse((DOCS / "conf.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "API_MODULES" for t in node.targets
        ):
            return ast.literal_eval(node.value)
    raise AssertionError("docs/conf.py defines no API_MODULES")


def test_the_api_reference_names_every_public_module():
    public = {"pijax"}
    for info in pkgutil.walk_packages(pijax.__path__, "pijax."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            public.add(info.name)
    listed = _api_modules()
    assert len(listed) == len(set(listed)), "a module is listed twice"
    missing = sorted(public - set(listed))
    assert not missing, f"add to API_MODULES in docs/conf.py: {missing}"


def test_every_tutorial_is_a_jupytext_percent_script():
    tutorials = sorted(p for p in (DOCS / "tutorials").glob("*.py"))
    tutorials = [p for p in tutorials if not p.name.startswith("_")]
    assert len(tutorials) >= 3
    for path in tutorials:
        text = path.read_text()
        assert "formats: py:percent" in text.split("# ---", 2)[1], path.name
        assert re.search(r"^# %% \[markdown\]\n# # ", text, flags=re.M), path.name
        assert text.count("\n# %%") >= 2, path.name
        ast.parse(text)  # valid Python: also runnable as a plain script


def test_ci_builds_the_site_with_the_readmes_commands():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Documentation", 1)[1].split("\n## ", 1)[0]
    assert "docs/index.md" in section  # the entry page is linked
    (block,) = re.findall(r"```bash\n(.*?)\n```", section, flags=re.S)
    install, build = block.splitlines()
    assert install.endswith('pip install -e ".[docs]" -c requirements.lock')
    assert " -W " in build and "-m sphinx" in build  # warnings are errors
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert install in ci and build in ci
    assert (
        ci.index(build)
        > ci.index(install)
        > max(i for i, line in enumerate(ci) if line.endswith("python -m pytest"))
    )  # after the tests
    assert (DOCS / "index.md").exists()


def test_the_layout_page_includes_the_readmes_layout_section():
    """docs/layout.md shows the README's "Layout" section (one source): its
    include markers exist in the README, in order, inside that section, and
    the page is in the site's table of contents."""
    page = (DOCS / "layout.md").read_text()
    start, end = re.findall(r":(?:start-after|end-before): (.*)", page)
    readme = (ROOT / "README.md").read_text()
    section = readme.split("\n## Layout\n", 1)[1].split("\n## ", 1)[0]
    assert start in section and end in section
    assert section.index(start) < section.index(end)
    assert "tests/test_layout.py" in section  # says what enforces the layout
    assert re.search(r"^layout$", (DOCS / "index.md").read_text(), flags=re.M)
