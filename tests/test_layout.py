"""The three wings and the direction of their imports (README "Layout").

One import package, ``pijax``, holds three wings (``pyproject.toml``'s
``package-dir`` maps the repository's folders onto it):

- the library: ``pijax`` (folder ``pijax/``) and its tasks ``pijax.envs``
  (``envs/``), with the config files ``pijax.configs`` (``configs/``);
- the app: ``pijax.runner`` (``runner/``), where Hydra lives;
- the studies: ``pijax.experiments`` (``experiments/``), the thesis's figures.

Arrows point one way: studies -> app -> library (envs -> pijax core). These
tests read every ``.py`` file with :mod:`ast` (nothing is imported: about
3 s on a loaded 2-core machine), resolve each ``import`` statement to the
module it loads, and check:

- no circle among module-level imports (a strongly connected component of
  more than one module), printed module by module, and none closed through
  function-level imports either;
- the wing direction, module-level and function-level imports alike;
- Hydra / OmegaConf imported only by the app and the studies;
- no file in the repository imports the bare names ``envs``, ``experiments``,
  ``configs`` or ``runner`` (they are not installed as top-level names);
- no submodule imports a name defined in its own package's ``__init__``
  (the arrow back up: the ``__init__`` imports the submodules);
- every function-local import in ``pijax.envs``, ``pijax.runner`` and
  ``pijax.experiments`` says why it is not at the top of the file
  (``# lazy: <reason>``);
- pyproject's package list names every package folder.
"""

from __future__ import annotations

import ast
import pathlib
import re
import tomllib
from collections import defaultdict

ROOT = pathlib.Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PACKAGE_DIR: dict[str, str] = PYPROJECT["tool"]["setuptools"]["package-dir"]
BARE = ("envs", "experiments", "configs", "runner")
HYDRA = ("hydra", "omegaconf", "hydra_zen")
# Folders scanned for bare imports besides the packages themselves.
OTHER_FOLDERS = ("tests", "benchmarks", "docs")
# Where every function-local import says why (`# lazy: <reason>`): the
# library's tasks, the app and the studies.
LAZY_RULE_PREFIXES = ("pijax.envs", "pijax.runner", "pijax.experiments")


def _modules() -> dict[str, pathlib.Path]:
    """``{dotted module name: file}`` of every module of the installed packages.

    A folder of ``package-dir`` that is the folder of a shorter name is skipped
    there (``pijax/`` does not hold ``pijax.envs``: ``envs/`` does)."""
    out = {}
    for pkg, folder in PACKAGE_DIR.items():
        base = ROOT / folder
        for path in sorted(base.rglob("*.py")):
            rel = path.relative_to(base).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            name = ".".join([pkg, *parts])
            out.setdefault(name, path)
    return out


MODULES = _modules()


def _wing(module: str) -> str:
    for wing in ("envs", "runner", "experiments", "configs"):
        if module == f"pijax.{wing}" or module.startswith(f"pijax.{wing}."):
            return wing
    return "core"


def _is_package(module: str) -> bool:
    return MODULES[module].name == "__init__.py"


def _resolve_base(module: str, node: ast.ImportFrom) -> str:
    """The absolute module name ``from <base> import ...`` refers to."""
    if not node.level:
        return node.module or ""
    parts = module.split(".")
    if not _is_package(module):
        parts = parts[:-1]
    parts = parts[: len(parts) - node.level + 1]
    return ".".join(parts + ([node.module] if node.module else []))


def _imports(module: str, tree: ast.AST):
    """``(target, lineno, local, name)`` per imported module or name of ``module``.

    ``target``: the module the statement loads (``from pkg import sub`` is the
    submodule ``pkg.sub`` when that exists, else ``pkg`` itself, whose
    ``__init__`` defines ``name``). ``local``: inside a function."""
    found = []

    def visit(node, local):
        for child in ast.iter_child_nodes(node):
            inner = local or isinstance(
                child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda
            )
            if isinstance(child, ast.Import):
                for a in child.names:
                    found.append((a.name, child.lineno, local, None))
            elif isinstance(child, ast.ImportFrom):
                base = _resolve_base(module, child)
                for a in child.names:
                    sub = f"{base}.{a.name}"
                    if sub in MODULES:
                        found.append((sub, child.lineno, local, None))
                    else:
                        found.append((base, child.lineno, local, a.name))
            visit(child, inner)

    visit(tree, False)
    return found


def _parse(path: pathlib.Path) -> ast.AST:
    return ast.parse(path.read_text(), filename=str(path))


TREES = {m: _parse(p) for m, p in MODULES.items()}
IMPORTS = {m: _imports(m, t) for m, t in TREES.items()}


def _ours(target: str) -> str | None:
    """The module of ours ``target`` names (itself or its nearest parent)."""
    while target:
        if target in MODULES:
            return target
        target = target.rpartition(".")[0]
    return None


def _where(module: str, line: int) -> str:
    return f"{MODULES[module].relative_to(ROOT)}:{line}"


