"""The simulator as an agent (``kind: sim``): the virtual robot, its clock and its streams.

It steps the robot, owns the clock, applies the latest commands and publishes the readings
on ``mm/<robot>/sim/<stream>``.
"""

from __future__ import annotations

import base64
import logging
import math
import statistics
import threading
import time
from collections import deque
from collections.abc import Callable, Hashable
from typing import Any, NamedTuple

import cv2
import numpy as np
from pydantic import BaseModel, Field

from agents.control.vision import PinholeCamera
from agents.robot.protocol import PersonStarted, StartPerson
from agents.robot.settings import RobotSettings
from agents.robot.streams import (
    CameraImage,
    CameraTrigger,
    Contact,
    EncoderReading,
    GripperCommand,
    GripperState,
    GroundTruth,
    HumanForce,
    JointCommand,
    JointState,
    ObjectPose,
    ObjectPoses,
    RangeScan,
    SEAReading,
    WheelCommand,
    YokeCommand,
)
from agents.robot.world import WorldSpec
from agents.runtime import (
    Agent,
    AgentState,
    ClockAck,
    ClockTick,
    Envelope,
    SimClock,
    Status,
    percentile_us,
)
from kinematics import Pose2D
from kinematics.config import CameraConfig, MobileManipulatorConfig, load_robot
from kinematics.frames import matrix_to_quaternion

from .camera import CameraRenderer
from .person import Person, Segment
from .robot import VirtualRobot

log = logging.getLogger("mobman.sim")
PACE = 0.004  # [s] of wall time the simulation may run ahead of its schedule before it waits
LOCKSTEP_TICK = 0.01  # [s] of simulation time between ticks in lock-step
COMMANDER_WAIT = 0.25  # [s] of wall time the world waits at most for a late wheel command
CONTACTS = ("contacts", "arm_contacts", "arm_out_driving", "drops")  # sim/contact's counts

STREAM_RATES = {
    "camera": CameraConfig().rate,  # the robot file's camera rate, where it has one
    "encoders": 50.0,  # LMRA's odometry reads them at 50 Hz
    "laser": 10.0,
    "ultrasonic": 10.0,
    "joints": 50.0,
    "truth": 50.0,
    "sea": 500.0,
    "gripper": 20.0,
    "objects": 10.0,
}  # [Hz] of simulation time


class _Said(NamedTuple):
    """A reading that went out: the version of what it read, and when [ns]."""

    version: Hashable  # of what it read (SimAgent._version); None: every reading is new
    time: int  # simulation time
    wall: int  # time.monotonic_ns()


