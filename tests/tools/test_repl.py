"""The REPL: completion, and a scripted session against an idle swarm (real processes)."""

from __future__ import annotations

import io
import math
import signal
import subprocess
import sys
import time

from agents.runtime.bus import LocalBus, LocalHub
from agents.runtime.swarm import free_port
from agents.tools.repl import COMMANDS, Completions, Repl
from tests.conftest import ROOT
from tests.slowdown import patience


class _Repl:
    def agents(self) -> list[str]:
        return ["hara", "lara", "sa"]


def test_completion_of_commands_agents_kinds_and_fields():
    c = Completions(_Repl())  # type: ignore[arg-type]
    assert c.candidates("") == list(COMMANDS)
    assert c.candidates("se") == ["send"]
    assert c.candidates("send ") == ["hara", "lara", "sa"]
    assert c.candidates("send l") == ["lara"]
    assert "MoveArm" in c.candidates("send lara Mo")
    assert c.candidates("send lara MoveArm {")[0].startswith('{"q"') or '{"q": ' in c.candidates(
        "send lara MoveArm "
    )
    assert c.candidates("gripper ") == ["open", "close"]
    assert c.candidates("grasp 1 2 3 --e") == ["--euler"]


SCRIPT = """\
agents
send nobody Ping {}
send lara MoveArm {"q": [NaN, 0, 0, 0, 0, 0]}
send lara MoveArm {bad json
frobnicate
goto 1 2
grasp 0.4001 -0.7157 0.6653 --euler ZXZ -152 -128 -76
status sa
"""


def test_bad_numbers_and_keys_are_errors_and_the_session_goes_on():
    out = io.StringIO()
    repl = Repl(LocalBus(LocalHub(), "r", "repl"), out)
    for line in ("watch lmra/odom soon", "watch lmra//odom 0.1", "grasp 1 2 3 --size big"):
        assert repl.execute(line)
    repl.close()
    lines = out.getvalue().splitlines()
    assert lines[0] == "error: watch KEY [SECONDS]: ['soon'] are not all numbers"
    assert lines[1] == "error: 'mm/r/lmra//odom' is not a key expression (an empty chunk)"
    assert lines[2] == "error: --size S: ['big'] are not all numbers"


def test_a_scripted_session_injects_a_grasp_into_an_idle_swarm(tmp_path):
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    swarm = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "agents.tools.cli",
            "launch",
            str(ROOT / "missions" / "grasp_near.yaml"),
            "--idle",
            "--endpoint",
            endpoint,
            "--run-dir",
            str(tmp_path / "run"),
            "--no-log",
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        deadline = time.monotonic() + patience(60)
        assert swarm.stdout is not None
        seen = ""
        while "idle:" not in seen and time.monotonic() < deadline:
            seen += swarm.stdout.readline()
        assert "idle:" in seen, seen
        done = subprocess.run(
            [sys.executable, "-m", "agents.tools.cli", "repl", "--connect", endpoint],
            input=SCRIPT,
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=patience(180),
        )
    finally:
        swarm.send_signal(signal.SIGINT)
        rest, _ = swarm.communicate(timeout=patience(30))
    out = done.stdout
    assert done.returncode == 0, done.stderr
    assert "error: no agent 'nobody' alive" in out
    assert "error: MoveArm.q.0: Input should be a finite number" in out
    assert "error: malformed JSON for MoveArm" in out
    assert "error: unknown command 'frobnicate'" in out
    assert "error: goto X Y THETA: needs 3 numbers, got 2" in out
    assert "sa: Mission accomplished" in out  # the session went on after every error
    assert "accomplished" in out.split("> status sa")[1]  # and on after the mission
    assert swarm.returncode == 0
    assert "M9" in seen + rest  # the launcher showed the mission's messages


def test_a_huge_line_is_an_error_and_the_session_goes_on():
    out = io.StringIO()
    repl = Repl(LocalBus(LocalHub(), "r", "repl"), out)
    started = time.monotonic()
    assert repl.execute("goto " + "1" * 1_000_000 + " 0 0")
    assert repl.execute("frobnicate")
    repl.close()
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("error: a command of 1000009 characters; at most 65536")
    assert lines[1].startswith("error: unknown command 'frobnicate'")
    assert time.monotonic() - started < 1.0


