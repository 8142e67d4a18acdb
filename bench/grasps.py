"""Benchmark of grasps in a world with heights; the last line is one JSON object.

    python bench/grasps.py [--quick] [--n N] [--seed S] [--keep DIR]

Generates grasp missions in families, 2-4 m from the start in any direction, as a user would
write them:

- ``table``: a cube on a table 0.4-1.0 m high;
- ``shelf``: a cube on a shelf, under a board 0.15-0.35 m above its top, panels at both ends,
  the open front toward the start;
- ``fenced``: a cube inside a fence 10 cm high on three sides of a table, 9-12 cm from it
  (the open fingers' box is 10 cm wide, the margin 2 cm);
- ``wall``: a cube 6-10 cm from a wall, on a table pushed against it;
- ``floor``: a post (5 x 5 cm, 0.9-1.2 m tall) standing on the floor;
- impossible ones: ``low_board`` (a board 3-10 mm above the cube's top), ``closed_box``
  (the cube inside a box with a lid).

Every other mission gives no orientation (the robot chooses the grasp); the others give one
as a user would: on a table the paper's grasp orientation turned about the world z as the
setup is (as ``bench/layouts.py`` does), on the shelf and the post from the open front, 30
degrees down, the fingers level. ``fenced`` and ``wall`` always choose: a user's own grasp
there, 45 degrees down through the open side or toward the wall, passed the feasibility test
in 4 and 1 of 6 worlds, the robot's own in 6 of 6. Each runs through ``mobman launch FILE
--json`` (seven processes, real Zenoh).

A family's parameters do not make every world of it graspable: under a shelf's board 0.15 m
above the cube the ULM arm's forearm or wrist comes within the margin of the board at every
tilted approach, and a level one is out of its joint limits. So a world of a feasible family
that the robot refuses (exit 3, nothing moved) is searched again by this bench, wider than
the robot searches (:func:`wider_search`); if no grasp turns up, the world counts as one
without a grasp (listed with the reason, and with the impossible ones), else as the robot's
failure.

Counted: accomplished, refused (exit 3, nothing moved), arm and base contacts from the
simulator and again from the log by this bench's own check (the robot file's collision model
at the logged joints and base poses; the footprint against the obstacles below the deck), the
tool's largest deviation from the approach line (the logged joints along the MoveArm of the
approach), drives with the arm out of the base's footprint (the simulator's, and this
bench's check of the logged joints while the logged base moves), and in this process, on
each generated world: HARA's planning of the grasp SA sent it (the pre-grasp and its line
from the base pose the mission ended at, the free move there from where the arm was, and the
timing of both), the robot's choice of a grasp from there (the candidates in order, where
the mission gives no orientation), and the time per configuration checked.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(1, str(ROOT / "bench"))

from _launch import launch  # noqa: E402
from _report import report  # noqa: E402
from _rooms import CUBE, ROBOT, Facing, mission_file, rounded  # noqa: E402

from agents.control.collision_model import ArmCollision, HeldObject, deck_height  # noqa: E402
from agents.control.grasping import GraspCandidate, GraspTest, box_grasps  # noqa: E402
from agents.errors import ArmPlanningError  # noqa: E402
from agents.logs import iter_log  # noqa: E402
from agents.mission.file import PoseSpec, load_mission  # noqa: E402
from agents.mission.record import BaseRecord  # noqa: E402
from agents.robot.protocol import Pose3D  # noqa: E402
from agents.robot.settings import MapSettings  # noqa: E402
from agents.robot.world import WorldSpec  # noqa: E402
from agents.virtual.sim import STREAM_RATES  # noqa: E402
from kinematics import MobileManipulator, Pose2D  # noqa: E402
from kinematics.config import MobileManipulatorConfig, load_yaml  # noqa: E402
from kinematics.frames import matrix_to_euler  # noqa: E402

FAMILIES = ("table", "shelf", "fenced", "wall", "floor", "low_board", "closed_box")
IMPOSSIBLE = {"low_board", "closed_box"}
QUICK = ("table", "shelf", "low_board")  # the tests' run: one of each kind of world
CHOSEN_ONLY = {"fenced", "wall"}  # a user's own orientation there is mostly out of reach
TRUTH_PERIOD = 2.5 / STREAM_RATES["truth"]  # [s] the ground truth's samples, with room


@dataclass
class Layout:
    """A generated mission."""

    name: str
    family: str
    obstacles: list[dict[str, Any]]
    objects: list[dict[str, Any]]
    target: dict[str, Any] | None  # None: the robot chooses

    def mission(self) -> dict[str, Any]:
        """As a mission file."""
        task: dict[str, Any] = {"type": "grasp", "object": self.objects[0]["name"]}
        if self.target is not None:
            task["target"] = self.target
        return mission_file(
            self.name, f"bench/grasps.py: {self.family}", self.obstacles, self.objects, task
        )

    def world(self) -> WorldSpec:
        """Its world, validated."""
        return WorldSpec.model_validate({"obstacles": self.obstacles, "objects": self.objects})


def _cube(
    frame: Facing, along: float, left: float, top: float, name: str = "cube"
) -> dict[str, Any]:
    x, y = frame.at(along, left)
    yaw = math.degrees(frame.angle)
    return {
        "name": name,
        "position": [rounded(x), rounded(y), rounded(top + CUBE / 2)],
        "euler": {"seq": "ZYX", "deg": [round(yaw, 2), 0, 0]},
        "size": [CUBE] * 3,
    }


def _euler(rotation: np.ndarray) -> dict[str, Any]:
    return {
        "seq": "ZYX",
        "deg": [round(math.degrees(a), 3) for a in matrix_to_euler("ZYX", rotation)],
    }


def _top_down(frame: Facing, yaw: float) -> np.ndarray:
    """The tool pointing down, its fingers' axis (y) at ``yaw`` [rad] from the frame's u."""
    c, s = math.cos(frame.angle + yaw), math.sin(frame.angle + yaw)
    fingers = np.array([c, s, 0.0])
    z = np.array([0.0, 0.0, -1.0])
    return np.column_stack([np.cross(fingers, z), fingers, z])


def _paper(frame: Facing) -> np.ndarray:
    """The paper's grasp orientation, turned about the world z as its setup is (its cube lay
    at a bearing of -142.8 deg from its start)."""
    from kinematics import euler_to_matrix

    paper = euler_to_matrix("ZXZ", (-152, -128, -76), degrees=True)
    turn = frame.angle - math.atan2(-3.925, -5.17)
    c, s = math.cos(turn), math.sin(turn)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ paper


def _front(frame: Facing, tilt: float = math.radians(30)) -> np.ndarray:
    """The tool approaching along u (away from the start), ``tilt`` [rad] down from level,
    its fingers across (along v)."""
    z = np.array([*(math.cos(tilt) * frame.u), -math.sin(tilt)])
    fingers = np.array([*frame.v, 0.0])
    return np.column_stack([np.cross(fingers, z), fingers, z])


class Worlds:
    """Generates :class:`Layout` s of each family."""

    def __init__(self, rng: np.random.Generator) -> None:
        """From one random generator."""
        self.rng = rng

    def layout(self, family: str, index: int, given_orientation: bool) -> Layout:
        """The ``index``-th layout of ``family``, with the grasp's orientation or without."""
        frame = Facing.random(self.rng, 2.0, 4.0)
        obstacles, obj, given = getattr(self, f"_{family}")(frame)
        target = None
        if given_orientation and family not in CHOSEN_ONLY:
            target = {"position": obj["position"], "euler": _euler(given)}
        return Layout(f"{family}_{index:03d}", family, obstacles, [obj], target)

    def _table(self, f: Facing) -> tuple[list[dict[str, Any]], dict[str, Any], np.ndarray]:
        top = float(self.rng.uniform(0.4, 1.0))
        half = float(self.rng.uniform(0.2, 0.3))
        table = {
            "type": "polygon",
            "vertices": f.box(0, 0, half, half),
            "height": rounded(top),
            "name": "table",
        }
        cube = _cube(f, *self.rng.uniform(-0.05, 0.05, 2), rounded(top))
        return [table], cube, _paper(f)

    def _shelf(
        self, f: Facing, gap: tuple[float, float] = (0.15, 0.35)
    ) -> tuple[list[dict[str, Any]], dict[str, Any], np.ndarray]:
        top = 0.645
        board = top + CUBE + float(self.rng.uniform(*gap))
        obstacles = [
            {"type": "polygon", "vertices": f.box(0, 0, 0.2, 0.4), "height": top, "name": "shelf"},
            {
                "type": "polygon",
                "vertices": f.box(0, 0, 0.2, 0.4),
                "z": [rounded(board), rounded(board + 0.02)],
                "name": "board",
            },
            {
                "type": "polygon",
                "vertices": f.box(0, 0.41, 0.2, 0.01),
                "height": rounded(board + 0.02),
                "name": "left panel",
            },
            {
                "type": "polygon",
                "vertices": f.box(0, -0.41, 0.2, 0.01),
                "height": rounded(board + 0.02),
                "name": "right panel",
            },
        ]
        cube = _cube(f, float(self.rng.uniform(-0.1, 0.0)), float(self.rng.uniform(-0.1, 0.1)), top)
        return obstacles, cube, _front(f)

    def _low_board(self, f: Facing) -> tuple[list[dict[str, Any]], dict[str, Any], np.ndarray]:
        return self._shelf(f, (0.003, 0.01))

    def _fenced(self, f: Facing) -> tuple[list[dict[str, Any]], dict[str, Any], np.ndarray]:
        top, gap = 0.645, float(self.rng.uniform(0.09, 0.12))
        z = [top, top + 0.10]
        obstacles = [
            {
                "type": "polygon",
                "vertices": f.box(0, 0, 0.25, 0.25),
                "height": top,
                "name": "table",
            },
            {
                "type": "polygon",
                "vertices": f.box(gap + 0.005, 0, 0.005, gap + 0.01),
                "z": z,
                "name": "back fence",
            },
            {
                "type": "polygon",
                "vertices": f.box(0, gap + 0.005, gap + 0.01, 0.005),
                "z": z,
                "name": "left fence",
            },
            {
                "type": "polygon",
                "vertices": f.box(0, -gap - 0.005, gap + 0.01, 0.005),
                "z": z,
                "name": "right fence",
            },
        ]
        return (
            obstacles,
            _cube(f, 0, 0, top),
            _top_down(f, float(self.rng.uniform(-math.pi, math.pi))),
        )

    def _wall(self, f: Facing) -> tuple[list[dict[str, Any]], dict[str, Any], np.ndarray]:
        top, gap = 0.645, float(self.rng.uniform(0.06, 0.10))
        obstacles = [
            {"type": "polygon", "vertices": f.box(0.2 + 0.075, 0, 0.075, 1.5), "name": "wall"},
            {"type": "polygon", "vertices": f.box(0, 0, 0.2, 0.3), "height": top, "name": "table"},
        ]
        cube = _cube(f, 0.2 - gap, float(self.rng.uniform(-0.15, 0.15)), top)
        return obstacles, cube, _front(f, math.radians(45))

    def _floor(self, f: Facing) -> tuple[list[dict[str, Any]], dict[str, Any], np.ndarray]:
        height = float(self.rng.uniform(0.9, 1.2))
        x, y = f.at(0, 0)
        post = {
            "name": "post",
            "position": [rounded(x), rounded(y), rounded(height / 2)],
            "euler": {"seq": "ZYX", "deg": [round(math.degrees(f.angle), 2), 0, 0]},
            "size": [0.05, 0.05, rounded(height)],
        }
        return [], post, _front(f)

    def _closed_box(self, f: Facing) -> tuple[list[dict[str, Any]], dict[str, Any], np.ndarray]:
        top = 0.645
        z = [top, top + 0.10]
        obstacles = [
            {
                "type": "polygon",
                "vertices": f.box(0, 0, 0.25, 0.25),
                "height": top,
                "name": "table",
            },
            {
                "type": "polygon",
                "vertices": f.box(0.085, 0, 0.005, 0.09),
                "z": z,
                "name": "box wall",
            },
            {
                "type": "polygon",
                "vertices": f.box(-0.085, 0, 0.005, 0.09),
                "z": z,
                "name": "box wall",
            },
            {
                "type": "polygon",
                "vertices": f.box(0, 0.085, 0.09, 0.005),
                "z": z,
                "name": "box wall",
            },
            {
                "type": "polygon",
                "vertices": f.box(0, -0.085, 0.09, 0.005),
                "z": z,
                "name": "box wall",
            },
            {
                "type": "polygon",
                "vertices": f.box(0, 0, 0.09, 0.09),
                "z": [top + 0.10, top + 0.11],
                "name": "box lid",
            },
        ]
        return obstacles, _cube(f, 0, 0, top), _top_down(f, 0.0)


