"""The live Foxglove view, on real processes: a WebSocket client as Foxglove is one.

``launch --idle --view`` on a mission with obstacles: the client subscribes to /tf, /scene,
/laser and /camera, decodes each message with the schema the server advertised, and checks
the frames, one entity per obstacle and object, an image of the camera's size; then a
``grasp`` service call ends in the cube grasped, a refused call answers with the error, and
every call lands in the log. Then the rendezvous: ``record`` and ``replay`` with nothing
else running; and ``replay --view`` of that log.
"""

from __future__ import annotations

import asyncio
import json
import math
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

import agents.robot.protocol  # noqa: F401 - the kinds the log's envelopes carry
from agents.logs import iter_log, read_log
from agents.runtime import Envelope, free_port
from agents.tools.view_access import PARAMETER
from tests.conftest import ROOT
from tests.foxglove_client import ViewClient
from tests.slowdown import patience

CLI = [sys.executable, "-m", "agents.tools.cli"]


def _mission_with_obstacles(tmp_path: Path) -> tuple[Path, int]:
    """grasp_near (its table) with three obstacles out of the way (a post, a wall, a box)."""
    data = yaml.safe_load((ROOT / "missions" / "grasp_near.yaml").read_text())
    data["robot"] = str(ROOT / "configs" / "robuter_ulm.yaml")
    data["world"]["obstacles"] += [
        {"type": "circle", "center": [-2.0, 2.0], "radius": 0.2},
        {"type": "polygon", "vertices": [[3, -2], [3.2, -2], [3.2, 2], [3, 2]]},
        {"type": "polygon", "vertices": [[-3, -3], [-2, -3], [-2.5, -2.6], [-2, -2], [-3, -2]]},
    ]
    path = tmp_path / "near_obstacles.yaml"
    path.write_text(yaml.safe_dump(data))
    return path, 4


def _serving(process: subprocess.Popen[str], timeout: float = 90) -> tuple[int, str]:
    """The view's port, once the launcher says it serves (and the output up to there)."""
    assert process.stdout is not None
    seen = ""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = process.stdout.readline()
        seen += line
        found = re.search(r"view: ws://127\.0\.0\.1:(\d+)", line)
        if found:
            return int(found.group(1)), seen
        if not line and process.poll() is not None:
            break
    raise AssertionError(f"the view did not start: {seen}")


def _base(client: ViewClient) -> list[tuple[float, float]]:
    """Where the view drew the base, each time (world -> base)."""
    return [
        (m.translation.x, m.translation.y)
        for m in client.messages["/tf"]
        if (m.parent_frame_id, m.child_frame_id) == ("world", "base")
    ]


async def _without_the_key(port: int, key: str) -> ViewClient:
    """A bare client that does not have the key: goto, grasp, a guess, a wrong login."""
    client = ViewClient(port)
    await client.connect()
    await client.pump(1.5)
    await client.subscribe("/tf")
    await client.call("goto", {"x": 2, "y": 0, "theta": 0}, 1)
    await client.call("grasp", {"object": "cube"}, 2)
    await client.call("goto", {"x": 2, "y": 0, "theta": 0, "key": key[:-1] + "x"}, 3)
    await client.set_parameters({PARAMETER: "guess"}, "login")
    await client.call("goto", {"x": 2, "y": 0, "theta": 0}, 4)
    await client.pump(4.0)  # a goto at speed 1 would have moved the base by now
    await client.close()
    return client


async def _session(port: int, key: str) -> ViewClient:
    client = ViewClient(port)
    await client.connect()
    await client.pump(1.5)
    await client.subscribe("/tf", "/scene", "/laser", "/camera", "/camera_info")
    await client.pump(2.5)
    await client.call("status", {"key": key}, 1)  # the key in the request
    await client.set_parameters({PARAMETER: key}, "login")  # or once for the connection
    await client.pump(0.5)
    await client.call("grasp", {"object": "sphere"}, 2)  # no such object: refused
    await client.call("goto", {"x": "far"}, 3)  # invalid: refused
    await client.call("grasp", {"object": "cube"}, 4)
    deadline = time.monotonic() + patience(120)
    while time.monotonic() < deadline:
        if any(call == 4 for call, _ in client.messages["(service reply)"]):
            break
        await client.pump(0.5)
    await client.close()
    return client


async def _after_a_login(port: int) -> ViewClient:
    """A new connection, after one that logged in has gone: not logged in itself."""
    client = ViewClient(port)
    await client.connect()
    await client.pump(1.0)
    await client.call("status", {}, 1)
    await client.pump(1.0)
    await client.close()
    return client