def test_far_goals_are_refused_and_abort_from_another_repl_stops_a_drive(tmp_path):
    """drive 1e9 is refused; a drive under way stops within 0.5 s (robot time) of LMRA taking abort.

    Counted from LMRA's answer to the goto (a failure: the protective stop), not from the REPL's
    stamp on the stop: at ``--speed 5`` a loaded machine's delivery takes robot seconds (5.1 s
    seen beside another test and a busy loop), which is the bus's latency, not the braking.
    """
    from agents.robot.streams import GroundTruth
    from agents.runtime import Envelope, ZenohBus, find_credential

    endpoint = f"tcp/127.0.0.1:{free_port()}"
    command = [sys.executable, "-m", "agents.tools.cli"]
    swarm = subprocess.Popen(
        [*command, "launch", "grasp_near", "--idle", "--endpoint", endpoint, "--no-log"]
        + ["--run-dir", str(tmp_path / "run")],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    first = second = None
    try:
        assert swarm.stdout is not None
        seen, deadline = "", time.monotonic() + patience(60)
        while "idle:" not in seen and time.monotonic() < deadline:
            seen += swarm.stdout.readline()
        credential = find_credential("recorder", endpoint)
        assert credential is not None  # the launcher left its keyring for this user's tools
        watch = ZenohBus(credential.robot, "recorder", connect=[endpoint], credential=credential)
        truth: list[GroundTruth] = []
        stops: list[int] = []
        taken: list[int] = []  # LMRA's failure of the goto: stamped when it took the stop
        watch.subscribe(watch.key("sim", "truth"), GroundTruth, lambda _k, m: truth.append(m))
        watch.subscribe_raw(
            watch.inbox_of("lmra"),
            lambda _k, p: (
                stops.append(Envelope.from_json(p).stamp) if b'"ProtectiveStop"' in p else None
            ),
        )
        watch.subscribe_raw(
            watch.inbox_of("*"),
            lambda _k, p: (
                taken.append(e.stamp)
                if b"protective stop" in p and (e := Envelope.from_json(p)).sender == "lmra"
                else None
            ),
        )
        first, second = (
            subprocess.Popen(
                [*command, "repl", "--connect", endpoint],
                cwd=ROOT,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT,
                text=True,
            )
            for _ in range(2)
        )
        assert second.stdin is not None and second.stdout is not None
        second.stdin.write("agents\n")  # the second is up and sees the swarm before the goto
        second.stdin.flush()
        while "lmra" not in second.stdout.readline():
            pass
        assert first.stdin is not None
        first.stdin.write("drive 1e9 1e9 0\ndrive 3 0 0\n")
        first.stdin.flush()
        deadline = time.monotonic() + patience(60)
        while not (truth and truth[-1].speed > 0.1) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert truth and truth[-1].speed > 0.1, "the goto never got going"
        second.stdin.write("abort\n")
        second.stdin.close()
        said = second.stdout.read()
        second.wait(patience(60))
        assert "abort sent to sa, lmra, lara" in said, said
        first.stdin.close()
        assert first.stdout is not None
        out = first.stdout.read()
        first.wait(patience(60))
        time.sleep(0.5)
        watch.close()
    finally:
        for repl in (first, second):
            if repl is not None and repl.poll() is None:
                repl.kill()
        swarm.send_signal(signal.SIGINT)
        swarm.communicate(timeout=patience(30))
    assert "beyond max_goal_distance" in out
    assert "protective stop: abort from the REPL" in out  # the goto's answer
    assert stops and taken, "the stop was sent and LMRA failed the goto for it"
    # the first rest after the base's last motion stamped before the stop: the REPL's, LMRA's
    # and the world's clocks differ by up to a tick, and a base that brakes in 20 ms may be at
    # rest at a stamp before the stop's (seen: 0.14 m/s at 18.80 s, at rest at 18.82 s, the stop
    # stamped 18.8257 s; the next reading, a repeat, a keepalive later at 23.96 s)
    moved = [t.stamp for t in truth if t.stamp <= max(stops[0], taken[0]) and t.speed > 1e-6]
    assert moved, "the base was not moving when the stop came"
    rest = next(t.stamp for t in truth if t.stamp > moved[-1] and t.speed < 1e-6)
    after = [
        (t.stamp, round(t.speed, 4)) for t in truth if stops[0] - 100_000_000 < t.stamp <= rest
    ]
    assert (rest - taken[0]) * 1e-9 <= 0.5, (
        f"sent at {stops[0]}, taken at {taken[0]}, rest {rest}; the truth from 0.1 s before the "
        f"stop until the rest (stamp, speed): {after[:40]}{' ...' if len(after) > 40 else ''}"
    )


def test_pick_place_goto_and_run_are_tasks_for_sa_and_bad_ones_are_errors(tmp_path):
    """Each becomes SA's TaskMission (seen on SA's inbox); a bad one is one line, nothing sent."""
    from agents.robot.protocol import TaskMission
    from agents.runtime import Envelope

    hub = LocalHub()
    sa_bus = LocalBus(hub, "r", "sa")
    sent: list[TaskMission] = []
    sa_bus.subscribe_raw(
        sa_bus.inbox_of("sa"), lambda _k, p: sent.append(Envelope.from_json(p).content)
    )
    steps = tmp_path / "steps.yaml"
    steps.write_text("steps:\n  - {type: pick_place, object: cube, place: {on: bin}}\n")
    out = io.StringIO()
    repl = Repl(LocalBus(hub, "r", "repl"), out, timeout=0.05)
    repl.directory.alive = lambda: {"sa"}  # type: ignore[method-assign]
    for line in (
        "pick cube",
        "place on table_b",
        "place at 1 2 0.72 90",
        "place at 1 2 0.72",
        "goto 1 2 90",
        f"run {steps}",
        "place under table",
        "place at 1 2",
        "pick",
        f"run {tmp_path / 'missing.yaml'}",
    ):
        assert repl.execute(line)
    repl.close()
    assert [type(s).__name__ for t in sent for s in t.steps] == [
        "PickStep",
        "PlaceStep",
        "PlaceStep",
        "PlaceStep",
        "GotoStep",
        "PickStep",
        "PlaceStep",
    ]
    on, turned, free = sent[1].steps[0], sent[2].steps[0], sent[3].steps[0]
    assert on.on == "table_b" and not turned.turn and free.turn
    assert abs(sent[4].steps[0].theta - math.pi / 2) < 1e-9
    errors = [line for line in out.getvalue().splitlines() if line.startswith("error")]
    assert errors[-4:-1] == ["error: place on NAME | at X Y Z [YAW]"] * 2 + [
        "error: pick OBJECT: the object's name"
    ]
    assert "missing.yaml" in errors[-1]