@dataclass
class Run:
    """One mission's outcome and what the bench measured of it."""

    layout: Layout
    code: int
    outcome: str
    reason: str
    wall: float
    base_contacts: int = 0  # the simulator's
    arm_contacts: int = 0  # the simulator's
    own_arm_contacts: int = 0  # this bench's check of the log
    own_base_contacts: int = 0
    out_driving: int = 0  # the simulator's: drives with the arm out of the footprint
    own_out_driving: int = 0  # this bench's check of the log
    moved: float = 0.0  # [m] of the base, [rad] of the arm, from the report
    deviation: float = math.nan  # [m] the tool off the approach line, largest
    approach_samples: int = 0  # logged joint readings along the approach
    final_base: Pose2D | None = None
    planning: float = math.nan  # [s] HARA's, of the grasp SA sent, in this process
    choice: float = math.nan  # [s] choosing the grasp from there (the robot's to choose)
    sent: np.ndarray | None = None  # worldMee (4, 4) of the GraspObject SA sent HARA
    check_us: float = math.nan  # [us] per configuration
    notes: list[str] = field(default_factory=list)

    no_grasp: str | None = None  # the bench's wider search found no grasp either: why

    @property
    def impossible(self) -> bool:
        """A family the robot must refuse, or a world where the wider search finds no grasp."""
        return self.layout.family in IMPOSSIBLE or self.no_grasp is not None

    @property
    def good(self) -> bool:
        """Accomplished touching nothing, or (impossible) refused with exit 3, nothing moved."""
        if self.impossible:
            return self.code == 3 and self.moved < 0.01
        touched = (
            self.base_contacts + self.arm_contacts + self.own_arm_contacts + self.own_base_contacts
        ) + (self.out_driving + self.own_out_driving)
        return self.outcome == "accomplished" and touched == 0


