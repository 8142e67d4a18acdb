"""Message logs: MCAP recording of a mission, reading (also cut short), replay, filters."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from agents.logs import LogMessage, Recorder, iter_log, log_info, read_log
from agents.logs.replay import Replayer
from agents.mission import load_mission
from agents.mission.run import MissionRun
from agents.mission.view import SceneDescription
from agents.robot.hri_loop import HEADING_DELAY
from agents.robot.streams import OdometryReading
from agents.runtime import Envelope, Heartbeat, Status, StatusRequest, content_class, is_inbox
from agents.runtime.bus import ZenohBus
from tests.conftest import ROOT
from tests.foxglove_client import decode
from tests.procs import hub
from tests.slowdown import SLOWDOWN, patience

# they share what a module fixture starts: one worker runs them; long: their seconds in all
pytestmark = [pytest.mark.xdist_group("recorded_mission"), pytest.mark.long(110)]


@pytest.fixture(scope="module")
def mission_log(tmp_path_factory) -> tuple[Path, object]:
    directory = tmp_path_factory.mktemp("log")
    log = directory / "near.mcap"
    mission = load_mission(ROOT / "missions" / "grasp_near.yaml")
    report = MissionRun(mission, directory / "run", log=log).run()
    assert report.outcome == "accomplished"
    return log, report


def test_a_recorded_mission_loses_nothing(mission_log):
    log, report = mission_log
    reading = read_log(log)
    assert not reading.truncated
    sent: dict[str, int] = {}
    final: dict[str, int] = {}
    for m in reading.messages:
        if m.inbox:
            sender = Envelope.from_json(m.data).sender
            sent[sender] = sent.get(sender, 0) + 1
        elif m.key.endswith("/status"):
            beat = Heartbeat.model_validate_json(m.data)
            final[beat.agent] = beat.sent  # the last one: state stopped, the final count
    agents = {"sa", "hmra", "hara", "vsa", "lmra", "lara", "sim"}
    assert agents <= set(final)
    for agent in agents:
        assert sent.get(agent, 0) == final[agent], agent  # every envelope it sent is in the log
    kinds = [json.loads(m.data)["content"]["kind"] for m in reading.messages if m.inbox]
    assert [k for k in kinds if k in ("GraspObject", "ObjectGrasped")] == [
        "GraspObject",
        "ObjectGrasped",
    ]


def test_the_log_opens_with_the_mcap_library_and_every_message_decodes(mission_log):
    log, _ = mission_log
    with open(log, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count > 1000
        count = 0
        topics: dict[str, set[str]] = {}
        for schema, channel, message in reader.iter_messages():
            if not channel.topic.startswith("mm/"):  # a Foxglove channel: decoded by its schema
                assert channel.message_encoding == "protobuf" and schema.encoding == "protobuf"
                assert schema.name.startswith("foxglove.")
                decoded = decode(schema.name, schema.data, message.data)
                topics.setdefault(channel.topic, set()).add(schema.name)
                if channel.topic == "/tf":
                    assert decoded.parent_frame_id and decoded.child_frame_id
            elif is_inbox(channel.topic):
                assert channel.message_encoding == "json"
                assert schema.name == "mobman.Envelope"
                Envelope.from_json(message.data)
            else:
                assert channel.message_encoding == "json"
                assert channel.metadata["zenoh_key"] == channel.topic
                content_class(schema.name.removeprefix("mobman.")).model_validate_json(message.data)
            assert message.publish_time > 0 and message.log_time > 0
            count += 1
    assert count == summary.statistics.message_count
    assert topics == {
        "/tf": {"foxglove.FrameTransform"},
        "/scene": {"foxglove.SceneUpdate"},
        "/laser": {"foxglove.LaserScan"},
        "/sonar": {"foxglove.LaserScan"},
        "/camera": {"foxglove.CompressedImage"},
        "/camera_info": {"foxglove.CameraCalibration"},
        "/joints": {"foxglove.JointStates"},
        "/odom": {"foxglove.PoseInFrame"},
        "/truth": {"foxglove.PoseInFrame"},
        "/mission": {"foxglove.Log"},
    }
    tf = [m for m in iter_log(log) if m.key == "/tf"]
    schema = next(s for s in read_log(log).schemas.values() if s.name == "foxglove.FrameTransform")
    frames = {decode(schema.name, schema.data, m.data).child_frame_id for m in tf}
    assert {"base", "arm_base", "link1", "link6", "ee", "camera", "laser"} <= frames
    scene = SceneDescription.from_metadata(read_log(log).metadata, str(log))
    assert scene.robot == "robuter_ulm" and [o.name for o in scene.world.objects] == ["cube"]


def test_a_log_cut_short_reads_up_to_its_last_chunk(mission_log, tmp_path):
    log, _ = mission_log
    cut = tmp_path / "cut.mcap"
    data = log.read_bytes()
    cut.write_bytes(data[: int(len(data) * 0.6)])
    whole, part = log_info(log), log_info(cut)
    assert not whole["truncated"] and part["truncated"]
    assert 0 < part["messages"] < whole["messages"]
    done = subprocess.run(
        [sys.executable, "-m", "agents.tools.cli", "log", "info", str(cut)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(60),
    )
    assert done.returncode == 0 and "ends early" in done.stdout


def test_log_echo_filters_by_kind(mission_log):
    log, _ = mission_log
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "agents.tools.cli",
            "log",
            "echo",
            str(log),
            "--kind",
            "GraspObject",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(60),
    )
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 1
    assert Envelope.from_json(lines[0]).content.kind == "GraspObject"


def synthetic_log(path: Path, n: int = 300) -> Path:
    """A log of ``n`` odometry readings, 2 ms apart, recorded off a real Zenoh session."""
    with hub("replay") as (bus, endpoint):
        other = ZenohBus("replay", "writer", connect=[endpoint])
        recorder = Recorder(bus, path).start()
        time.sleep(0.3)
        for i in range(n):
            other.publish(
                other.key("lmra", "odom"), OdometryReading(stamp=i, x=float(i), y=0, theta=0)
            )
            time.sleep(0.002)
        deadline = time.monotonic() + patience(5)
        while recorder.received < n and time.monotonic() < deadline:
            time.sleep(0.01)
        recorder.stop()
        other.close()
    return path


@pytest.mark.parametrize("rate", [10.0, 0.0])
def test_replay_delivers_every_message_in_order(tmp_path, rate):
    log = synthetic_log(tmp_path / "odom.mcap")
    assert log_info(log)["messages"] == 300
    with hub("replay") as (bus, endpoint):
        got: list[int] = []
        bus.subscribe(bus.key("lmra", "odom"), OdometryReading, lambda _k, m: got.append(m.stamp))
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "agents.tools.cli",
                "replay",
                str(log),
                "--rate",
                str(rate),
                "--connect",
                endpoint,
                "--json",
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=patience(120),
        )
        assert done.returncode == 0, done.stderr
        stats = json.loads(done.stdout.strip().splitlines()[-1])
        deadline = time.monotonic() + patience(5)
        while len(got) < 300 and time.monotonic() < deadline:
            time.sleep(0.01)
    assert stats["published"] == 300 and stats["read"] == 300
    assert got == list(range(300))


def test_a_paused_replay_steps_with_n_and_resumes_with_space_in_a_terminal(tmp_path):
    import os
    import pty

    log = synthetic_log(tmp_path / "odom.mcap", n=50)
    with hub("replay") as (bus, endpoint):
        got: list[int] = []
        bus.subscribe(bus.key("lmra", "odom"), OdometryReading, lambda _k, m: got.append(m.stamp))
        terminal, child_side = pty.openpty()
        command = [sys.executable, "-m", "agents.tools.cli", "replay", str(log), "--paused"]
        replay = subprocess.Popen(
            [*command, "--rate", "0", "--connect", endpoint, "--json"],
            cwd=ROOT,
            stdin=child_side,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )

        def wait_for(n: int, seconds: float = 20.0) -> None:
            deadline = time.monotonic() + seconds
            while len(got) < n and time.monotonic() < deadline:
                time.sleep(0.01)

        try:
            time.sleep(3.0)  # started, and holding
            assert got == []
            for _ in range(3):
                os.write(terminal, b"n")
                time.sleep(0.2)
            wait_for(3)
            time.sleep(0.3)
            assert got == [0, 1, 2]  # one message a key, then held
            os.write(terminal, b" ")
            wait_for(50)
            out, err = replay.communicate(timeout=patience(30))
        finally:
            replay.kill()
            os.close(terminal)
            os.close(child_side)
    assert replay.returncode == 0, err
    assert got == list(range(50))
    assert json.loads(out.strip().splitlines()[-1])["published"] == 50


def test_paused_without_a_terminal_is_refused_and_a_missing_log_named(tmp_path):
    log = synthetic_log(tmp_path / "odom.mcap", n=5)
    missing = subprocess.run(
        [sys.executable, "-m", "agents.tools.cli", "replay", str(tmp_path / "none.mcap")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=patience(60),
    )
    assert missing.returncode == 2 and "none.mcap" in missing.stdout
    done = subprocess.run(
        [sys.executable, "-m", "agents.tools.cli", "replay", str(log), "--paused"],
        cwd=ROOT,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=patience(60),
    )
    assert done.returncode == 2 and "needs a terminal" in done.stdout


def test_replace_leaves_out_what_the_replaced_agent_sent():
    class Bus:
        prefix = "mm/r"

    replayer = Replayer(Bus(), Path("-"), replace=("lara",))  # type: ignore[arg-type]

    def m(key: str, data: bytes = b"{}") -> LogMessage:
        return LogMessage(key, "", 0, 0, data)

    assert not replayer.wanted(m("mm/r/lara/cmd_vel"))
    assert not replayer.wanted(
        m("mm/r/hara/inbox/lara", b'{"id":"1","performative":"inform","sender":"lara"}')
    )
    assert replayer.wanted(
        m("mm/r/lara/inbox/hara", b'{"id":"1","performative":"request","sender":"hara"}')
    )
    assert replayer.wanted(m("mm/r/sim/sea"))
    assert not replayer.wanted(m("/tf"))
    filtered = Replayer(Bus(), Path("-"), keys=("mm/r/sim/**",), exclude=("mm/r/sim/camera",))  # type: ignore[arg-type]
    assert filtered.wanted(m("mm/r/sim/sea")) and not filtered.wanted(m("mm/r/sim/camera"))
    assert not filtered.wanted(m("mm/r/lmra/odom"))


def test_recording_from_a_thread_stops_cleanly(tmp_path):
    log = synthetic_log(tmp_path / "small.mcap", n=20)
    shutil.copy(log, tmp_path / "copy.mcap")
    assert read_log(tmp_path / "copy.mcap").messages[0].key == "mm/replay/lmra/odom"
    assert threading.active_count() < 50


# What a loop reports when its inputs were not the samples in turn: samples passed over to catch
# up with the clock (a loaded machine), an odometry wait that ran out. Either makes the steps
# after it depend on timing, so a run that reports one is repeated slower, never compared.
DROPPED_INPUTS = ("hri_samples_skipped", "hri_heading_waits_out")
SLOWER = (1.0, 0.5, 0.25)  # the speeds (and replay rates) tried, each half the one before


def _dropped(counters: dict[str, int], end_waits: int = 0) -> dict[str, int]:
    """The inputs a loop dropped, but for ``end_waits`` odometry waits at the log's end."""
    left = dict(
        counters, hri_heading_waits_out=counters.get("hri_heading_waits_out", 0) - end_waits
    )
    return {k: left[k] for k in DROPPED_INPUTS if left.get(k, 0) > 0}


