"""The files shipped with mobman: robot files, Zenoh profiles, swarm files and missions.

(The functions are named ``*_dir`` and ``mission_files``: ``configs`` and ``missions`` are
the data packages themselves.)

They live at the top of the repository (``configs/``, ``missions/``) and ship in the wheel as
the packages ``agents.shipped.configs`` and ``agents.shipped.missions`` (pyproject maps the
directories), so they are found the same way in a clone and in an installed wheel: through
:mod:`importlib.resources`, never relative to the working directory or the source tree.
Missions name their robot file relatively (``../configs/robuter_ulm.yaml``), which holds in
both places and in a copy made by :func:`copy_to`.
"""

from __future__ import annotations

import shutil
from importlib.resources import files
from pathlib import Path

from agents.errors import FileError, UnknownNameError

DEFAULT_ROBOT = "robuter_ulm"


def _directory(package: str) -> Path:
    """The directory of a shipped data package (installed as files, not zipped)."""
    return Path(str(files(package)))


def configs_dir() -> Path:
    """The shipped ``configs/`` directory."""
    return _directory("agents.shipped.configs")


def missions_dir() -> Path:
    """The shipped ``missions/`` directory."""
    return _directory("agents.shipped.missions")


def _named(what: str, directory: Path, pattern: str, name: str) -> Path:
    found = {p.name.split(".")[0]: p for p in sorted(directory.glob(pattern))}
    if name not in found:
        raise UnknownNameError(what, name, sorted(found))
    return found[name]


def mission_files() -> dict[str, Path]:
    """Every shipped mission file by name (``grasp_object``: ``.../grasp_object.yaml``)."""
    return {p.stem: p for p in sorted(missions_dir().glob("*.yaml"))}


def mission(name: str) -> Path:
    """The shipped mission file ``name`` (UnknownNameError lists them)."""
    return _named("shipped mission", missions_dir(), "*.yaml", name)


def robot(name: str = DEFAULT_ROBOT) -> Path:
    """The shipped robot file ``name`` (``robuter_ulm``, ``sea_delta_amr``)."""
    return _named("shipped robot", configs_dir(), "*.yaml", name)


def zenoh_profile(name: str) -> Path:
    """The shipped Zenoh profile ``name`` (``local``, ``client``, ``router``)."""
    return _named("Zenoh profile", configs_dir() / "zenoh", "*.json5", name)


def zenoh_profiles() -> list[str]:
    """The names of the shipped Zenoh profiles."""
    return sorted(p.stem for p in (configs_dir() / "zenoh").glob("*.json5"))


def copy_to(directory: str | Path) -> list[Path]:
    """Copy the shipped missions and robot files (with their swarms and profiles) to edit.

    Writes ``directory/missions/`` and ``directory/configs/`` (the missions' relative robot
    paths hold there) and refuses to overwrite a file that exists. Returns the files written.
    """
    directory = Path(directory)
    written = []
    for source, name in ((missions_dir(), "missions"), (configs_dir(), "configs")):
        for path in sorted(source.rglob("*")):
            if path.is_dir() or path.suffix not in (".yaml", ".json5"):
                continue
            target = directory / name / path.relative_to(source)
            if target.exists():
                raise FileError(str(target), None, None, "exists: init does not overwrite files")
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(path, target)
            written.append(target)
    return written


__all__ = [
    "DEFAULT_ROBOT",
    "configs_dir",
    "copy_to",
    "mission",
    "mission_files",
    "missions_dir",
    "robot",
    "zenoh_profile",
    "zenoh_profiles",
]