def test_launch_view_shows_the_scene_and_a_grasp_from_the_view_grasps_the_cube(tmp_path):
    mission, obstacles = _mission_with_obstacles(tmp_path)
    log = tmp_path / "run" / "view.mcap"
    launch = subprocess.Popen(
        [
            *CLI,
            "launch",
            str(mission),
            "--idle",
            "--view-commands",
            "--port",
            "0",
            "--endpoint",
            f"tcp/127.0.0.1:{free_port()}",
            "--run-dir",
            str(tmp_path / "run"),
            "--log",
            str(log),
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        port, said = _serving(launch)
        key = re.search(r"view key: (\S+) \(in (\S+);", said)
        assert key is not None, said
        key_file = Path(key.group(2))
        assert key_file.read_text().strip() == key.group(1)
        assert key_file.stat().st_mode & 0o777 == 0o600
        stranger = asyncio.run(_without_the_key(port, key.group(1)))
        client = asyncio.run(_session(port, key.group(1)))
        later = asyncio.run(_after_a_login(port))
    finally:
        launch.send_signal(signal.SIGINT)
        rest, _ = launch.communicate(timeout=patience(60))
    assert launch.returncode == 0, rest
    assert not key_file.exists()  # gone with the view

    # without the key: every call refused, the base never moved, nothing reached an agent
    refused = {f["callId"]: f["message"] for f in stranger.messages["(service failure)"]}
    assert sorted(refused) == [1, 2, 3, 4] and not stranger.messages["(service reply)"]
    assert all("not authorized" in message for message in refused.values())
    assert stranger.messages["(parameters)"][-1]["parameters"][0]["value"] == ""  # no login
    poses = _base(stranger)
    assert len(poses) >= 3 and max(math.dist(poses[0], p) for p in poses) < 1e-3  # ~1 Hz at rest
    assert "not authorized" in later.messages["(service failure)"][0]["message"]

    assert {"grasp", "goto", "abort", "status"} <= set(client.services)
    frames = {(m.parent_frame_id, m.child_frame_id) for m in client.messages["/tf"]}
    expected = {("world", "base"), ("base", "arm_base"), ("base", "laser"), ("arm_base", "ee")}
    expected |= {("arm_base", f"link{k}") for k in range(1, 7)} | {("ee", "camera")}
    assert expected <= frames
    entities = {e.id for update in client.messages["/scene"] for e in update.entities}
    assert {f"obstacle/{i}" for i in range(obstacles)} | {"object/cube"} <= entities
    assert len([e for e in entities if e.startswith(("obstacle/", "object/"))]) == obstacles + 1
    image = client.messages["/camera"][-1]
    assert image.format == "png" and image.frame_id == "camera"
    pixels = cv2.imdecode(np.frombuffer(image.data, np.uint8), cv2.IMREAD_COLOR)
    assert pixels.shape == (240, 320, 3)  # the robot file's camera: 320 x 240
    assert client.messages["/camera_info"][-1].K[0] > 0
    laser = client.messages["/laser"][-1]
    assert len(laser.ranges) == 181 and laser.frame_id == "laser"

    replies = dict(client.messages["(service reply)"])
    assert set(replies[1]["agents"]) >= {"sa", "hara", "lmra", "lara", "sim"}
    assert replies[4]["kind"] == "MissionAccomplished" and replies[4]["object"] == "cube"
    failures = {f["callId"]: f["message"] for f in client.messages["(service failure)"]}
    assert "no object 'sphere' in the scene; known: cube" in failures[2]
    assert "GotoRequest.x" in failures[3]

    sent = [Envelope.from_json(m.data) for m in iter_log(log) if m.key.endswith("/inbox/view")]
    assert [e.content.kind for e in sent] == ["GraspMission"]  # the view's call, in the log
    reading = read_log(log)
    held = [m for m in reading.messages if m.key.endswith("sim/gripper")]
    assert held and '"held":"cube"' in held[-1].data.decode()


@pytest.mark.long(20)
def test_record_then_replay_with_nothing_running_loses_nothing_and_replay_shows_it(tmp_path):
    log = tmp_path / "near.mcap"
    subprocess.run(
        [*CLI, "launch", "grasp_near", "--log", str(log), "--run-dir", str(tmp_path / "r")],
        cwd=ROOT,
        capture_output=True,
        timeout=patience(240),
        check=True,
    )
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    out = tmp_path / "again.mcap"
    record = subprocess.Popen(
        [*CLI, "record", "--out", str(out), "--robot", "robuter_ulm", "--connect", endpoint],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    time.sleep(3.0)  # the recorder listens: it is the rendezvous
    replay = subprocess.run(
        [*CLI, "replay", str(log), "--rate", "0", "--connect", endpoint, "--json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(120),
    )
    time.sleep(1.0)
    record.send_signal(signal.SIGINT)
    said, _ = record.communicate(timeout=patience(30))
    assert replay.returncode == 0, replay.stdout + replay.stderr
    published = int(re.search(r'"published": (\d+)', replay.stdout).group(1))  # type: ignore[union-attr]
    recorded = sum(1 for m in iter_log(out) if m.key.startswith("mm/"))
    # ~440 messages: a robot that stands still repeats its readings once a second, not 50 times
    assert published > 300 and recorded == published, said

    # the same log, replayed with a view of its own (its scene from the log; no services)
    replay_view = subprocess.Popen(
        [*CLI, "replay", str(log), "--view", "--port", "0", "--loop"]
        + ["--connect", f"tcp/127.0.0.1:{free_port()}"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        port, _ = _serving(replay_view)

        async def watch() -> ViewClient:
            client = ViewClient(port)
            await client.connect()
            await client.pump(1.5)
            await client.subscribe("/tf", "/scene")
            await client.pump(3.0)
            await client.close()
            return client

        client = asyncio.run(watch())
    finally:
        replay_view.send_signal(signal.SIGINT)
        replay_view.communicate(timeout=patience(30))
    assert not client.services  # a log drives nothing
    assert {m.child_frame_id for m in client.messages["/tf"]} >= {"base", "link1", "ee"}
    assert "object/cube" in {e.id for u in client.messages["/scene"] for e in u.entities}


def test_the_shipped_foxglove_layout_is_the_one_the_code_writes(tmp_path):
    from agents.tools.view import layout

    shipped = json.loads((ROOT / "docs" / "foxglove_layout.json").read_text())
    assert shipped == json.loads(layout())
    panels = json.dumps(shipped)
    for panel in ("ThreeDee", "Image", "Plot", "RawMessages", "Log", "ServiceCall"):
        assert f'"panelType": "{panel}"' in panels.replace('":"', '": "'), panel
