"""LMRA against the virtual robot, both as real processes over Zenoh, on simulation time."""

import math
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.robot.protocol import MoveTo
from agents.robot.streams import GroundTruth, OdometryReading, VelocityCommand
from agents.runtime import Performative
from agents.runtime.clock import SimClock
from agents.runtime.swarm import Swarm, load_swarm
from kinematics import Pose2D
from kinematics.geometry import footprint_clearance, rectangle
from tests.conftest import ROBOT
from tests.slowdown import patience

# they share what a module fixture starts: one worker runs them; long: their seconds in all
pytestmark = [pytest.mark.xdist_group("lmra_swarm"), pytest.mark.long(50)]

FIG8 = [  # obstacles between the start (0, 0) and the goal (6, 0), after Fig. 8
    {"type": "circle", "center": [2.0, 0.1], "radius": 0.35},
    {"type": "polygon", "vertices": [[3.2, -1.6], [3.8, -1.6], [3.8, -0.4], [3.2, -0.4]]},
    {"type": "circle", "center": [4.2, 1.0], "radius": 0.3},
]


@pytest.fixture(scope="module")
def swarm(tmp_path_factory):
    path = Path(tmp_path_factory.mktemp("lmra")) / "swarm.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "robot": "fig8",
                "clock": "sim",
                "agents": [
                    {
                        "name": "sim",
                        "kind": "sim",
                        "settings": {
                            "robot_config": str(ROBOT),
                            "speed": 5,
                            "dt": 0.005,
                            "world": {"obstacles": FIG8},
                        },
                    },
                    {
                        "name": "lmra",
                        "kind": "lmra",
                        "settings": {"robot_config": str(ROBOT), "bounds": [-10, -10, 10, 10]},
                    },
                ],
            }
        )
    )
    swarm = Swarm(load_swarm(path), path)
    assert swarm.start(patience(20)).alive_after is not None
    truth: list[GroundTruth] = []
    odom: list[OdometryReading] = []
    swarm.bus.subscribe("mm/fig8/sim/truth", GroundTruth, lambda key, m: truth.append(m))
    swarm.bus.subscribe("mm/fig8/lmra/odom", OdometryReading, lambda key, m: odom.append(m))
    clock = SimClock().attach(swarm.bus)
    yield swarm, truth, odom, clock
    swarm.stop()


def clearance(samples):
    obstacles = [
        o.obstacle()
        for o in __import__("agents.robot.world", fromlist=["WorldSpec"])
        .WorldSpec.model_validate({"obstacles": FIG8})
        .obstacles
    ]
    corners = rectangle((-0.5, 0.5), (-0.34, 0.34))
    return min(
        footprint_clearance(Pose2D(t.x, t.y, t.theta).transform_point(corners), obstacles)
        for t in samples
    )


def test_move_to_a_goal_6_m_away_past_obstacles(swarm):
    swarm, truth, odom, clock = swarm
    start = len(truth)
    reply = swarm.bus.ask("lmra", MoveTo(x=6.0, y=0.0, theta=0.0), timeout=patience(90.0))
    assert reply.performative == Performative.INFORM, reply.content
    assert reply.content.position_error <= 0.02 and reply.content.heading_error <= math.radians(2)
    time.sleep(0.3)
    final = truth[-1]
    assert math.hypot(final.x - 6.0, final.y) <= 0.03  # ground truth, odometry error included
    assert clearance(truth[start:]) > 0.0  # the footprint never touched an obstacle
    # odometry against ground truth with noise and slip off: at rest, same stamp
    last_odom = odom[-1]
    matching = min(truth, key=lambda t: abs(t.stamp - last_odom.stamp))
    assert math.hypot(matching.x - last_odom.x, matching.y - last_odom.y) <= 1e-3


def test_a_goal_inside_an_obstacle_fails_in_bounded_time(swarm):
    swarm, truth, odom, clock = swarm
    begun = clock.now()
    reply = swarm.bus.ask(
        "lmra", MoveTo(x=2.0, y=0.1, theta=0.0), timeout=patience(90.0)
    )  # the circle's centre
    assert reply.performative == Performative.FAILURE
    assert "blocked" in reply.content.reason or "in collision" in reply.content.reason
    assert (clock.now() - begun) * 1e-9 < 60.0


