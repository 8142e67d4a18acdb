"""Everything shipped is validated: every config and swarm file loads with its schema."""

import pytest

from agents.errors import UnknownNameError
from agents.runtime.bus import zenoh_config
from agents.runtime.swarm import load_swarm
from kinematics import MobileManipulatorConfig, SEADeltaAMRConfig, load_yaml
from tests.conftest import ROOT
from tests.slowdown import patience

ROBOTS = {
    "robuter_ulm.yaml": MobileManipulatorConfig,
    "robuter_ulm_mecanum.yaml": MobileManipulatorConfig,
    "sea_delta_amr.yaml": SEADeltaAMRConfig,
}


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_robot_configs(name):
    load_yaml(ROOT / "configs" / name, ROBOTS[name])


def test_every_robot_config_has_a_schema():
    assert {p.name for p in (ROOT / "configs").glob("*.yaml")} == set(ROBOTS)


@pytest.mark.parametrize(
    "path", sorted((ROOT / "configs" / "swarms").glob("*.yaml")), ids=lambda p: p.name
)
def test_swarm_files(path):
    spec = load_swarm(path)
    assert spec.agents


@pytest.mark.parametrize("profile", ["local", "router", "client"])
def test_zenoh_profiles(profile):
    # local: a client of the launcher's router, so that no agent is reachable around it
    assert zenoh_config(profile).get_json("mode").strip('"') == {"local": "client"}.get(
        profile, profile
    )


def test_unknown_profile_names_the_known_ones():
    with pytest.raises(UnknownNameError, match=r"known: client, local, router"):
        zenoh_config("nope")


@pytest.mark.parametrize("path", sorted((ROOT / "missions").glob("*.yaml")), ids=lambda p: p.name)
def test_mission_files(path):
    from agents.mission import load_mission, swarm_for

    mission = load_mission(path)
    assert swarm_for(mission).agents


def test_mobman_validate_checks_every_shipped_file():
    import subprocess
    import sys

    files = [
        str(p) for d in ("configs", "configs/swarms", "missions") for p in (ROOT / d).glob("*.yaml")
    ]
    done = subprocess.run(
        [sys.executable, "-m", "agents.tools.cli", "validate", *files],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=patience(120),
    )
    assert done.returncode == 0, done.stdout
    assert done.stdout.count("ok") == len(files)