def wider_search(layout: Layout) -> str | None:
    """The bench's own search for a grasp of a refused world: None if one passes, else why.

    Wider than the robot's: every grasp of :func:`box_grasps` (or the given orientation), up
    to 12 base placements of 400 IK each per grasp (the robot: 6 of 150), every IK seed at
    each, with the arm's margin (the robot adds ``grasp_slack``), from the base's start.
    """
    world = layout.world()
    config = load_yaml(ROBOT, MobileManipulatorConfig)
    settings = MapSettings(robot_config=ROBOT, obstacles=world.obstacles, objects=world.objects)
    manipulator, _ = settings.load()
    arm = settings.arm_planner(manipulator)
    obj = world.objects[0]
    test = GraspTest(manipulator, arm, 0.10, obj.name, world.support_name(obj.name))
    grasps = (
        box_grasps(obj.pose(), obj.size, 0.08, config.gripper.axis, toward=(0.0, 0.0))
        if layout.target is None
        else [GraspCandidate("given", PoseSpec.model_validate(layout.target).matrix())]
    )
    obstacles = [o.obstacle() for o in world.obstacles]
    reasons: dict[str, int] = {}
    for grasp in grasps:
        placement = manipulator.place_base(
            grasp.worldMee, obstacles, Pose2D(), approach=0.10, solutions=12, max_ik=400
        )
        for pose, q in placement.options if placement.success else ():
            try:
                test.motion(grasp.worldMee, pose, q)
                return None
            except ArmPlanningError as exc:
                reasons[str(exc)] = reasons.get(str(exc), 0) + 1
        if not placement.success:
            reasons[placement.reason] = reasons.get(placement.reason, 0) + 1
    return max(reasons, key=lambda r: reasons[r]) if reasons else "no grasp to try"