def test_watchdog_stops_the_base_when_commands_stop(swarm):
    swarm, truth, odom, clock = swarm
    deadline, last_stamp, sent = time.monotonic() + patience(10.0), 0, 0
    while time.monotonic() < deadline:  # command until the base really moves
        last_stamp = clock.now()
        swarm.bus.publish("mm/fig8/lara/cmd_vel", VelocityCommand(stamp=last_stamp, vx=0.2, wz=0.3))
        sent += 1
        time.sleep(0.01)
        if sent > 50 and truth and truth[-1].speed > 0.1:
            break
    assert truth[-1].speed > 0.1, "the base never moved"
    # the watchdog counts from the last command's stamp, on the robot's clock; a base at rest
    # says its true pose again once a second of robot and of wall time: wait for one
    deadline = time.monotonic() + patience(5.0)
    while time.monotonic() < deadline and truth[-1].stamp < last_stamp + int(0.5e9):
        time.sleep(0.05)
    after = [t for t in truth if t.stamp >= last_stamp + int(0.5e9)]
    assert after and all(t.speed < 1e-3 for t in after), [t.speed for t in after[:5]]


def test_bad_commands_move_nothing(swarm):
    swarm, truth, odom, clock = swarm
    time.sleep(0.5)
    before = truth[-1]
    raw = (
        VelocityCommand(stamp=clock.now(), vx=0.2).model_dump_json().replace("0.2", "NaN").encode()
    )
    for _ in range(20):
        swarm.bus._put("mm/fig8/lara/cmd_vel", raw)
    reply = swarm.bus.ask(
        "lmra",
        MoveTo.model_construct(
            kind="MoveTo",
            x=math.inf,
            y=0.0,
            theta=0.0,
            position_tolerance=0.02,
            heading_tolerance=0.03,
        ),
        5.0,
    )
    assert reply.performative == Performative.FAILURE
    time.sleep(0.5)
    after = truth[-1]
    assert math.hypot(after.x - before.x, after.y - before.y) < 1e-6 and np.isfinite(after.x)


def test_cancel_stops_a_move(swarm):
    from agents.robot.protocol import CancelMove

    swarm, truth, odom, clock = swarm
    pending = swarm.bus.ask_async("lmra", MoveTo(x=0.0, y=-3.0, theta=0.0), timeout=patience(60.0))
    time.sleep(1.0)
    assert (
        swarm.bus.ask("lmra", CancelMove(), timeout=patience(5.0)).performative
        == Performative.INFORM
    )
    reply = pending.result(5.0)
    assert reply.performative == Performative.FAILURE and reply.content.reason == "cancelled"
    time.sleep(1.5 / 5 + 0.5)
    assert truth[-1].speed < 1e-3


def pose_change(a, b) -> float:  # noqa: ANN001
    """[m, or rad] the larger of the distance and the turn between two truth samples."""
    return max(math.hypot(b.x - a.x, b.y - a.y), abs(math.remainder(b.theta - a.theta, math.tau)))


def free_goal(here, turn: float) -> MoveTo | None:  # noqa: ANN001
    """3 m from ``here`` at ``turn`` off its heading, if the way there is 0.9 m clear."""
    from agents.robot.world import WorldSpec

    heading = here.theta + turn
    x, y = here.x + 3 * math.cos(heading), here.y + 3 * math.sin(heading)
    way = np.column_stack([np.linspace(here.x, x, 30), np.linspace(here.y, y, 30)])
    shapes = WorldSpec.model_validate({"obstacles": FIG8}).obstacle_list()
    if (
        min(float(shape.distance_to(way).min()) for shape in shapes) < 0.9
        or max(abs(x), abs(y)) > 9
    ):
        return None
    return MoveTo(x=x, y=y, theta=heading)


def test_a_move_past_its_deadline_stops_the_base(swarm):
    """The requester's deadline passes: LMRA answers ``failure`` and the base brakes too."""
    from agents.runtime import ZenohBus

    swarm, truth, odom, clock = swarm
    timed = ZenohBus("fig8", "repl", session=swarm.bus.session, now=clock.now)  # an operator
    try:
        here = truth[-1]
        ahead = next(  # 3 m straight ahead, or the nearest free direction to it
            goal
            for turn in (0, 1, -1, 2, -2, 3, -3, 4)
            if (goal := free_goal(here, math.pi / 4 * turn)) is not None
        )
        begun = clock.now()
        pending = timed.ask_async("lmra", ahead, timeout=2.0)
        reply = pending.result(30.0)
        failed = clock.now()
        assert reply.performative == Performative.FAILURE and reply.content.error == "deadline"
        moving = [t for t in truth if begun < t.stamp < failed]
        assert any(pose_change(moving[0], t) > 0.01 for t in moving)  # it was on its way
        time.sleep(1.0)
        after = [t for t in truth if t.stamp > failed]
        rest = next(
            t.stamp for i, t in enumerate(after) if all(pose_change(t, u) < 1e-3 for u in after[i:])
        )
        assert (rest - failed) * 1e-9 <= 0.5
    finally:
        timed.close()


