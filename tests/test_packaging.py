"""mobman installs as a wheel and runs from anywhere: shipped files through importlib.resources.

The wheel is built from a copy of the sources and installed into a fresh virtual environment;
its dependencies are borrowed from the test's own environment through a ``.pth`` file (not
the editable install's finder there, which would reach back into the source tree), so that
the test needs no download. Then ``mobman`` runs a shipped mission by name from an empty
directory, with no source tree in reach.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import venv
from pathlib import Path

import pytest

from agents import shipped
from agents.errors import FileError, MissionFileError, UnknownNameError
from agents.mission import find_mission, load_mission
from tests.conftest import ROOT
from tests.slowdown import patience

# they share what a module fixture builds: one worker runs them; long: their seconds in all
pytestmark = [pytest.mark.xdist_group("installed_wheel"), pytest.mark.long(30)]

SOURCES = ("pyproject.toml", "README.md", "agents", "kinematics", "configs", "missions")


def test_the_package_list_names_every_package_of_the_tree():
    listed = set(
        tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    found = {
        ".".join(path.parent.relative_to(ROOT).parts)
        for top in ("agents", "kinematics")
        for path in (ROOT / top).rglob("__init__.py")
    }
    assert found - listed == set(), "add these to [tool.setuptools] packages in pyproject.toml"
    assert listed - found == {"agents.shipped.configs", "agents.shipped.missions"}


def test_shipped_files_by_name():
    assert {"grasp_object", "grasp_near", "hri_pi"} <= set(shipped.mission_files())
    assert shipped.mission("grasp_near").name == "grasp_near.yaml"
    assert shipped.robot().name == "robuter_ulm.yaml"
    assert shipped.zenoh_profiles() == ["client", "local", "router"]
    with pytest.raises(
        UnknownNameError, match="unknown shipped mission 'nope'; known: .*grasp_near"
    ):
        shipped.mission("nope")
    assert find_mission("grasp_near") == shipped.mission("grasp_near")
    assert load_mission(find_mission("grasp_near")).file.name == "grasp_near"
    with pytest.raises(MissionFileError, match="no such file, and unknown shipped mission"):
        find_mission("nope")


def test_init_copies_missions_that_run_from_their_copy(tmp_path):
    written = shipped.copy_to(tmp_path)
    assert tmp_path / "configs" / "zenoh" / "local.json5" in written
    copy = load_mission(tmp_path / "missions" / "grasp_object.yaml")
    assert copy.robot_path == (tmp_path / "configs" / "robuter_ulm.yaml").resolve()
    with pytest.raises(FileError, match="exists: init does not overwrite files"):
        shipped.copy_to(tmp_path)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A fresh virtual environment with mobman's wheel in it; its bin/ directory."""
    base = tmp_path_factory.mktemp("wheel")
    source = base / "src"
    source.mkdir()
    for name in SOURCES:
        origin = ROOT / name
        if origin.is_dir():
            shutil.copytree(origin, source / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(origin, source / name)
    dist = base / "dist"
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "-q"]
    subprocess.run(
        [*pip, "wheel", "--no-deps", "--no-build-isolation", "-w", str(dist), str(source)],
        check=True,
        capture_output=True,
        timeout=patience(300),
    )
    (wheel,) = dist.glob("mobman-*.whl")
    env = base / "env"
    venv.EnvBuilder(with_pip=False).create(env)
    python = env / "bin" / "python"
    subprocess.run(
        [*pip, "--python", str(python), "install", "--no-deps", "--no-index", str(wheel)],
        check=True,
        capture_output=True,
        timeout=patience(300),
    )
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    (Path(purelib) / "00-mobman-deps.pth").write_text(_dependencies_pth())
    return env / "bin", base


def _dependencies_pth() -> str:
    """A .pth that puts this environment's packages behind the fresh one's (not mobman's own).

    The path first, then the other packages' own .pth lines (cmeel's for Pinocchio), all but
    the editable install's finder, which would reach back into the source tree.
    """
    deps = Path(sysconfig.get_paths()["purelib"])
    lines = [str(deps)]
    for pth in sorted(deps.glob("*.pth")):
        if "mobman" not in pth.name:
            lines += pth.read_text().splitlines()
    return "\n".join(lines) + "\n"


def run_installed(installed, *args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """``mobman ARGS`` of the fresh environment, from an empty directory, no source in reach."""
    bin_dir, base = installed
    empty = base / "empty"
    empty.mkdir(exist_ok=True)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    return subprocess.run(
        [str(bin_dir / "mobman"), *args],
        cwd=empty,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_the_wheel_holds_the_shipped_files_and_the_entry_points(installed):
    bin_dir, _ = installed
    done = subprocess.run(
        [
            str(bin_dir / "python"),
            "-c",
            "import agents, agents.runtime.registry as r; from agents import shipped;"
            "print(agents.__file__); print(shipped.configs_dir()); print(sorted(r.kinds()))",
        ],
        capture_output=True,
        text=True,
        check=True,
        cwd="/",
    )
    module, configs, kinds = done.stdout.splitlines()
    assert module.startswith(str(bin_dir.parent)) and configs.startswith(str(bin_dir.parent))
    assert kinds == str(
        sorted(["echo", "hara", "hmra", "idle", "lara", "lmra", "sa", "sim", "vsa"])
    )


def test_mobman_runs_a_shipped_mission_by_name_from_an_empty_directory(installed):
    listing = run_installed(installed, "missions", "--json")
    assert listing.returncode == 0, listing.stderr
    assert "grasp_near" in {
        m["name"] for m in json.loads(listing.stdout.splitlines()[-1])["missions"]
    }
    fk = run_installed(installed, "arm", "fk", "0", "0", "0", "0", "0", "0", "--json")
    assert fk.returncode == 0 and json.loads(fk.stdout.splitlines()[-1])["within_limits"], fk.stderr
    done = run_installed(installed, "launch", "grasp_near", "--json")
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["outcome"] == "accomplished" and report["object_grasped"]


def test_mobman_init_writes_files_that_validate(installed):
    _, base = installed
    done = run_installed(installed, "init", str(base / "mine"))
    assert done.returncode == 0, done.stderr
    files = sorted(str(p) for p in (base / "mine").rglob("*.yaml"))
    checked = run_installed(installed, "validate", *files)
    assert checked.returncode == 0, checked.stdout
    assert checked.stdout.count("ok") == len(files)
    again = run_installed(installed, "init", str(base / "mine"))
    assert again.returncode == 2 and "does not overwrite" in again.stdout