def _record_every_sample_stepped(mission, tmp_path: Path) -> Path:
    """Record the HRI mission, slower each time its LARA reports it dropped inputs."""
    dropped: dict[str, int] = {}
    for speed in SLOWER:
        log = tmp_path / f"hri-{speed}.mcap"
        report = MissionRun(mission, tmp_path / f"run-{speed}", speed=speed, log=log).run()
        assert report.outcome == "accomplished" and report.hri["hri_errors"] == 0
        if not (dropped := _dropped(report.hri)):
            return log
    pytest.fail(f"the recorded LARA dropped inputs even at speed {SLOWER[-1]}: {dropped}")


def test_a_live_lara_against_its_recorded_peers_commands_the_same(tmp_path):
    """--replace lara on a recorded HRI run: the same SEA samples give the same twists.

    Both LARAs must have stepped on every sample in turn; a loop that reports otherwise (a
    loaded machine) is run again at half the speed, so a slow machine takes longer, not fails.
    """
    from agents.mission import swarm_for
    from agents.robot.streams import HRIState, VelocityCommand
    from agents.runtime.swarm import Swarm, SwarmSpec

    mission = load_mission(ROOT / "missions" / "hri_switched_pi.yaml")
    log = _record_every_sample_stepped(mission, tmp_path)
    recorded = {  # the steps on a sample (a stale step is stamped with the clock instead)
        cmd.stamp: (cmd.vx, cmd.vy, cmd.wz)
        for cmd in (
            VelocityCommand.model_validate_json(m.data)
            for m in iter_log(log)
            if m.key.endswith("/lara/cmd_vel")
        )
        if cmd.stamp == cmd.source_stamp
    }
    last_sample = max(
        json.loads(m.data)["stamp"] for m in iter_log(log) if m.key.endswith("/sim/sea")
    )
    last_odometry = max(
        json.loads(m.data)["stamp"] for m in iter_log(log) if m.key.endswith("/lmra/odom")
    )
    # the recorder stops between two readings: samples more than HEADING_DELAY after the log's
    # last odometry make the live loop wait, once, for an odometry the recording never had (seen:
    # 23 ms of samples past it, at every rate); those steps are not compared
    compared_until = last_odometry + HEADING_DELAY
    end_waits = 1 if last_sample > compared_until else 0
    spec = swarm_for(mission)
    live_spec = SwarmSpec.model_validate(
        {"robot": spec.robot, "clock": "sim", "agents": [spec.agent("lara").model_dump()]}
    )
    path = tmp_path / "lara.json"
    path.write_text(live_spec.model_dump_json())
    for rate in SLOWER:
        live: dict[int, tuple[float, float, float]] = {}
        live_states: dict[int, HRIState] = {}
        with Swarm(live_spec, path) as swarm:
            assert swarm.bus is not None
            swarm.bus.subscribe(
                swarm.bus.key("lara", "cmd_vel"),
                VelocityCommand,
                lambda _k, c, live=live: live.__setitem__(c.stamp, (c.vx, c.vy, c.wz)),
            )
            swarm.bus.subscribe(
                swarm.bus.key("lara", "hri"),
                HRIState,
                lambda _k, h, states=live_states: states.__setitem__(h.stamp, h),
            )
            time.sleep(0.5)
            stats = Replayer(swarm.bus, log, rate=rate / SLOWDOWN, replace=("lara",)).run()
            deadline = time.monotonic() + patience(30)  # the live loop may lag the replay
            while last_sample not in live and time.monotonic() < deadline:
                time.sleep(0.05)
            status = swarm.bus.ask("lara", StatusRequest(), 5.0).content
            assert isinstance(status, Status) and status.counters["hri_errors"] == 0
        if not (dropped := _dropped(status.counters, end_waits)):
            break
    else:
        pytest.fail(f"the live LARA dropped inputs even at rate {SLOWER[-1]}: {dropped}")
    assert stats.published + stats.skipped == stats.read
    assert last_sample in live, "the live LARA stepped on every replayed sample"
    # From the push's first step to the recording's last (the recorded LARA may have been
    # stopped with samples still queued), every recorded step has its live twin, bit for bit.
    start = min(s for s, v in recorded.items() if any(abs(x) > 1e-3 for x in v))
    steps = sorted(s for s in recorded if start <= s <= compared_until)
    assert not [s for s in steps if s not in live], "steps the live LARA did not take"
    differ = [
        s
        for s in steps
        if max(abs(a - b) for a, b in zip(recorded[s], live[s], strict=True)) > 1e-9
    ]
    if differ:  # what each loop saw at the first difference, and the recording's step before
        first = differ[0]
        states = {
            h.stamp: h
            for h in (
                HRIState.model_validate_json(m.data)
                for m in iter_log(log)
                if m.key.endswith("/lara/hri")
            )
        }
        gaps = [b - a for a, b in zip(steps, steps[1:], strict=False) if b - a != 2_000_000]
        pytest.fail(
            f"{len(differ)} steps differ from {first}: recorded {recorded[first]} live "
            f"{live[first]}; recorded {states.get(first)}; live {live_states.get(first)}; "
            f"gaps in the recording {gaps}"
        )
    assert sum(any(abs(x) > 1e-3 for x in recorded[s]) for s in steps) >= 1000  # 3 s pushed