@pytest.mark.parametrize(
    ("goal", "why"),
    [((1e9, 1e9), "beyond max_goal_distance 30 m"), ((0.0, 12.0), "outside the known map")],
)
def test_a_goal_beyond_range_or_off_the_map_is_refused(swarm, goal, why):
    swarm, truth, odom, clock = swarm
    before = truth[-1]
    reply = swarm.bus.ask("lmra", MoveTo(x=goal[0], y=goal[1], theta=0.0), timeout=patience(5.0))
    assert reply.performative == Performative.FAILURE and why in reply.content.reason
    time.sleep(0.5)
    assert math.hypot(truth[-1].x - before.x, truth[-1].y - before.y) < 1e-6


def test_lockstep_runs_the_mission_with_no_late_loop(tmp_path):
    from agents.runtime import StatusRequest

    path = tmp_path / "lockstep.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "robot": "lock",
                "clock": "lockstep",
                "agents": [
                    {
                        "name": "sim",
                        "kind": "sim",
                        "settings": {
                            "robot_config": str(ROBOT),
                            "speed": 0,
                            "world": {"obstacles": FIG8},
                        },
                    },
                    {"name": "lmra", "kind": "lmra", "settings": {"robot_config": str(ROBOT)}},
                ],
            }
        )
    )
    swarm = Swarm(load_swarm(path), path)
    try:
        assert swarm.start(patience(20)).alive_after is not None
        begun = time.monotonic()
        reply = swarm.bus.ask("lmra", MoveTo(x=6.0, y=0.0, theta=0.0), timeout=patience(120.0))
        wall = time.monotonic() - begun
        assert reply.performative == Performative.INFORM, reply.content
        counters = swarm.bus.ask("lmra", StatusRequest(), timeout=patience(5.0)).content.counters
        assert (
            counters["late_p99_us"] <= 2000
        )  # at most one 2 ms tick late: the world waited for it
        sim_counters = swarm.bus.ask("sim", StatusRequest(), timeout=patience(5.0)).content.counters
        assert sim_counters.get("lockstep_timeouts", 0) == 0
        assert wall < patience(100)
    finally:
        swarm.stop()


def test_each_scan_is_mapped_from_where_it_was_taken_even_while_turning(swarm):
    """The laser's points on lmra/obstacles, placed by the pose they carry, lie on the obstacles.

    Paired with the newest odometry instead, a scan taken while the base turned was placed
    off by the turn times its range: a halo 0.15-0.4 m around furniture on HMRA's map.
    """
    from agents.robot.streams import ObstaclePoints
    from agents.robot.world import WorldSpec

    swarm, truth, odom, clock = swarm
    obstacles = WorldSpec.model_validate({"obstacles": FIG8}).obstacle_list()
    seen: list[ObstaclePoints] = []
    handle = swarm.bus.subscribe(
        "mm/fig8/lmra/obstacles", ObstaclePoints, lambda k, m: seen.append(m)
    )
    here = truth[-1]
    reply = swarm.bus.ask(  # a turn in place, half a turn and more, with obstacles around
        "lmra", MoveTo(x=here.x, y=here.y, theta=here.theta + 3.0), timeout=patience(60.0)
    )
    handle.close()
    assert reply.performative == Performative.INFORM, reply.content
    gaps = [
        min(float(o.distance_to(np.array([point]))[0]) for o in obstacles)
        for message in seen
        for point in Pose2D(*message.pose).transform_point(np.array(message.points).reshape(-1, 2))
    ]
    assert len(gaps) > 20, len(gaps)
    # odometry's own heading error at 2-4 m: 0.07 m measured; with the newest pose 0.31 m
    assert max(gaps) < 0.1, sorted(gaps)[-10:]
