import json

import numpy as np
import pinocchio as pin
from typer.testing import CliRunner

from agents.tools.cli import app
from tests.conftest import ROBOT, ROOT

runner = CliRunner()


def last_json(output: str) -> dict:
    return json.loads(output.strip().splitlines()[-1])


def test_fk_json_in_degrees():
    result = runner.invoke(
        app,
        [
            "arm",
            "fk",
            "-53",
            "9",
            "30",
            "30",
            "14",
            "-10",
            "--deg",
            "--json",
            "--config",
            str(ROBOT),
        ],
    )
    assert result.exit_code == 0, result.output
    out = last_json(result.output)
    assert np.allclose(out["position"], [0.37015, -0.71569, 0.02530], atol=1e-5)
    assert out["euler"]["seq"] == "ZXZ" and out["within_limits"]


def test_ik_paper_initial_pose():
    result = runner.invoke(
        app,
        [
            "arm",
            "ik",
            "0.5163",
            "-0.1085",
            "0.665",
            "--euler",
            "ZXZ",
            "-90",
            "-90",
            "-90",
            "--deg",
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    out = last_json(result.output)
    assert out["success"] and out["position_error"] < 1e-5 and out["unit"] == "deg"
    assert abs(out["q"][1] - 86.93) < 0.1


def test_ik_unreachable_exits_1():
    result = runner.invoke(app, ["arm", "ik", "3", "0", "0", "--json"])
    assert result.exit_code == 1 and last_json(result.output)["success"] is False


def test_bad_inputs_exit_2():
    result = runner.invoke(app, ["arm", "fk", "1", "2"])
    assert result.exit_code == 2 and "expected shape (6,)" in result.output
    result = runner.invoke(app, ["arm", "ik", "0", "0", "0", "--euler", "ZZX", "0", "0", "0"])
    assert result.exit_code == 2 and "not an Euler sequence" in result.output
    result = runner.invoke(
        app, ["arm", "fk", "0", "0", "0", "0", "0", "0", "--config", "missing.yaml"]
    )
    assert result.exit_code == 2 and "cannot read the file" in result.output


def test_urdf_loads(tmp_path):
    out = tmp_path / "ulm.urdf"
    result = runner.invoke(app, ["arm", "urdf", "-o", str(out)])
    assert result.exit_code == 0, result.output
    model = pin.buildModelFromXML(out.read_text())
    assert model.nq == 6
    # its collision shapes load too, and sit where the collision model has them
    geometry = pin.buildGeomFromUrdfString(model, out.read_text(), pin.GeometryType.COLLISION)
    links = [o.name.rsplit("_", 1)[0] for o in geometry.geometryObjects]  # pinocchio's names
    assert {link: links.count(link) for link in set(links)} == {
        "arm_base": 3,
        "link1": 3,
        "link2": 6,
        "link3": 3,
        "link5": 3,
        "ee": 3,
    }  # fmt: skip (a capsule: a cylinder and two spheres; fingers, palm, camera: boxes)


def test_workspace_json():
    result = runner.invoke(app, ["arm", "workspace", "--samples", "2000", "--json"])
    assert result.exit_code == 0, result.output
    out = last_json(result.output)
    assert 1.0 < out["reach"] < 1.4 and out["z_min"] < 0 < out["z_max"]


def test_a_mission_by_a_name_that_is_not_shipped_is_a_clear_error():
    result = runner.invoke(app, ["launch", "grasp_nowhere"])
    assert result.exit_code == 2
    message = " ".join(result.output.split())
    assert "unknown shipped mission 'grasp_nowhere'; known: " in message
    assert "grasp_near," in message


def test_missions_lists_the_shipped_ones_with_their_task():
    result = runner.invoke(app, ["missions", "--json"])
    assert result.exit_code == 0, result.output
    listed = {m["name"]: m["task"] for m in last_json(result.output)["missions"]}
    assert listed["grasp_object"] == "grasp" and listed["hri_pi"] == "collaborate"


def test_every_verb_group_is_on_the_command_line():
    names = {c.name for c in app.registered_commands} | {g.name for g in app.registered_groups}
    assert names >= {"launch", "missions", "init", "validate", "arm", "agent", "swarm", "router"}
    assert names >= {"schema", "log", "replay", "record", "repl", "plot"}


def test_permissions_of_a_mission_and_of_a_swarm_file():
    result = runner.invoke(app, ["permissions", "grasp_object", "--json"])
    assert result.exit_code == 0, result.output
    rows = {
        (r["receiver"], r["content"]): r["senders"] for r in last_json(result.output)["permissions"]
    }
    assert rows[("lmra", "MoveTo")] == ["hmra", "launcher", "repl", "view"]
    assert rows[("hara", "Shutdown")] == ["launcher"]
    swarm = runner.invoke(
        app, ["permissions", str(ROOT / "configs/swarms/demo.yaml"), "--markdown"]
    )
    assert (
        swarm.exit_code == 0
        and "| alice | `Relay` | alice, bob, carol, launcher, repl, view |" in swarm.output
    )
    unknown = runner.invoke(app, ["permissions", "nosuch"])
    assert unknown.exit_code == 2 and "unknown shipped mission 'nosuch'" in unknown.output
