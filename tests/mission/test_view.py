"""The robot's messages as Foxglove's: the translator shared by the log and the live view."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from agents.mission import load_mission, swarm_for
from agents.mission.view import RobotView, SceneDescription, _prism
from agents.robot.sensors import RangeSensors
from agents.robot.streams import GroundTruth, JointState, MapState, RangeScan
from agents.robot.world import PolygonSpec
from tests.conftest import ROOT


@pytest.fixture(scope="module")
def view() -> RobotView:
    mission = load_mission(ROOT / "missions" / "grasp_object.yaml")
    return RobotView(SceneDescription.of_mission(mission, swarm_for(mission)))


def test_the_scene_has_one_entity_per_obstacle_and_object_and_the_robot(view):
    truth = GroundTruth(stamp=1, x=0.0, y=0.0, theta=0.0, speed=0.0)
    messages = view.of("mm/robuter_ulm/sim/truth", truth.model_dump_json().encode())
    scene = _decoded(next(m.message for m in messages if m.topic == "/scene"))
    ids = sorted(e.id for e in scene.entities)
    assert [i for i in ids if i.startswith("obstacle/")] == [f"obstacle/{k}" for k in range(4)]
    assert "object/cube" in ids and "robot/base" in ids and "robot/fingers" in ids
    assert len([i for i in ids if i.startswith("robot/link") or i == "robot/arm_base"]) >= 5
    frames = {_decoded(m.message).child_frame_id for m in messages if m.topic == "/tf"}
    assert frames == {"base", "laser", "arm_base", "camera"}  # the fixed ones at their first stamp


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1.5, 1.5), min_size=6, max_size=6))
def test_each_link_s_primitive_is_fixed_in_its_joint_frame(view, q):
    """The links are drawn frame-locked: the next joint's origin never moves in a link frame."""
    arm = view.arm
    assert arm is not None
    zero = [np.eye(4), *arm.link_poses(np.zeros(6)), arm.fk(np.zeros(6))]
    moved = [np.eye(4), *arm.link_poses(np.asarray(q)), arm.fk(np.asarray(q))]
    for k in range(len(zero) - 1):
        at_zero = (np.linalg.inv(zero[k]) @ zero[k + 1])[:3, 3]
        at_q = (np.linalg.inv(moved[k]) @ moved[k + 1])[:3, 3]
        assert np.allclose(at_zero, at_q, atol=1e-9)


def test_the_sonar_ring_as_one_scan_puts_each_echo_where_its_ranger_sees_it(view, rng):
    sensors = RangeSensors.from_config(view.config.sensors, view.footprint)
    mounts = sensors.ultrasonic.mounts
    ranges = rng.uniform(0.1, 3.0, len(mounts))
    scan = RangeScan(stamp=5, sensor="ultrasonic", ranges=ranges.tolist())
    (message,) = view.of("mm/robuter_ulm/sim/ultrasonic", scan.model_dump_json().encode())
    laser = message.message
    assert message.topic == "/sonar"
    n = len(mounts)
    sweep = 2 * math.pi * (n - 1) / n
    decoded = _decoded(laser)
    for i, (mount, r) in enumerate(zip(mounts, ranges, strict=True)):
        angle = decoded.start_angle + i * (decoded.end_angle - decoded.start_angle) / (n - 1)
        seen = decoded.ranges[i] * np.array([math.cos(angle), math.sin(angle)])
        true = np.array([mount.x, mount.y]) + r * np.array(
            [math.cos(mount.theta), math.sin(mount.theta)]
        )
        assert np.allclose(seen, true, atol=1e-6)
    assert math.isclose(decoded.end_angle, sweep)


def _decoded(message):  # noqa: ANN001, ANN202
    from tests.foxglove_client import decode

    schema = message.get_schema()
    return decode(schema.name, schema.data, message.encode())


def test_bad_inputs_are_refused_and_counted_and_the_view_goes_on(view):
    before = view.rejected
    for payload in (b"{", b'{"kind": "GroundTruth", "stamp": 1, "x": NaN}', b"[]"):
        with pytest.raises(ValidationError):
            view.of("mm/robuter_ulm/sim/truth", payload)
    assert view.rejected == before + 3
    short = JointState(stamp=2, q=[0.0], v=[0.0])  # the wrong arm: nothing drawn
    assert view.of("mm/robuter_ulm/sim/joints", short.model_dump_json().encode()) == []
    assert view.of("mm/other_robot/sim/truth", b"{") == []  # not this robot's