def _graph(local: bool) -> dict[str, set[str]]:
    """Module -> modules of ours it imports (function-level ones too if ``local``)."""
    g = defaultdict(set)
    for m, found in IMPORTS.items():
        for target, _, is_local, _ in found:
            t = _ours(target)
            if t is not None and t != m and (local or not is_local):
                g[m].add(t)
    return g


def _cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def strong(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(g.get(v, ())):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(MODULES):
        if v not in index:
            strong(v)
    return out


def test_the_scan_sees_every_wing():
    """The scan is not vacuous: each wing has modules and imports of ours."""
    wings = defaultdict(int)
    for m in MODULES:
        wings[_wing(m)] += 1
    assert all(wings[w] > 0 for w in ("core", "envs", "runner", "experiments"))
    g = _graph(local=True)
    assert "pijax.envs" in g["pijax.runner.run"] or any(
        _wing(t) == "envs" for t in g["pijax.runner.run"]
    )


def test_no_import_circles():
    """0 circles among module-level imports."""
    cycles = _cycles(_graph(local=False))
    g = _graph(local=False)
    lines = []
    for comp in cycles:
        lines.append("circle: " + ", ".join(comp))
        for m in comp:
            lines += [f"  {m} -> {t}" for t in sorted(g[m] & set(comp))]
    assert not cycles, "\n".join(lines)


def test_no_circles_through_function_level_imports():
    """A function-level import still closes a circle (it only defers it): none."""
    found = _cycles(_graph(local=True))
    assert not found, "circles: " + "; ".join(" <-> ".join(c) for c in found)


# Which wings each wing may import (its own included).
ALLOWED = {
    "core": {"core", "configs"},
    "envs": {"core", "envs"},
    "configs": {"core", "configs"},
    "runner": {"core", "envs", "configs", "runner"},
    "experiments": {"core", "envs", "configs", "runner", "experiments"},
}


def test_wing_direction():
    """library <- app <- studies: core imports none of the wings, envs only the
    core, the runner never the studies (function-level imports included)."""
    bad = []
    for m, found in IMPORTS.items():
        for target, line, _, _ in found:
            t = _ours(target)
            if t is not None and _wing(t) not in ALLOWED[_wing(m)]:
                bad.append(f"{_where(m, line)}: {m} ({_wing(m)}) imports {t}")
    assert not bad, "\n".join(bad)


def test_hydra_only_in_the_app_and_the_studies():
    bad = [
        f"{_where(m, line)}: {m} imports {target}"
        for m, found in IMPORTS.items()
        for target, line, _, _ in found
        if target.split(".")[0] in HYDRA and _wing(m) not in ("runner", "experiments")
    ]
    assert not bad, "\n".join(bad)


def _bare_import(node) -> str | None:
    """The bare top-level name ``node`` imports (``import envs``), else ``None``.

    Also catches ``importlib.import_module("envs.x")`` with a literal or
    f-string first argument."""
    names = []
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    elif isinstance(node, ast.ImportFrom) and not node.level:
        names = [node.module or ""]
    elif (
        isinstance(node, ast.Call)
        and getattr(node.func, "attr", getattr(node.func, "id", None))
        in ("import_module", "__import__")
        and node.args
    ):
        arg = node.args[0]
        if isinstance(arg, ast.JoinedStr) and arg.values:
            arg = arg.values[0]
        if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
            names = [arg.value]
    for n in names:
        if n.split(".")[0] in BARE:
            return n
    return None


def _all_python_files():
    files = [p for p in MODULES.values()]
    for folder in OTHER_FOLDERS:
        files += sorted((ROOT / folder).rglob("*.py"))
    return files


# A file can hold a bare import only if one of its lines matches (the files
# that do not are not parsed: this keeps the scan of ~200 files fast).
_MAYBE_BARE = re.compile(
    rf"^\s*(import\s[^\n]*\b({'|'.join(BARE)})\b|from\s+({'|'.join(BARE)})\b)"
    r"|import_module\(|__import__\(",
    re.MULTILINE,
)


def test_no_bare_top_level_imports():
    """``envs``, ``experiments``, ``configs``, ``runner`` are folders, not import
    names: every file (tests, benchmarks and docs too) imports ``pijax.<name>``."""
    bad = []
    for path in _all_python_files():
        text = path.read_text()
        if not _MAYBE_BARE.search(text):
            continue
        for node in ast.walk(ast.parse(text, filename=str(path))):
            name = _bare_import(node)
            if name:
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: {name}")
    assert not bad, "\n".join(bad)


def _attributes_of(tree: ast.AST, bound: str) -> set[str]:
    """Attributes read from the name ``bound`` (``envs.quiet_mujoco`` -> ...)."""
    return {
        n.attr
        for n in ast.walk(tree)
        if isinstance(n, ast.Attribute)
        and isinstance(n.value, ast.Name)
        and n.value.id == bound
    }


def _package_bindings(tree: ast.AST, base: str, parent: str):
    """``(lineno, bound name)`` of ``from <base> import <pkg> [as b]`` where
    ``base.pkg`` is ``parent``."""
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and not node.level:
            for a in node.names:
                if f"{node.module}.{a.name}" == parent:
                    yield node.lineno, a.asname or a.name


# Arrows back up in files that other work of issue 32 owns, to be removed there
# (a stale entry fails: delete it once the file is fixed).
PENDING_BACK_UP: set[str] = set()


# What any module object has: reading them does not use the ``__init__``'s code.
MODULE_ATTRS = {"__doc__", "__file__", "__path__", "__name__", "__spec__"}


def test_no_arrow_back_up():
    """A submodule never takes a name from its own package's ``__init__``
    (``from pijax.envs import quiet_mujoco`` in ``envs/physics.py``, or
    ``envs.quiet_mujoco()`` after ``from pijax import envs`` in
    ``envs/brax_envs.py``): the ``__init__`` imports its submodules. Taking the
    package only as a module object (its folder, for a digest) is allowed."""
    bad = {}
    for m, found in IMPORTS.items():
        if _is_package(m):
            continue
        parent = m.rpartition(".")[0]
        for target, line, _, name in found:
            if target == parent and name is not None:  # not a submodule
                bad[f"{m} imports {parent}.{name}"] = _where(m, line)
        base = parent.rpartition(".")[0]
        for line, bound in _package_bindings(TREES[m], base, parent):
            for attr in sorted(_attributes_of(TREES[m], bound)):
                if f"{parent}.{attr}" not in MODULES and attr not in MODULE_ATTRS:
                    bad[f"{m} imports {parent}.{attr}"] = _where(m, line)
    new = [
        f"{where}: {what}" for what, where in bad.items() if what not in PENDING_BACK_UP
    ]
    assert not new, "\n".join(new)
    stale = sorted(PENDING_BACK_UP - set(bad))
    assert not stale, f"fixed, remove from PENDING_BACK_UP: {stale}"


def _function_local_imports(tree: ast.AST):
    """``(lineno, end_lineno)`` of every import inside a function."""
    out = []

    def visit(node, local):
        for child in ast.iter_child_nodes(node):
            if local and isinstance(child, ast.Import | ast.ImportFrom):
                out.append((child.lineno, child.end_lineno))
            visit(
                child,
                local or isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef),
            )

    visit(tree, False)
    return out