class LogCheck:
    """This bench's own judge of a log: the arm, what it holds, the footprint, at every pose."""

    def __init__(self, layout: Layout) -> None:
        """The robot file's collision model in the layout's world."""
        self.config = load_yaml(ROBOT, MobileManipulatorConfig)
        self.manipulator = MobileManipulator.from_schema(self.config)
        world = layout.world()
        self.world = world
        self.collision = ArmCollision(
            self.config,
            self.manipulator.arm,
            world.solids(),
            margin=-0.001,
            between_fingers=[o.name for o in world.objects],
        )
        deck = deck_height(self.config)
        self.low = [p.shape for p in world.prisms() if p.bottom < deck]

    def run(self, log: Path, run: Run) -> None:
        """Contacts of the arm and the base, and the approach line's deviation."""
        record = BaseRecord.read(log)
        truth = record.truth  # (N, 4) t, x, y, theta
        if len(truth):
            clearances = record.clearances(self.config.base.footprint_m(), self.low)
            run.own_base_contacts = int((np.asarray(clearances) < 0.0).sum())
        joints: list[tuple[float, np.ndarray]] = []
        moves: list[tuple[float, dict[str, Any]]] = []
        replies: list[tuple[float, str]] = []
        held: tuple[float, str] | None = None  # when the gripper closed on what
        for message in iter_log(log):
            if message.key.endswith("/sim/joints"):
                state = json.loads(message.data)
                joints.append((state["stamp"] * 1e-9, np.array(state["q"])))
            elif message.inbox:
                envelope = json.loads(message.data)
                kind, at = envelope["content"]["kind"], envelope["stamp"] * 1e-9
                if kind == "MoveArm":
                    moves.append((at, envelope["content"]))
                elif kind == "GraspObject" and run.sent is None:
                    run.sent = Pose3D.model_validate(envelope["content"]["target"]).matrix()
                elif kind in ("ArmInPosition", "CloseGripper"):
                    replies.append((at, kind))
                elif kind == "GripperClosed" and envelope["content"].get("held") and held is None:
                    held = (at, envelope["content"]["held"])
        if not joints or not len(truth):
            return
        in_contact = out = holding = False
        for t, q in joints:  # the arm where it was, the base where it was then
            i = min(len(truth) - 1, int(np.searchsorted(truth[:, 0], t)))
            base = Pose2D(*truth[i, 1:])
            if held is not None and t >= held[0] and not holding:  # from here it rides along
                holding = True
                obj = next(o for o in self.world.objects if o.name == held[1])
                eeMobject = np.linalg.inv(self.manipulator.ee_pose(base, q)) @ obj.pose()  # noqa: N806
                self.collision.hold(HeldObject(obj.name, tuple(obj.size), eeMobject))
            self.collision.place(base)
            touching = not self.collision.check(q).free
            if touching and not in_contact:
                run.own_arm_contacts += 1
            in_contact = touching
            # the truth is said again only when it changes: a gap before a changed sample is
            # a base at rest, which set off at most one period before that sample
            moved = i > 0 and float(np.abs(truth[i, 1:] - truth[i - 1, 1:]).max()) > 1e-5
            driving = moved and truth[i, 0] - t <= TRUTH_PERIOD
            beyond = driving and self.collision.beyond_footprint(q)[0] > 0.001
            if beyond and not out:
                run.own_out_driving += 1
            out = beyond
            if run.own_arm_contacts and not run.notes:
                run.notes.append(f"own check: {self.collision.check(q).reason()} at {t:.2f} s")
        closes = [t for t, kind in replies if kind == "CloseGripper"]
        approach = [(t, m) for t, m in moves if closes and t < closes[0] and m.get("trajectory")]
        if not approach:
            return
        began, move = approach[-1]
        ended = next((t for t, kind in replies if kind == "ArmInPosition" and t > began), closes[0])
        points = move["trajectory"]
        i = min(len(truth) - 1, int(np.searchsorted(truth[:, 0], began)))
        base = Pose2D(*truth[i, 1:])
        a = self.manipulator.ee_pose(base, np.array(points[0]["q"]))[:3, 3]
        b = self.manipulator.ee_pose(base, np.array(points[-1]["q"]))[:3, 3]
        along = [q for t, q in joints if began <= t <= ended]
        if along:  # the tool where the logged joints put it, off the line from a to b
            run.deviation = max(
                _to_segment(self.manipulator.ee_pose(base, q)[:3, 3], a, b) for q in along
            )
            run.approach_samples = len(along)

    def planning(self, run: Run, mission: dict[str, Any], start: np.ndarray) -> None:
        """HARA's planning of the grasp SA sent, from where the base ended; a check's cost.

        The arm starts where HARA found it there: folded into the travel pose if the base
        drove and the start reaches out of the footprint. The robot's choice of a grasp (the
        candidates in order, from there) is timed on its own.
        """
        if run.final_base is None or run.sent is None:
            return
        travel = self.config.arm.travel
        if (
            travel is not None
            and run.moved > 0.01
            and self.collision.beyond_footprint(start)[0] > 0.0
        ):
            start = travel.radians()
        settings = MapSettings(
            robot_config=ROBOT, obstacles=self.world.obstacles, objects=self.world.objects
        )
        arm = settings.arm_planner(self.manipulator)
        name = mission["mission"]["object"]
        test = GraspTest(self.manipulator, arm, 0.10, name, self.world.support_name(name))
        self.manipulator.workspace  # noqa: B018 (an agent builds it, and toppra, at its setup)
        arm.warm_up()
        obj = self.world.objects[0]
        began = time.perf_counter()
        try:
            motion = test.motion(run.sent, run.final_base, start)
            arm.timed(arm.free(start, motion.pre))
            arm.timed(motion.approach, line=True)
            run.planning = time.perf_counter() - began
        except ArmPlanningError as exc:
            run.notes.append(f"planning here: {exc}")
        if "target" not in mission["mission"]:
            candidates = box_grasps(
                obj.pose(), obj.size, 0.08, self.config.gripper.axis, toward=(0.0, 0.0)
            )
            began = time.perf_counter()
            try:
                test.first(candidates, run.final_base, start)
                run.choice = time.perf_counter() - began
            except ArmPlanningError as exc:
                run.notes.append(f"choice here: {exc}")
        rng = np.random.default_rng(0)
        samples = rng.uniform(
            self.manipulator.arm.lower, self.manipulator.arm.upper, (2000, self.manipulator.arm.nq)
        )
        arm.collision.place(run.final_base)
        began = time.perf_counter()
        for q in samples:
            arm.collision.check(q)
        run.check_us = (time.perf_counter() - began) / len(samples) * 1e6


