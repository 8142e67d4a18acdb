"""VSA, the Vision System Agent: camera frames to the 2D and 3D coordinates of an object.

On :class:`LocateObject` it asks the camera for a frame (a :class:`CameraTrigger`: a still
camera says its frame only now and then) and takes the first one stamped after the request
(the arm is at rest by then), and runs :mod:`agents.control.vision`: filter, binarise, segment, the
blob nearest the object's predicted image, its centroid and box, and the object's centre in
the world. The
camera's pose is the robot's own estimate, worldMbase (LMRA's odometry) . baseMarm .
armMee (LARA's joints) . eeMcamera (the robot file), not the simulator's truth, so an
odometry error cancels when HARA turns the answer back into the arm's frame.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from pydantic import Field

from agents.control.vision import (
    PinholeCamera,
    binarise,
    decode_png,
    locate_box,
    nearest_blob,
    segment,
)
from agents.errors import VisionError
from agents.runtime import Agent, Envelope
from kinematics import MobileManipulator, Pose2D
from kinematics.config import MobileManipulatorConfig, load_yaml
from kinematics.frames import quaternion_to_matrix

from .protocol import LocateObject, ObjectLocated
from .robot_state import RobotState
from .settings import RobotSettings
from .streams import CameraImage, CameraTrigger, vector3


class _Query(NamedTuple):
    """A LocateObject waiting for a frame."""

    request: Envelope
    query: LocateObject
    received: int  # [ns] on the agent's clock


class VSA(Agent):
    """The vision agent.

    Settings: ``robot_config``; ``driver`` (the camera's stream prefix, ``sim``);
    ``min_area`` [px] (20) of a blob; ``pixel_sigma`` [px] (0.5) of a centroid.
    """

    kind = "vsa"
    accepts = {LocateObject: ("hara",)}

    class Settings(RobotSettings):
        """VSA's settings."""

        driver: str = "sim"
        min_area: int = Field(default=20, gt=0, description="[px]")
        pixel_sigma: float = Field(default=0.5, gt=0, description="[px]")

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure only."""
        super().__init__(*args, **kwargs)
        self.pending: list[_Query] = []  # answered with the first frame after each

    def on_setup(self) -> None:
        """Load the robot and camera; follow the camera, odometry and joints."""
        config = load_yaml(self.config.robot_config, MobileManipulatorConfig)
        self.manipulator = MobileManipulator.from_schema(config)
        self.camera = PinholeCamera.from_config(config.camera)
        self.ee_M_camera = config.camera.mount.homogeneous()
        perception = self.perception
        perception.follow(self.bus.key(self.config.driver, "camera"), CameraImage, self._frame)
        self.robot_state = RobotState(self)
        self.decision.on(LocateObject, self._locate)

    def _locate(self, request: Envelope, query: LocateObject) -> None:
        now = self.clock.now()
        self.pending.append(_Query(request, query, now))
        self.action.publish("camera_trigger", CameraTrigger(stamp=now))  # a still camera waits
        self.activity = "waiting for a frame"  # answered with the next frame

    def world_M_camera(self) -> np.ndarray | None:
        """The camera's pose (4, 4) from odometry and joints (None before both are known)."""
        o, joints = self.robot_state.odometry, self.robot_state.joints
        if o is None or joints is None:
            return None
        base = Pose2D(o.x, o.y, o.theta)
        return self.manipulator.ee_pose(base, np.array(joints.q)) @ self.ee_M_camera

    def _frame(self, _key: str, image: CameraImage) -> None:
        if not self.pending:
            return
        due = [q for q in self.pending if image.stamp > q.received]
        if not due:
            return
        self.pending = [q for q in self.pending if image.stamp <= q.received]
        self.activity = "processing"
        for pending in due:
            try:
                answer = self.locate(pending.query, image)
            except VisionError as exc:
                self.supervision.count("not_found")
                self.action.fail(pending.request, str(exc), "not_found")
                continue
            self.supervision.count("located")
            self.action.reply(pending.request, answer)
        self.activity = ""

    def locate(self, query: LocateObject, image: CameraImage) -> ObjectLocated:
        """Run the pipeline on one frame; VisionError when the object is not seen."""
        world_M_camera = self.world_M_camera()
        if world_M_camera is None:
            raise VisionError("no odometry or joint state yet: the camera's pose is unknown")
        rgb = decode_png(image.png_base64)
        blobs = segment(binarise(rgb), self.config.min_area)
        predicted = self.camera.project(world_M_camera, np.array([query.prior]))[0]
        blob = nearest_blob(blobs, predicted)
        rotation = quaternion_to_matrix(query.object_quaternion)
        found = locate_box(
            blob,
            self.camera,
            world_M_camera,
            query.prior[2],
            np.array(query.size),
            rotation,
            self.config.pixel_sigma,
        )
        p = found.position
        return ObjectLocated(
            object=query.object,
            position=vector3(p),
            uncertainty=found.uncertainty,
            centroid=blob.centroid,
            bbox=blob.bbox,
            area=blob.area,
            image_stamp=image.stamp,
        )