def test_function_local_imports_say_why():
    """A function-local import in the tasks, the app or the studies avoids a
    heavy import (MuJoCo / MJX / matplotlib / Hydra / brax at start) and says
    so with a ``# lazy: <reason>`` comment on its line or the line above."""
    bad = []
    for m, tree in TREES.items():
        if not m.startswith(LAZY_RULE_PREFIXES):
            continue
        lines = MODULES[m].read_text().splitlines()
        for start, end in _function_local_imports(tree):
            near = lines[max(start - 2, 0) : end]
            if not any("# lazy:" in ln for ln in near):
                bad.append(f"{_where(m, start)}: {lines[start - 1].strip()}")
    assert not bad, "\n".join(bad)


def _sets_mujoco_gl(tree: ast.AST) -> bool:
    """``os.environ.setdefault("MUJOCO_GL", ...)`` somewhere in the module."""
    return any(
        isinstance(n, ast.Call)
        and getattr(n.func, "attr", None) == "setdefault"
        and n.args
        and isinstance(n.args[0], ast.Constant)
        and n.args[0].value == "MUJOCO_GL"
        for n in ast.walk(tree)
    )


def _loaded_by_import(module: str) -> set[str]:
    """Our modules that ``import module`` runs: its module-level imports,
    transitively, and every parent package's ``__init__`` on the way."""
    g, seen, todo = _graph(local=False), set(), [module]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        parts = m.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]
        todo += sorted(g.get(m, ()))
    return {m for m in seen if m in MODULES}


def test_studies_that_choose_mujoco_gl_import_mujoco_after_it():
    """The studies that render (``arms``, ``gap_jump``) set ``MUJOCO_GL`` in
    ``main``; MuJoCo reads it once, at its first import. So importing such a
    module must not import MuJoCo (a hoisted ``import mujoco`` anywhere in
    what it loads would make the choice come too late)."""
    setters = [m for m, t in TREES.items() if _sets_mujoco_gl(t)]
    assert setters, "no module sets MUJOCO_GL (the check would be vacuous)"
    bad = [
        f"{_where(m, line)}: {m} imports {target} (loaded by {s})"
        for s in setters
        for m in sorted(_loaded_by_import(s))
        for target, line, local, _ in IMPORTS[m]
        if not local and target.split(".")[0] == "mujoco"
    ]
    assert not bad, "\n".join(bad)


def test_pyproject_lists_every_package():
    """Every folder with an ``__init__.py`` under the mapped folders is in
    pyproject's ``packages`` (a wheel would silently leave it out)."""
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    missing = sorted(m for m in MODULES if _is_package(m) and m not in listed)
    assert not missing, f"add to pyproject's packages: {missing}"
    stale = sorted(p for p in listed if p not in MODULES or not _is_package(p))
    assert not stale, f"pyproject lists packages with no __init__.py: {stale}"