def _to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    t = float(np.clip((p - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
    return float(np.linalg.norm(a + t * ab - p))


def run_layout(layout: Layout, directory: Path) -> Run:
    """``mobman launch`` the layout's mission; measure its log and its planning."""
    directory.mkdir(parents=True, exist_ok=True)
    mission = layout.mission()
    path = directory / f"{layout.name}.yaml"
    path.write_text(yaml.safe_dump(mission, sort_keys=False))
    launched = launch(path, directory / layout.name, 600)
    summary = launched.summary
    run = Run(layout, launched.code, launched.outcome, launched.reason, launched.wall)
    run.base_contacts = int(summary.get("collisions", 0))
    run.arm_contacts = int(summary.get("arm_collisions", 0))
    run.out_driving = int(summary.get("arm_out_driving", 0))
    run.moved = float(summary.get("base_travel_m", 0.0)) + float(summary.get("arm_travel_rad", 0.0))
    pose = summary.get("final_base_pose")
    if pose:
        run.final_base = Pose2D(pose["x"], pose["y"], pose["theta"])
    check = LogCheck(layout)
    log = directory / layout.name / f"{layout.name}.mcap"
    if log.exists():
        check.run(log, run)
    if run.outcome == "accomplished":
        arm_start = load_mission(path).arm_start
        assert arm_start is not None
        check.planning(run, mission, np.array(arm_start))
    return run


def _stat(values: list[float], q: float) -> float | None:
    values = [v for v in values if math.isfinite(v)]
    return round(float(np.percentile(values, q)), 4) if values else None


def main() -> None:
    """Generate, run, measure; print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=70, help="layouts (round the families)")
    parser.add_argument("--seed", type=int, default=23)
    parser.add_argument("--quick", action="store_true", help=f"one layout of {', '.join(QUICK)}")
    parser.add_argument("--keep", type=Path, help="keep the missions and their runs here")
    parser.add_argument("--families", help=f"comma-separated, of {','.join(FAMILIES)}")
    args = parser.parse_args()
    families = QUICK if args.quick else FAMILIES
    if args.families:
        families = tuple(args.families.split(","))
        unknown = set(families) - set(FAMILIES)
        if unknown:
            parser.error(f"unknown families {sorted(unknown)}; known: {', '.join(FAMILIES)}")
    count = len(families) if args.quick else args.n
    worlds = Worlds(np.random.default_rng(args.seed))
    layouts = [  # round the families; every other mission gives the grasp's orientation
        worlds.layout(families[i % len(families)], i // len(families), i % 2 == 1)
        for i in range(count)
    ]
    runs: list[Run] = []
    with tempfile.TemporaryDirectory() as tmp:
        directory = args.keep or Path(tmp)
        for n, layout in enumerate(layouts):
            run = run_layout(layout, directory)
            runs.append(run)
            print(
                f"[{n + 1}/{count}] {'ok ' if run.good else 'BAD'} {layout.name} "
                f"({'chosen' if layout.target is None else 'given'}): {run.outcome} "
                f"exit {run.code}, "
                f"{run.wall:.1f} s wall, contacts arm {run.arm_contacts}/{run.own_arm_contacts} "
                f"base {run.base_contacts}/{run.own_base_contacts}, out driving "
                f"{run.out_driving}/{run.own_out_driving}, planning {run.planning * 1e3:.0f} ms, "
                "deviation "
                f"{run.deviation * 1e3:.2f} mm; {run.reason[:160]} {' '.join(run.notes)[:200]}",
                flush=True,
            )
    for run in runs:  # a refused world of a feasible family: does any grasp exist?
        if run.layout.family not in IMPOSSIBLE and run.code == 3 and run.moved < 0.01:
            run.no_grasp = wider_search(run.layout)
    feasible = [r for r in runs if not r.impossible]
    impossible = [r for r in runs if r.impossible]
    no_grasp = [r for r in runs if r.no_grasp is not None]
    figures: dict[str, Any] = {
        "quick": args.quick,
        "seed": args.seed,
        "missions": count,
        "feasible_accomplished_rate": _rate(feasible),
        "impossible_refused_rate": _rate(impossible),
        "chosen_accomplished_rate": _rate([r for r in feasible if r.layout.target is None]),
        "given_accomplished_rate": _rate([r for r in feasible if r.layout.target is not None]),
        "arm_contacts": sum(r.arm_contacts for r in runs),
        "arm_contacts_own_check": sum(r.own_arm_contacts for r in runs),
        "base_contacts": sum(r.base_contacts for r in runs),
        "base_contacts_own_check": sum(r.own_base_contacts for r in runs),
        "approach_deviation_mm_max": _stat([r.deviation * 1e3 for r in runs], 100),
        "approach_deviation_mm_p50": _stat([r.deviation * 1e3 for r in runs], 50),
        "approach_samples_min": min((r.approach_samples for r in feasible), default=0),
        "arm_planning_ms_p50": _stat([r.planning * 1e3 for r in runs], 50),
        "arm_planning_ms_p95": _stat([r.planning * 1e3 for r in runs], 95),
        "arm_planning_ms_max": _stat([r.planning * 1e3 for r in runs], 100),
        "grasp_choice_ms_p50": _stat([r.choice * 1e3 for r in runs], 50),
        "grasp_choice_ms_p95": _stat([r.choice * 1e3 for r in runs], 95),
        "arm_out_driving": sum(r.out_driving for r in runs),
        "arm_out_driving_own_check": sum(r.own_out_driving for r in runs),
        "check_us_p50": _stat([r.check_us for r in runs], 50),
        "check_us_max": _stat([r.check_us for r in runs], 100),
        "wall_s_median": _stat([r.wall for r in runs], 50),
        "families": {
            family: {
                "missions": len(of),
                "good": sum(r.good for r in of),
                "wall_s_median": _stat([r.wall for r in of], 50),
            }
            for family in families
            if (of := [r for r in runs if r.layout.family == family])
        },
        "worlds_without_a_grasp": [  # of feasible families: refused, the wider search agrees
            {"mission": r.layout.name, "reason": str(r.no_grasp)[:300]} for r in no_grasp
        ],
        "failures": [
            {"mission": r.layout.name, "exit": r.code, "reason": r.reason[:300], "notes": r.notes}
            for r in runs
            if not r.good
        ],
        "goals": {
            "feasible_accomplished_rate": ">= 0.99",
            "impossible_refused_rate": "1.0 (exit 3, nothing moved)",
            "arm_contacts": "0 (and base_contacts 0), both checks",
            "approach_deviation_mm_max": "<= 2",
            "arm_planning_ms_p95": "<= 100",
            "arm_out_driving": "0, both checks",
            "check_us_p50": "<= 50",
        },
    }
    report(figures)


def _rate(runs: list[Run]) -> float | None:
    return round(sum(r.good for r in runs) / len(runs), 3) if runs else None


if __name__ == "__main__":
    main()