def test_the_map_marks_known_obstacles_and_sensed_cells(view):
    square = PolygonSpec(vertices=[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    state = MapState(stamp=3, obstacles=[square], cells=[(3.05, 3.05)], cell=0.1)
    (message,) = view.of("mm/robuter_ulm/hmra/map", state.model_dump_json().encode())
    grid = _decoded(message.message)
    columns = grid.column_count
    cells = np.frombuffer(grid.data, np.uint8).reshape(-1, columns)
    x0, y0 = grid.pose.position.x, grid.pose.position.y

    def at(x: float, y: float) -> int:
        return int(cells[int(round((y - y0) / 0.1)), int(round((x - x0) / 0.1))])

    assert at(0.5, 0.5) == 100 and at(3.05, 3.05) == 60 and at(2.0, 2.0) == 0


@settings(max_examples=30, deadline=None)
@given(st.integers(3, 12), st.floats(0.2, 0.9))
def test_obstacle_prisms_cover_the_polygon_exactly(n, dent):
    """A star-shaped (concave) polygon: its top's triangles add up to its area."""
    angles = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    radii = np.where(np.arange(2 * n) % 2 == 0, 1.0, dent)
    vertices = [
        (float(r * np.cos(a)), float(r * np.sin(a))) for r, a in zip(radii, angles, strict=True)
    ]
    corners = np.asarray(_prism(vertices, 0.8))
    m = len(vertices)
    assert len(corners) == 3 * (2 * (m - 2) + 2 * m)
    top = corners[3 * (m - 2) : 6 * (m - 2), :2].reshape(-1, 3, 2)
    u, v = top[:, 1] - top[:, 0], top[:, 2] - top[:, 0]
    area = 0.5 * np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]).sum()
    xs, ys = np.asarray(vertices).T
    shoelace = 0.5 * abs(np.dot(xs, np.roll(ys, 1)) - np.dot(ys, np.roll(xs, 1)))
    assert math.isclose(area, shoelace, rel_tol=1e-9)


def test_the_collision_shapes_in_the_scene_lie_where_the_checks_put_them():
    """Each shape's entity, in the frame /tf gives it, is where ArmCollision places its shape."""
    from agents.control.collision_model import ArmCollision
    from kinematics.config import MobileManipulatorConfig
    from kinematics.frames import quaternion_to_matrix

    mission = load_mission(ROOT / "missions" / "grasp_object.yaml")
    view = RobotView(SceneDescription.of_mission(mission, swarm_for(mission)))
    truth = GroundTruth(stamp=1, x=0.0, y=0.0, theta=0.0, speed=0.0)
    messages = view.of("mm/robuter_ulm/sim/truth", truth.model_dump_json().encode())
    scene = _decoded(next(m.message for m in messages if m.topic == "/scene"))
    entities = {e.id: e for e in scene.entities if e.id.startswith("robot/collision/")}
    assert view.arm is not None and isinstance(view.config, MobileManipulatorConfig)
    collision = ArmCollision(view.config, view.arm)
    names = [collision.geometry.geometryObjects[i].name for i in range(len(collision.shapes))]
    assert set(entities) == {f"robot/collision/{name}" for name in names}
    world_M_base = np.eye(4)
    world_M_base[2, 3] = view.base_height
    for q in np.random.default_rng(3).uniform(view.arm.lower, view.arm.upper, (20, 6)):
        collision.check(q)  # places every shape, the base at the origin
        links = [world_M_base @ view.base_M_mount @ link for link in view.arm.link_poses(q)]
        for i, name in enumerate(names):
            e = entities[f"robot/collision/{name}"]
            frame = world_M_base if e.frame_id == "base" else links[int(e.frame_id[4:]) - 1]
            primitive = (e.cylinders or e.cubes)[0]
            p, o = primitive.pose.position, primitive.pose.orientation
            local = np.eye(4)
            local[:3, :3] = quaternion_to_matrix((o.x, o.y, o.z, o.w))
            local[:3, 3] = (p.x, p.y, p.z)
            world_M_shape = collision.geometry_data.oMg[i].homogeneous
            assert np.allclose(frame @ local, world_M_shape, atol=1e-6), name