class SimAgent(Agent):
    """The virtual robot's process.

    Settings: ``robot_config`` (path), ``world`` (a WorldSpec mapping), ``start`` [x, y, theta],
    ``arm_start`` [rad] (the arm's initial joints), ``dt`` [s] (0.002), ``speed`` (1: real
    time; N: N times faster; 0: as fast as it can), ``command_timeout`` [s] (0.5: wheels stop
    without fresh commands, like a motor driver's own watchdog), ``rates`` {stream: Hz}
    overriding :data:`STREAM_RATES` (the camera's from the robot file), ``keepalive`` [s] (1: a
    reading that repeats the last waits this long, of robot and of wall time, before it goes
    out again; the SEA's go out at their rate whatever they say; the camera's frame of a still
    scene comes at once when ``camera_from`` (VSA) triggers it), ``clock_rate`` [Hz] (20 ticks
    a wall second; ``still_clock_rate``, 5, while the world is still), ``wait_for_commander``
    (on: the world waits for a late wheel command, see :meth:`_wait_for_commander`), ``wheels``
    (fields of :class:`~agents.virtual.base.WheelModel`: lag, limits, noise, slip; the encoder
    resolution comes from the robot config).
    """

    kind = "sim"
    accepts = {StartPerson: ("launcher",)}

    clock_owner = True
    deliver_inline = False  # every message wakes the loop, which may be waiting (run)

    class Settings(RobotSettings):
        """The simulator's settings."""

        world: WorldSpec = WorldSpec()
        start: tuple[float, float, float] = (0.0, 0.0, 0.0)  # [m, m, rad]
        dt: float = Field(default=0.002, gt=0, le=0.05, description="[s] physics step")
        speed: float = Field(default=1.0, ge=0, description="x real time; 0: as fast as it can")
        clock_rate: float = Field(
            default=20.0, gt=0, le=1000, description="[Hz] of wall time: clock ticks"
        )
        still_clock_rate: float = Field(
            default=5.0, gt=0, le=1000, description="[Hz] of wall time: ticks of a still world"
        )
        command_timeout: float = Field(
            default=0.5, gt=0, description="[s] wheels stop without commands"
        )
        rates: dict[str, float] = Field(default_factory=dict, description="[Hz] per stream")
        keepalive: float = Field(
            default=1.0,
            ge=0,
            description="[s] an unchanged reading goes out again after this (0: at every rate)",
        )
        wait_for_commander: bool = Field(
            default=True,
            description="the base drives no longer on one wheel command than two of its "
            "commander's periods: the world waits for the next",
        )
        stop_on_commander_loss: bool = Field(
            default=True,
            description="a commander's liveliness token gone (its process died), the parts it "
            "drove stop where they are: the arm holds, the wheels brake",
        )
        wheels: dict[str, float] | None = None  # WheelModel fields: lag, limits, noise, slip
        arm_start: list[float] | None = Field(default=None, description="[rad] initial joints")
        person: list[Segment] = Field(
            default_factory=list, description="a scripted force profile on the SEA delta"
        )
        seed: int = 0
        base_from: str = Field(
            default="lmra", description="the agent whose wheel commands it obeys"
        )
        arm_from: str = Field(
            default="lara", description="the agent whose joint, gripper and SEA commands it obeys"
        )
        person_from: str = Field(
            default="launcher", description="who may publish a person's force (tests, tools)"
        )
        camera_from: str = Field(
            default="vsa", description="the agent whose camera triggers it obeys"
        )

    config: Settings

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        """Configure; the simulator owns its clock whatever it is given."""
        super().__init__(*args, **kwargs)
        assert isinstance(self.clock, SimClock)  # a clock owner's, whatever it was given
        self.sim_clock = self.clock
        c = self.config
        self.dt, self.speed = c.dt, c.speed
        self.command_timeout = int(c.command_timeout * 1e9)
        self.rates = {**STREAM_RATES, **c.rates}
        self.keepalive = c.keepalive
        self.step_ns = int(round(self.dt * 1e9))
        self.sim: VirtualRobot | None = None
        self._next_tick = 0  # [ns] the next ClockTick's time
        self._ticking_slow = False  # at still_clock_rate: a world that stirs ticks at once
        self._ticked: tuple[int, int] | None = None  # (sim, wall monotonic) [ns] of the last
        self._rate = self.speed or 1.0  # [s/s] measured, smoothed
        self._acks: dict[str, int] = {}
        self._acked = threading.Condition()
        self.person = Person(c.person)
        self.person_start: int | None = None  # [ns] when StartPerson came
        self._contacts = (0, 0, 0, 0)  # the virtual robot's CONTACTS, as published
        self._last_frame: tuple[np.ndarray, CameraImage] | None = None  # (its scene, the frame)
        self._versions: dict[str, _Said] = {}  # stream -> what was said last, and when
        self._sea_sent: dict[int, int] = {}  # SEA sample stamp -> wall ns it was published
        self._last_source: int | None = None
        self.latency_sim: deque[int] = deque(maxlen=20_000)  # [ns] SEA sample to wheel command
        self.latency_wall: deque[int] = deque(maxlen=20_000)

    def on_setup(self) -> None:
        """Build the robot and subscribe to the command streams."""
        c = self.config
        arm_start = None if c.arm_start is None else np.array(c.arm_start)
        self.sim = VirtualRobot.from_config(
            c.robot_config, c.world, Pose2D(*c.start), c.wheels, arm_start
        )
        config = load_robot(c.robot_config)
        camera = config.camera if isinstance(config, MobileManipulatorConfig) else None
        if camera is not None and "camera" not in c.rates:
            self.rates["camera"] = camera.rate
        bus = self.bus
        # commands from the agents configured to give them, never from anyone on the bus
        self._wheels = bus.latest(bus.key(c.base_from, "wheel_cmd"), WheelCommand)
        self._joints = bus.latest(bus.key(c.arm_from, "joint_cmd"), JointCommand)
        self._gripper = bus.latest(bus.key(c.arm_from, "gripper_cmd"), GripperCommand)
        self._yoke = bus.latest(bus.key(c.arm_from, "yoke_cmd"), YokeCommand)
        self._force = bus.latest(bus.key(c.person_from, "human_force"), HumanForce)
        self._trigger = bus.latest(bus.key(c.camera_from, "camera_trigger"), CameraTrigger)
        self._last_trigger: CameraTrigger | None = None
        self._frame_after: int | None = None  # [ns] a trigger asks for a frame stamped after
        for source, stream in (
            (c.camera_from, "camera_trigger"),
            (c.base_from, "wheel_cmd"),
            (c.arm_from, "joint_cmd"),
            (c.arm_from, "gripper_cmd"),
            (c.arm_from, "yoke_cmd"),
            (c.person_from, "human_force"),
        ):  # a command ends a still robot's wait (run): it takes effect at once
            bus.subscribe_raw(bus.key(source, stream), lambda _k, _p: self.communication.wake())
        self._last_wheels: WheelCommand | None = None
        self._applied: dict[str, BaseModel | None] = dict.fromkeys(
            ("arm", "gripper", "yoke", "force")
        )
        self._wheels_at = 0  # [ns] simulation time the newest wheel command arrived
        self._periods: deque[int] = deque(maxlen=16)  # [ns] between its commander's stamps
        self._hold: int | None = None  # [ns] two median periods: the base drives no longer
        self._waited = 0  # [ns] of wall time waited for the commander since the last tick
        self._waited_for: WheelCommand | None = None  # the command a wait for the next timed out
        bus.subscribe(bus.key("*", "clock_ack"), ClockAck, self._ack)
        if c.stop_on_commander_loss:
            bus.watch_tokens(self._commander_token)
        self.decision.on(StartPerson, self._start_person)
        self.renderer = CameraRenderer(
            PinholeCamera.default() if camera is None else PinholeCamera.from_config(camera),
            seed=c.seed,
        )
        absent = {"sea"} if self.sim.sea is None else {"joints", "gripper"}
        if not c.world.objects:
            absent.add("objects")
        self._every = {
            name: max(1, int(round(1.0 / (rate * self.dt))))
            for name, rate in self.rates.items()
            if name not in absent
        }
        self._camera_key = bus.key(self.name, "camera")
        self._cycle = math.lcm(*self._every.values())
        # the streams due at each step of the cycle, once (a set per step would cost more)
        self._due = (
            [frozenset(n for n, k in self._every.items() if i % k == 0) for i in range(self._cycle)]
            if self._cycle <= 100_000
            else None
        )

    def run(self, stop: threading.Event | None = None) -> None:
        """Step, publish, pace to ``speed`` times real time, until stopped.

        Paced by waiting once the simulation is :data:`PACE` ahead of its schedule, not at
        every 2 ms step (at ``--speed 5`` a sleep per step cost more than the step). A still
        robot (:meth:`_still_steps`) lets time pass in one wait up to the next thing to say.
        A command or a message ends either wait, so it takes effect at once.
        """
        assert self.sim is not None
        self.state = AgentState.RUNNING
        flags = [self._stop] + ([stop] if stop is not None else [])
        wall0, sim0, k = time.monotonic(), self.sim.time, 0
        while not any(flag.is_set() for flag in flags):
            if self.config.wait_for_commander and self._wait_for_commander(flags):
                wall0, sim0 = time.monotonic(), self.sim.time  # the world waited: no catching up
            still = self._still_steps() - 1  # steps that may pass before the next advance
            if still > 0 and self.speed > 0:  # wait for the wall time of the advance's step
                ahead = (self.sim.time + (still + 1) * self.step_ns - sim0) * 1e-9 / self.speed
                self.step(max(0.0, wall0 + ahead - time.monotonic()))  # a command: awake at once
                elapsed = (time.monotonic() - wall0) * self.speed * 1e9 - (self.sim.time - sim0)
                still = max(0, min(still, int(elapsed // self.step_ns)))
            else:
                self.step(0.0)
            if still > 0:
                self.sim.wait(still, self.dt)
            ticked = self.advance()
            k += 1
            if self.lockstep_followers and ticked:
                self._wait_for_followers(self.sim.time)
            if self.speed > 0:
                lag = wall0 + (self.sim.time - sim0) * 1e-9 / self.speed - time.monotonic()
                if lag > PACE:
                    self.step(lag)  # ahead of the schedule: wait, but a command ends the wait
            elif k % 50 == 0:
                time.sleep(0)  # let the agents' threads in

    def _wait_for_commander(self, flags: list[threading.Event]) -> bool:
        """Hold the world while the base drives on a command older than two of its periods.

        The commander (LMRA) steers at its rate in simulation time; at ``--speed 5`` that is
        100 commands a wall second, which a loaded machine may not give it. Without this the
        base would drive on an old command for as long as LMRA is late, and the outcome would
        depend on the machine's load (a base that stopped 4 cm from an obstacle instead of
        12). The period is the median gap between the commander's stamps (the last 16); the
        wait lasts at most :data:`COMMANDER_WAIT` of wall time once per command, after which
        the motor driver's watchdog (``command_timeout``) takes over. True if it waited.
        """
        sim = self.sim
        assert sim is not None
        hold = self._hold
        if hold is None or not sim.base.driven or sim.time - self._wheels_at < hold:
            return False  # no period known yet, nothing driven, or the command is fresh
        last = self._wheels.get()
        if last is not self._last_wheels or last is self._waited_for:
            return False  # a new command (it applies at this step), or one waited out
        began = time.monotonic_ns()
        deadline = began + int(COMMANDER_WAIT * 1e9)
        while self._wheels.get() is last and not any(flag.is_set() for flag in flags):
            left = deadline - time.monotonic_ns()
            if left <= 0:
                self._waited_for = last
                self.supervision.count("commander_waits_timed_out")
                break
            self.step(left * 1e-9)  # a wheel command ends the wait
        else:
            self.supervision.count("commander_waits")
        self._waited += time.monotonic_ns() - began  # not the simulator's own slowness
        return True

    def _commander_token(self, agent: str, alive: bool) -> None:
        """A motor driver's guarding: a dead commander's parts stop (on the agent's thread).

        Called on a transport thread. Without it, a servo keeps its last target: an arm whose
        LARA was killed mid-move went on for 0.64 rad (bench/chaos.py ``kill_arm:lara``).
        """
        c = self.config
        if not alive and agent in (c.arm_from, c.base_from):
            self.communication.call(self._stop_parts_of, agent)

    def _stop_parts_of(self, agent: str) -> None:
        sim, c = self.sim, self.config
        assert sim is not None
        if agent == c.arm_from and sim.arm is not None:  # the gripper ends its short stroke
            sim.arm.hold()
        if agent == c.base_from:  # its last command is stale at once: the watchdog's stop
            sim.base.stop()
            self._wheels_at = sim.time - self.command_timeout - 1
        self.supervision.count("commanders_lost")
        log.warning("%s: %s is gone: the parts it drove stop where they are", self.name, agent)

    def _start_person(self, _request: Envelope, _start: StartPerson) -> PersonStarted:
        assert self.sim is not None
        self.person_start = self.sim.time
        return PersonStarted(
            stamp=self.sim.time, duration=self.person.duration, releases=self.person.releases()
        )

    def person_force(self) -> np.ndarray | None:
        """The scripted person's force (3,) [N] in the world now, None when not playing."""
        sim = self.sim
        if self.person_start is None or sim is None or not self.person.segments:
            return None
        return self.person.force((sim.time - self.person_start) * 1e-9)

    def status(self) -> Status:
        """The counters, with the latency from an SEA sample to the wheel command it caused."""
        status = super().status()
        extra = {
            "hri_latency_sim_p50_us": percentile_us(self.latency_sim, 50),
            "hri_latency_sim_p99_us": percentile_us(self.latency_sim, 99),
            "hri_latency_wall_p50_us": percentile_us(self.latency_wall, 50),
            "hri_latency_wall_p99_us": percentile_us(self.latency_wall, 99),
            "hri_latency_samples": len(self.latency_sim),
        }
        return status.model_copy(update={"counters": {**status.counters, **extra}})

    def _ack(self, _key: str, ack: ClockAck) -> None:
        with self._acked:
            self._acks[ack.agent] = max(ack.time, self._acks.get(ack.agent, -1))
            self._acked.notify_all()

    def _wait_for_followers(self, now: int, timeout: float = 1.0) -> None:
        """Lock-step: hold the clock until every follower has handled ``now``.

        Only followers that have acknowledged a tick at least once are waited for, and no
        longer than ``timeout`` [s] of wall time: a stalled agent does not freeze the world.
        """
        deadline = time.monotonic() + timeout
        with self._acked:
            followers = self.lockstep_followers
            while any(0 <= self._acks.get(name, -1) < now for name in followers):
                left = deadline - time.monotonic()
                if left <= 0:
                    self.supervision.count("lockstep_timeouts")
                    return
                self._acked.wait(left)

    def _still_steps(self) -> int:
        """Steps until the next one that may have something to say, while the robot is still.

        1 unless still (and no person plays): then up to the next tick, camera frame (if
        anyone looks) or reading whose keepalive is due, since every other reading would
        repeat the last. A command ends the wait at once (:meth:`run`).
        """
        sim = self.sim
        assert sim is not None
        if self.person_start is not None or not sim.still:
            return 1
        now, step_ns = sim.time, self.step_ns
        step = now // step_ns
        steps = max(1, (self._next_tick - now) // step_ns)
        if self._frame_after is not None:  # a triggered frame: the first step after
            steps = min(steps, max(1, (self._frame_after - now) // step_ns + 1))
        looked_at = self.bus.has_subscribers(self._camera_key)
        keepalive = int(self.keepalive * 1e9)
        for name, every in self._every.items():
            if name == "sea" or (name == "camera" and not looked_at):
                continue
            said, version = self._versions.get(name), self._version(name)
            new = said is None or version is None or version != said.version
            due = 0 if said is None or new or not keepalive else self._repeat_due(said, now)
            first = -(-max(due, now + step_ns) // (every * step_ns)) * every  # on its grid
            steps = min(steps, first - step)
        return max(1, steps)

    def advance(self) -> bool:
        """One step: commands in, physics, clock and readings out; True if it ticked."""
        sim = self.sim
        assert sim is not None
        self._apply_commands()
        sim.step(self.dt)
        now = sim.time
        self.sim_clock.advance(now)
        ticked = now >= self._next_tick or (self._ticking_slow and not self._quiet())
        if ticked:
            self._tick(now)
        step = now // self.step_ns
        due = (
            self._due[step % self._cycle]
            if self._due is not None
            else {name for name, every in self._every.items() if step % every == 0}
        )
        triggered = self._frame_after is not None and now > self._frame_after
        contacts = (sim.contacts, sim.arm_contacts, sim.arm_out_driving, sim.drops)
        if not due and not triggered and contacts == self._contacts:
            return ticked
        publish, reading, version = self.action.publish, self._reading, self._version
        base = sim.base
        if "encoders" in due:
            reading(
                "encoders",
                version("encoders"),
                lambda: EncoderReading(stamp=now, counts=base.encoder_counts().tolist()),
            )
        if contacts != self._contacts:
            for name, count, before in zip(CONTACTS, contacts, self._contacts, strict=True):
                if count != before:
                    self.supervision.count(name)
            self._contacts = contacts
            pose = base.pose
            touched = sim.arm_contact
            contact = Contact(
                stamp=now,
                x=pose.x,
                y=pose.y,
                theta=pose.theta,
                contacts=sim.contacts,
                arm_contacts=sim.arm_contacts,
                what="" if touched is None else touched.reason(),
                arm_out_driving=sim.arm_out_driving,
                drops=sim.drops,
                dropped=sim.dropped,
            )
            publish("contact", contact)
        if "truth" in due:
            pose = base.pose
            reading(
                "truth",
                version("truth"),
                lambda: GroundTruth(
                    stamp=now, x=pose.x, y=pose.y, theta=pose.theta, speed=base.speed
                ),
            )
        if "laser" in due:
            reading(
                "laser",
                version("laser"),
                lambda: RangeScan(stamp=now, sensor="laser", ranges=sim.read_laser().tolist()),
            )
        if "ultrasonic" in due:
            reading(
                "ultrasonic",
                version("ultrasonic"),
                lambda: RangeScan(
                    stamp=now, sensor="ultrasonic", ranges=sim.read_ultrasonic().tolist()
                ),
            )
        if (arm := sim.arm) is not None and "joints" in due:
            reading(
                "joints",
                version("joints"),
                lambda: JointState(stamp=now, q=arm.q.tolist(), v=arm.velocity.tolist()),
            )
        if (g := sim.gripper) is not None and "gripper" in due:
            reading(
                "gripper",
                version("gripper"),
                lambda: GripperState(
                    stamp=now,
                    opening=g.opening,
                    moving=g.moving,
                    held=g.held,
                    opening_commanded=g.target > 0,
                ),
            )
        if ("camera" in due or triggered) and self.bus.has_subscribers(self._camera_key):
            self._camera(now, triggered)  # rendered only for someone
        if sim.sea is not None and "sea" in due:
            yoke, proximal = sim.sea.encoders()
            publish("sea", SEAReading(stamp=now, yoke=yoke.tolist(), proximal=proximal.tolist()))
            self._sea_sent[now] = time.monotonic_ns()
            if len(self._sea_sent) > 4096:
                for stamp in list(self._sea_sent)[:2048]:
                    del self._sea_sent[stamp]
        if "objects" in due:
            reading("objects", version("objects"), lambda: self._objects(now))
        if "truth" in due and (person := self.person_force()) is not None:
            publish("person", HumanForce(stamp=now, force=(person[0], person[1], person[2])))
        return ticked

    def _objects(self, now: int) -> ObjectPoses:
        """Every object's true pose."""
        assert self.sim is not None
        return ObjectPoses(
            stamp=now,
            objects=[
                ObjectPose(
                    name=name,
                    position=(float(pose[0, 3]), float(pose[1, 3]), float(pose[2, 3])),
                    quaternion=tuple(float(v) for v in matrix_to_quaternion(pose[:3, :3])),  # type: ignore[arg-type]
                )
                for name, pose in self.sim.object_poses().items()
            ],
        )

    def _version(self, stream: str) -> Hashable:
        """What a reading of ``stream`` reads, as a value that changes when it does.

        None: every reading is new (noisy encoders). The camera's changes with the base, the
        arm and the fingers (an object moves only with them).
        """
        sim = self.sim
        assert sim is not None
        base, arm, gripper = sim.base, sim.arm, sim.gripper
        if stream == "encoders":
            return None if base.model.noise > 0 else base.version
        if stream == "joints":
            return None if arm is None else arm.version
        if stream == "gripper":
            return None if gripper is None else gripper.version
        if stream in ("camera", "objects"):  # an object moves only with the arm and fingers
            arms = (arm.version if arm else 0, gripper.version if gripper else 0)
            return (base.version, *arms)
        return base.version  # truth, laser, ultrasonic

    def _reading(self, stream: str, version: Hashable, read: Callable[[], BaseModel]) -> None:
        """A reading made by ``read()``; one that repeats the last waits for the keepalive.

        ``version`` counts the changes of what it reads (None: every reading is new, as with
        noise): while it stands, the reading is not even made until the keepalive is due.
        """
        if self.keepalive <= 0:
            self.action.publish(stream, read())
            return
        now = self.sim_clock.now()
        last = self._versions.get(stream)
        if version is not None and last is not None and last.version == version:
            if now < self._repeat_due(last, now):
                return  # nothing changed, and it was said not long ago
        if self.action.publish_changed(stream, read(), self.keepalive) or last is None:
            self._versions[stream] = _Said(version, now, time.monotonic_ns())
        elif version != last.version:
            self._versions[stream] = last._replace(version=version)  # the same reading

    def _repeat_due(self, said: _Said, now: int) -> int:
        """[ns] of simulation time when a reading that repeats ``said`` may go out again.

        Once the keepalive has passed on both clocks (as :meth:`Action.publish_changed`
        counts it, and by the stamps alone while an agent joins): the wall clock's share is
        taken at the rate the world goes at.
        """
        keepalive = int(self.keepalive * 1e9)
        wall_left = 0 if self.action.joining() else said.wall + keepalive - time.monotonic_ns()
        wall_left = max(0, wall_left)
        return max(said.time + keepalive, now + int(wall_left * (self.speed or self._rate)))

    def _tick(self, now: int) -> None:
        """Publish the clock: its time, the rate it goes at, the next tick's time.

        A tick every ``1 / clock_rate`` of wall time at the expected rate (``speed``, or the
        measured one at speed 0), every ``1 / still_clock_rate`` while the world is still (the
        first step that stirs it ticks at once); in lock-step every :data:`LOCKSTEP_TICK`, and
        time stands still between ticks.
        """
        wall = time.monotonic_ns()
        if self._ticked is not None and wall - self._waited > self._ticked[1]:
            # the time waited for a late commander is left out: followers that went slower
            # for it would command later, and the world would wait longer (a spiral down)
            measured = (now - self._ticked[0]) / (wall - self._waited - self._ticked[1])
            self._rate += 0.3 * (measured - self._rate)
        self._ticked, self._waited = (now, wall), 0
        self._ticking_slow = False
        if self.lockstep_followers:
            rate, period = 0.0, LOCKSTEP_TICK
        else:
            rate = min(self.speed, self._rate) if self.speed > 0 else self._rate
            period = (self.speed or self._rate) / self.config.clock_rate
            if self.speed > 0 and self._quiet():  # nothing to follow closely
                self._ticking_slow = True
                period = self.speed / self.config.still_clock_rate
        steps = max(1, int(period * 1e9) // self.step_ns)
        self._next_tick = now + steps * self.step_ns
        tick = ClockTick(time=now, rate=max(0.0, rate), until=self._next_tick)
        self.bus.publish(self.bus.clock_key, tick)

    def _quiet(self) -> bool:
        """The world is still and no person plays: its clock may tick slowly."""
        sim = self.sim
        return sim is not None and sim.still and self.person_start is None

    def _camera(self, now: int, triggered: bool) -> None:
        """A frame at the camera's rate while the scene changes; else once a keepalive.

        A still scene's frame is a quiet reading (as :meth:`_reading` says the others); a
        trigger (VSA's, when it is asked where an object is) brings one at once whatever the
        scene. A frame is rendered anew only once the camera or an object has moved.
        """
        sim = self.sim
        assert sim is not None
        pose, objects = sim.camera_pose(), sim.object_poses()
        scene = np.concatenate([pose.ravel(), *(m.ravel() for m in objects.values())])
        last, said = self._last_frame, self._versions.get("camera")
        if triggered:
            self._frame_after = None
        if last is not None and np.array_equal(last[0], scene):
            if not triggered and said is not None and self.keepalive > 0:
                if now < self._repeat_due(said, now):
                    return  # a still scene, said not long ago
            frame = last[1].model_copy(update={"stamp": now})
        else:
            frame = self._render(now, pose, objects)
            self._last_frame = (scene, frame)
        self.action.publish("camera", frame)
        self._versions["camera"] = _Said(self._version("camera"), now, time.monotonic_ns())

    def _render(self, now: int, pose: np.ndarray, objects: dict[str, np.ndarray]) -> CameraImage:
        """The camera's frame of the scene now (``pose`` (4, 4), the objects' poses)."""
        sim = self.sim
        assert sim is not None
        image = self.renderer.render(pose, sim.world.objects, objects)
        # OpenCV writes BGR; converted whole, not through a strided view (0.9 of 3.7 ms a frame)
        ok, png = cv2.imencode(".png", cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        cam = self.renderer.camera
        frame = CameraImage(
            stamp=now,
            width=cam.width,
            height=cam.height,
            png_base64=base64.b64encode(png.tobytes()).decode(),
            world_M_camera=pose.ravel().tolist(),
            fx=cam.fx,
            fy=cam.fy,
            cx=cam.cx,
            cy=cam.cy,
        )
        return frame

    def _apply_commands(self) -> None:
        sim = self.sim
        assert sim is not None
        now = sim.time
        wheels = self._wheels.get()
        if (trigger := self._trigger.get()) is not self._last_trigger and trigger is not None:
            self._last_trigger = trigger  # a frame after its stamp, at once
            self._frame_after = trigger.stamp
        if wheels is not None and wheels is not self._last_wheels:
            if self._last_wheels is not None and wheels.stamp > self._last_wheels.stamp:
                self._periods.append(wheels.stamp - self._last_wheels.stamp)
                self._hold = 2 * statistics.median_low(self._periods)
            self._last_wheels, self._wheels_at = wheels, now
            sim.base.command_wheel_rates(np.array(wheels.rates))
            source = wheels.source_stamp
            if source is not None and source != self._last_source:
                self._last_source = source
                self.latency_sim.append(now - source)
                if (sent := self._sea_sent.get(source)) is not None:
                    self.latency_wall.append(time.monotonic_ns() - sent)
        # the motor driver's watchdog counts from the arrival, on its own clock: the command's
        # stamp is on its sender's, which in a wall-clock swarm is not the simulation's
        if self._last_wheels is None or now - self._wheels_at > self.command_timeout:
            sim.base.stop()
        # each command once, as it comes (a servo keeps its target); closing fingers that hold
        # nothing yet catch what comes between them, at each step until they stop
        if sim.arm is not None and (joints := self._joints.get()) is not self._applied["arm"]:
            self._applied["arm"] = joints
            if joints is not None and joints.times:  # late (a loaded bus): start on arrival,
                # where the arm is, rather than chase a point ahead off the path checked
                start = max(joints.stamp, now)
                sim.arm.follow(start, np.array(joints.times), np.array(joints.path))
            elif joints is not None:
                sim.arm.command_positions(np.array(joints.q))
        if sim.gripper is not None and (grip := self._gripper.get()) is not None:
            closing = grip.action == "close" and sim.gripper.moving and sim.gripper.held is None
            if grip is not self._applied["gripper"] or closing:
                self._applied["gripper"] = grip
                if grip.action == "open":
                    sim.open_gripper()
                else:
                    sim.close_gripper()
        if sim.sea is not None:
            if (yoke := self._yoke.get()) is not self._applied["yoke"]:
                self._applied["yoke"] = yoke
                if yoke is not None:
                    sim.sea.command_yoke(np.array(yoke.theta))
            person = self.person_force()
            if person is not None:  # the scripted person pushes in the world: into the delta
                c, s = np.cos(sim.base.pose.theta), np.sin(sim.base.pose.theta)
                sim.sea.apply_force(
                    np.array(
                        [c * person[0] + s * person[1], -s * person[0] + c * person[1], person[2]]
                    )
                )
            elif (force := self._force.get()) is not self._applied["force"]:
                self._applied["force"] = force
                if force is not None:
                    sim.sea.apply_force(np.array(force.force))
