"""The vision pipeline and the VSA: segmentation, 3D location within 1 cm, clear failures."""

from __future__ import annotations

import base64
import threading
import time

import cv2
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from agents.control.vision import (
    PinholeCamera,
    VisionError,
    binarise,
    decode_png,
    intersect_plane,
    locate_box,
    nearest_blob,
    segment,
)
from agents.robot.protocol import LocateObject, ObjectLocated
from agents.robot.streams import CameraImage, JointState, OdometryReading
from agents.robot.vsa import VSA
from agents.robot.world import ObjectSpec
from agents.runtime.bus import LocalBus, LocalHub
from agents.virtual.camera import CameraRenderer
from kinematics import MobileManipulator, Pose2D, euler_to_matrix
from kinematics.config import load_yaml
from kinematics.frames import homogeneous
from tests.conftest import ROBOT
from tests.slowdown import patience

TARGET = euler_to_matrix("ZXZ", [-152, -128, -76], degrees=True)  # the paper's gripper pose


@pytest.fixture(scope="module")
def scene():
    """The robot, its camera, and a pre-grasp pose looking at a cube from the paper's side."""
    from kinematics.config import MobileManipulatorConfig

    config = load_yaml(ROBOT, MobileManipulatorConfig)
    robot = MobileManipulator.from_schema(config)
    camera = PinholeCamera.from_config(config.camera)
    return robot, camera, config.camera.mount.homogeneous()


def camera_pose(scene, base: Pose2D, target: np.ndarray, back: float = 0.10) -> tuple:
    robot, _camera, ee_M_camera = scene
    pre = target.copy()
    pre[:3, 3] -= back * target[:3, 2]
    reach = robot.reachable(target, base)
    ik = robot.reachable(pre, base, reach.q)
    assert ik.success
    return robot.ee_pose(base, ik.q) @ ee_M_camera, ik.q


def image_of(camera, worldMcamera, objects, seed=0):  # noqa: N803
    return CameraRenderer(camera, seed=seed).render(worldMcamera, objects)


@settings(max_examples=25, deadline=None)
@given(
    dx=st.floats(-0.06, 0.06),
    dy=st.floats(-0.06, 0.06),
    yaw=st.floats(-45, 45),
    seed=st.integers(0, 1000),
)
def test_located_within_1_cm_of_the_truth(scene, dx, dy, yaw, seed):
    robot, camera, _ = scene
    guess = np.array([0.4001, -0.7157, 0.6653])  # the paper's Q from the origin
    worldMcamera, _q = camera_pose(scene, Pose2D(), homogeneous(TARGET, guess))
    truth = guess + (dx, dy, 0.0)
    cube = ObjectSpec(
        name="cube",
        position=tuple(truth),
        size=(0.04, 0.04, 0.04),
        euler={"seq": "ZYX", "deg": (yaw, 0, 0)},
    )
    image = image_of(camera, worldMcamera, [cube], seed)
    blob = nearest_blob(segment(binarise(image)), camera.project(worldMcamera, guess[None])[0])
    x, y, w, h = blob.bbox
    if x <= 0 or y <= 0 or x + w >= camera.width or y + h >= camera.height:
        with pytest.raises(VisionError, match="border"):
            locate_box(blob, camera, worldMcamera, guess[2], np.array(cube.size), np.eye(3))
        assume(False)  # cut by the border: refused, not located wrongly
    found = locate_box(
        blob, camera, worldMcamera, guess[2], np.array(cube.size), cube.pose()[:3, :3]
    )
    error = np.linalg.norm(found.position - truth)
    assert error < 0.01, error
    assert 0 < found.uncertainty < 0.01
    naive = intersect_plane(
        worldMcamera[:3, 3], camera.ray(worldMcamera, np.array(blob.centroid)), guess[2]
    )
    # never meaningfully worse than the plain back-projection: 0.5 mm is the noise of a
    # 0.5 px centroid here (a fresh clone's hypothesis found a case 0.25 mm worse)
    assert error <= np.linalg.norm(naive - truth) + 5e-4


