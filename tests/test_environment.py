"""The installed environment: the MuJoCo / MJX pair, the lock file, provenance.

Issue 28: an unpinned install paired mujoco 4.2.0 with mujoco-mjx 3.17.0,
whose ``put_model`` fails on MuJoCo 4.2's model. ``pijax.check_mujoco_versions``
refuses such a pair in one line; ``requirements.lock`` pins the tested
environment; ``pijax.provenance`` records what produced a result.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import textwrap
import tomllib
from importlib import metadata, util

import pytest
from helpers import ROOT, run_python
from packaging.requirements import Requirement
from pijax.runner import io

import pijax
from pijax import _mujoco
from pijax import provenance as prov

LOCK = ROOT / "requirements.lock"


# --- the MuJoCo / MJX pair ------------------------------------------------------


def test_installed_mujoco_and_mjx_are_one_release():
    try:
        found = pijax.check_mujoco_versions()
    except pijax.MujocoVersionError as e:
        pytest.fail(str(e))
    assert found["mujoco"] == found["mujoco-mjx"] == metadata.version("mujoco-mjx")
    assert found["mujoco"] == metadata.version("mujoco")


def _fake(monkeypatch, versions: dict):
    monkeypatch.setattr(_mujoco, "_installed_version", versions.get)


@pytest.mark.parametrize(
    "installed,named",
    [
        # issue 28's pair (MuJoCo 4 installs mujoco-core at its own version)
        (
            {"mujoco": "4.2.0", "mujoco-core": "4.2.0", "mujoco-mjx": "3.17.0"},
            ["mujoco 4.2.0", "mujoco-mjx 3.17.0", 'pip install "mujoco-mjx==4.2.0"'],
        ),
        # a patch apart is another release: MJX reads that release's mjModel
        (
            {"mujoco": "3.3.7", "mujoco-mjx": "3.3.6"},
            ["mujoco 3.3.7", "mujoco-mjx 3.3.6", 'pip install "mujoco-mjx==3.3.7"'],
        ),
        # mujoco-core of another release than the mujoco meta-package
        (
            {"mujoco": "4.2.0", "mujoco-core": "4.1.0", "mujoco-mjx": "4.2.0"},
            ["mujoco 4.2.0", "mujoco-core 4.1.0", "mujoco-mjx 4.2.0"],
        ),
        (
            {"mujoco": "4.2.0", "mujoco-core": "4.2.0"},
            [
                "mujoco-mjx is not installed",
                "mujoco 4.2.0",
                'pip install "mujoco-mjx==4.2.0"',
            ],
        ),
        (
            {"mujoco-mjx": "4.2.0"},
            [
                "mujoco is not installed",
                "mujoco-mjx 4.2.0",
                'pip install "mujoco==4.2.0"',
            ],
        ),
        ({}, ["mujoco and mujoco-mjx are not installed"]),
    ],
)
def test_a_mismatched_or_missing_pair_is_refused_in_one_line(
    monkeypatch, installed, named
):
    _fake(monkeypatch, installed)
    with pytest.raises(pijax.MujocoVersionError) as info:
        pijax.check_mujoco_versions()
    msg = str(info.value)
    assert isinstance(info.value, ValueError)  # the runner's "bad input", exit 2
    assert "\n" not in msg
    for text in named:
        assert text in msg
    assert "pip install -e . -c requirements.lock" in msg  # the lock's fix too
    with pytest.raises(pijax.MujocoVersionError):  # checked before importing MJX
        pijax.import_mjx()


def test_one_release_passes(monkeypatch):
    same = {"mujoco": "9.1.3", "mujoco-core": "9.1.3", "mujoco-mjx": "9.1.3"}
    _fake(monkeypatch, same)
    assert pijax.check_mujoco_versions() == {"mujoco": "9.1.3", "mujoco-mjx": "9.1.3"}
    _fake(monkeypatch, {"mujoco": "3.3.7", "mujoco-mjx": "3.3.7"})  # before mujoco-core
    assert pijax.check_mujoco_versions()["mujoco-mjx"] == "3.3.7"


# --- the lock file and the two commands ------------------------------------------


def _pins(text: str) -> dict[str, list[str]]:
    pins: dict[str, list[str]] = {}
    for line in text.splitlines():
        m = re.match(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==(\S+)", line)
        if m:
            pins.setdefault(m.group(1).lower(), []).append(m.group(2))
    return pins


def test_the_lock_pins_one_mujoco_release_inside_the_declared_ranges():
    pins = _pins(LOCK.read_text())
    assert pins["mujoco"] == pins["mujoco-mjx"] and len(pins["mujoco"]) == 1
    assert {"jax", "jaxlib", "numpy", "brax", "pytest"} <= set(pins)  # the whole env
    for line in LOCK.read_text().splitlines():  # a constraints file: no hashes,
        assert "--hash" not in line and not line.startswith("-e")  # no project
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    spec = {re.split(r"[<>=!~ ]", d, maxsplit=1)[0]: d for d in deps["dependencies"]}
    for name in ("mujoco", "mujoco-mjx", "jax", "numpy"):
        req = Requirement(spec[name])
        assert all(req.specifier.contains(v) for v in pins[name]), (name, pins[name])
    # the pair is declared with one range for both
    pair = [Requirement(spec[name]).specifier for name in ("mujoco", "mujoco-mjx")]
    assert pair[0] == pair[1]


def test_ci_runs_the_readmes_second_command_with_the_lock():
    readme = (ROOT / "README.md").read_text()
    section = readme.split("## Two commands", 1)[1].split("\n## ", 1)[0]
    commands = re.findall(r"```bash\n(.*?)\n```", section, flags=re.S)
    assert len(commands) == 2
    assert all("-c requirements.lock" in c for c in commands)
    assert commands[1].endswith("python -m pytest")
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert commands[1] in ci  # verbatim, one line of the script


# --- provenance ------------------------------------------------------------------


def test_provenance_names_versions_devices_and_precision():
    p = pijax.provenance.provenance()
    assert set(p) == {"versions", "devices", "precision"}
    v = p["versions"]
    for key in ("pijax", "pijax_commit", "python", *prov.LIBRARIES):
        assert isinstance(v[key], str) and v[key], key
    assert v["pijax"] == pijax.__version__
    assert v["python"] == ".".join(map(str, sys.version_info[:3]))
    assert v["jax"] == metadata.version("jax")
    assert v["mujoco-mjx"] == metadata.version("mujoco-mjx")
    d = p["devices"]
    assert d["count"] >= 1 and len(d["kinds"]) == d["count"]
    assert d["platform"] and all(isinstance(k, str) and k for k in d["kinds"])
    assert p["precision"] == "float64"  # the suite runs in x64 (conftest)
    assert pijax.provenance.provenance("float32")["precision"] == "float32"
    json.dumps(p, allow_nan=False)  # plain JSON


def test_commit_of_this_checkout_or_unknown(tmp_path, monkeypatch):
    commit, dirty = prov.source_commit()
    git = shutil.which("git")
    if git is not None and (ROOT / ".git").exists():
        head = subprocess.run(
            [git, "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True
        )
        if head.returncode == 0:
            assert commit == head.stdout.strip() and isinstance(dirty, bool)
    # a package copied out of any work tree (as from a wheel): unknown
    pkg = tmp_path / "site-packages" / "pijax"
    pkg.mkdir(parents=True)
    assert prov.source_commit(pkg) == ("unknown", None)
    # no git on the PATH: unknown, no error
    monkeypatch.setattr(prov.shutil, "which", lambda name: None)
    assert prov.source_commit(ROOT / "pijax") == ("unknown", None)


def test_with_provenance_adds_the_keys_and_keeps_the_runs_own(tmp_path):
    m = io.with_provenance({"final_cost_mean": 1.0})
    assert m["precision"] == "float64" and m["devices"]["count"] >= 1
    assert m["versions"]["mujoco"] == metadata.version("mujoco")
    kept = io.with_provenance({"precision": "float32"})  # trajopt writes its own
    assert kept["precision"] == "float32"
    assert io.with_provenance({}, precision="float32")["precision"] == "float32"
    io.write_json(tmp_path / "metrics.json", m)
    back = json.loads((tmp_path / "metrics.json").read_text())
    assert back["versions"] == m["versions"] and back["devices"] == m["devices"]


# --- a fresh process: two host devices, MJX imported quietly ---------------------

CHILD = textwrap.dedent(
    """
    import json, logging, sys
    records = []
    class Keep(logging.Handler):
        def emit(self, record):
            records.append((record.name, record.levelname, record.getMessage()))
    logging.getLogger("pijax").addHandler(Keep())
    logging.getLogger("pijax").setLevel(logging.DEBUG)
    import pijax
    mjx = pijax.import_mjx()
    from mujoco import mjx as again
    import mujoco.mjx
    p = pijax.provenance.provenance()
    with open(sys.argv[1], "w") as fh:
        json.dump({"same": mjx is again is mujoco.mjx, "records": records,
                   "provenance": p}, fh)
    """
)


@pytest.fixture(scope="module")
def child(tmp_path_factory):
    out = tmp_path_factory.mktemp("child") / "out.json"
    flags = "--xla_force_host_platform_device_count=2"
    r = run_python(
        CHILD,
        str(out),
        cwd=out.parent,
        timeout=120,
        env={"XLA_FLAGS": flags},
        unset=("JAX_ENABLE_X64",),
    )
    assert r.returncode == 0, r.stderr
    return r, json.loads(out.read_text())


def test_two_host_devices_are_recorded(child):
    _, data = child
    p = data["provenance"]
    assert p["devices"] == {"count": 2, "platform": "cpu", "kinds": ["cpu", "cpu"]}
    assert p["precision"] == "float32"  # JAX's default outside the suite


def test_mjx_imports_through_pijax_without_a_word(child):
    r, data = child
    assert r.stdout == "" and r.stderr == ""
    assert data["same"]
    if util.find_spec("warp") is None:  # MJX's notices, in the log instead
        notices = [m for _, level, m in data["records"] if "Failed to import" in m]
        assert notices and all(
            level == "DEBUG" for _, level, m in data["records"] if m in notices
        )


def test_a_plain_mjx_import_after_pijax_is_quiet(tmp_path):
    """A user's script that imports MJX itself (not through pijax.import_mjx)
    after ``import pijax``: the import hook keeps its notices off stdout."""
    code = "import pijax\nfrom mujoco import mjx\nprint('ready', mjx.__name__)\n"
    r = run_python(code, cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "ready mujoco.mjx\n" and r.stderr == ""