def test_segmentation_separates_two_objects_and_picks_the_predicted_one(scene):
    robot, camera, _ = scene
    guess = np.array([0.4001, -0.7157, 0.6653])
    worldMcamera, _ = camera_pose(scene, Pose2D(), homogeneous(TARGET, guess))
    a = ObjectSpec(name="a", position=tuple(guess), size=(0.04, 0.04, 0.04))
    b = ObjectSpec(
        name="b",
        position=tuple(guess + (0.06, 0.06, 0.0)),
        size=(0.04, 0.04, 0.04),
        color=(40, 200, 60),
    )
    blobs = segment(binarise(image_of(camera, worldMcamera, [a, b])))
    assert len(blobs) == 2
    for spec in (a, b):
        predicted = camera.project(worldMcamera, np.array([spec.position]))[0]
        blob = nearest_blob(blobs, predicted)
        found = locate_box(
            blob, camera, worldMcamera, spec.position[2], np.array(spec.size), np.eye(3)
        )
        assert np.linalg.norm(found.position - spec.position) < 0.01


def test_an_empty_frame_is_a_clear_error(scene):
    robot, camera, _ = scene
    worldMcamera, _ = camera_pose(scene, Pose2D(), homogeneous(TARGET, (0.4001, -0.7157, 0.6653)))
    blobs = segment(binarise(image_of(camera, worldMcamera, [])))
    assert blobs == []
    with pytest.raises(VisionError, match="no object"):
        nearest_blob(blobs, None)


def test_bad_images_and_rays_are_clear_errors():
    with pytest.raises(VisionError, match="base64"):
        decode_png("not base64 !!")
    with pytest.raises(VisionError, match="PNG"):
        decode_png(base64.b64encode(b"hello").decode())
    with pytest.raises(VisionError, match="parallel"):
        intersect_plane(np.zeros(3), np.array([1.0, 0, 0]), 1.0)
    with pytest.raises(VisionError, match="behind"):
        intersect_plane(np.zeros(3), np.array([0, 0, 1.0]), -1.0)


def test_png_round_trip():
    image = np.zeros((8, 10, 3), np.uint8)
    image[2:4, 3:6] = (200, 10, 30)
    ok, png = cv2.imencode(".png", image[..., ::-1])
    assert ok
    assert (decode_png(base64.b64encode(png.tobytes()).decode()) == image).all()


def test_vsa_agent_locates_the_cube_from_odometry_and_joints(scene):
    """The agent on an in-memory bus: its camera pose comes from odometry and joints."""
    robot, camera, _ = scene
    base = Pose2D(0.3, -0.2, 0.4)
    guess = base.homogeneous(0.0) @ homogeneous(None, (0.4001, -0.7157, 0.6653))
    target = homogeneous(base.homogeneous(0.0)[:3, :3] @ TARGET, guess[:3, 3])
    worldMcamera, q = camera_pose(scene, base, target)
    truth = target[:3, 3] + (0.03, -0.02, 0.0)
    cube = ObjectSpec(name="cube", position=tuple(truth), size=(0.04, 0.04, 0.04))
    ok, png = cv2.imencode(".png", image_of(camera, worldMcamera, [cube])[..., ::-1])

    hub = LocalHub()
    vsa = VSA("vsa", "r", {"robot_config": str(ROBOT)})
    vsa.setup(LocalBus(hub, "r", "vsa", now=vsa.clock.now))
    tester = LocalBus(hub, "r", "hara")
    stop = threading.Event()
    thread = threading.Thread(target=vsa.run, args=(stop,), daemon=True)
    thread.start()
    try:
        tester.publish(
            tester.key("lmra", "odom"),
            OdometryReading(stamp=0, x=base.x, y=base.y, theta=base.theta),
        )
        tester.publish(tester.key("lara", "joints"), JointState(stamp=0, q=q.tolist(), v=[0.0] * 6))
        future = tester.ask_async(
            "vsa",
            LocateObject(object="cube", prior=tuple(target[:3, 3]), size=cube.size),
            5.0,
        )
        time.sleep(0.05)  # the request is in
        frame = CameraImage(
            stamp=vsa.clock.now(),
            width=camera.width,
            height=camera.height,
            png_base64=base64.b64encode(png.tobytes()).decode(),
            world_M_camera=np.eye(4).ravel().tolist(),  # the truth is not what the VSA uses
            fx=camera.fx,
            fy=camera.fy,
            cx=camera.cx,
            cy=camera.cy,
        )
        tester.publish(tester.key("sim", "camera"), frame)
        reply = future.result(timeout=patience(5.0))
    finally:
        stop.set()
        thread.join(2.0)
        vsa.shutdown()
    assert isinstance(reply.content, ObjectLocated)
    assert np.linalg.norm(np.array(reply.content.position) - truth) < 0.01
