"""Runs of a mission: start the swarm, hand the mission over, watch, report, stop.

:class:`MissionRun` starts the virtual robot and the agents (one process each), records every
message (MCAP), hands a grasp to SA (or plays a collaborative mission's scripted person, or
waits idle for a REPL), watches every message into an inbox and the simulator's ground truth,
and returns a :class:`~agents.mission.report.MissionReport`; a collaborative run also keeps
its HRI :class:`~agents.mission.trace.Trace`.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, wait
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from agents.errors import AgentError, NoReply, ReplyError, SwarmStartError
from agents.logs import Recorder
from agents.robot.protocol import (
    ASIDES,
    FIG6,
    TASK_ARROWS,
    AbortMission,
    MissionAccomplished,
    MissionImpossible,
    PersonStarted,
    ProtectiveStop,
    StartPerson,
)
from agents.robot.streams import (
    Contact,
    GripperState,
    GroundTruth,
    HRIState,
    HumanForce,
    JointState,
    ObjectPoses,
    OdometryReading,
)
from agents.runtime import (
    Bus,
    Envelope,
    SimClock,
    Status,
    StatusRequest,
    Swarm,
    expect_reply,
)

from .file import CollaborateTask, GraspTask, Mission
from .report import MessageRecord, MissionReport, Outcome
from .steps import StepWatch
from .swarm import swarm_for
from .trace import Trace
from .truth import Truth
from .view import RobotView, SceneDescription

SIM = "sim"  # the simulator's name in a mission's swarm (its streams: mm/<robot>/sim/*)
START_TIMEOUT = 20.0  # [s] without progress while the swarm comes alive and hears its inputs
LOST_AFTER = 0.8  # [s] of silence before the launcher's directory calls an agent lost
QUIET = 100_000_000  # [ns] of robot time without a new ground truth: nothing changed
WATCH_PERIOD = 0.05  # [s] between two looks at the agents while a mission runs


class MissionRun:
    """One run of a mission: start, hand over, watch, report, stop.

    ``on_message(record)`` and ``on_event(agent, text)`` (join, loss, activity) are called
    from transport threads as things happen, for live progress.
    """

    def __init__(
        self,
        mission: Mission,
        run_dir: Path,
        *,
        speed: float | None = None,
        profile: str = "local",
        log: Path | None = None,
        trace: Path | None = None,
        idle: bool = False,
        endpoint: str | None = None,
        on_message: Callable[[MessageRecord], None] | None = None,
        on_event: Callable[[str, str], None] | None = None,
    ) -> None:
        """Configure: nothing starts before :meth:`run`.

        ``on_swarm`` hooks run once the swarm is up, before the mission is handed over (a
        live view starts there).
        """
        self.mission, self.run_dir = mission, run_dir
        self.spec = swarm_for(mission, speed, profile)
        self.scene = SceneDescription.of_mission(mission, self.spec)
        self.on_swarm: list[Callable[[Swarm], None]] = []
        self.speed = self.spec.agent("sim").settings["speed"]
        self.log_path = log
        self.trace_path = trace
        self.idle, self.endpoint = idle, endpoint
        self.on_message, self.on_event = on_message, on_event
        self.clock = SimClock()
        self.truth = Truth()
        self.trace = Trace(self.truth)
        self.records: list[MessageRecord] = []
        self.bus_messages = 0  # everything on mm/<robot>/** while the mission ran
        self.collisions = 0  # the simulator's contacts
        self.arm_collisions = 0  # the simulator's arm contacts
        self.arm_out_driving = 0  # the simulator's: the base drove with the arm out
        self.drops = 0  # the simulator's: objects let go that fell to rest
        self._lock = threading.Lock()
        self.recorder: Recorder | None = None
        self.swarm: Swarm | None = None
        self.stop_requested = threading.Event()
        self.conversation_id = ""  # the mission's, once handed over
        self.ended_at: float | None = None  # time.monotonic() when the outcome was known
        self.accomplished: MissionAccomplished | None = None
        self.running = False  # events are reported while True
        self.clock_owners = tuple(n for n, owns in self.spec.clock_owners().items() if owns)
        self.stopped_at: float | None = None  # time.monotonic() of the protective stop, if any
        self.steps = (
            None
            if mission.task is None
            else StepWatch(mission.task, mission.file.world, self._step_failed)
        )

    def _spec_path(self) -> Path:
        self.run_dir.mkdir(parents=True, exist_ok=True)
        path = self.run_dir / "swarm.yaml"
        path.write_text(self.spec.model_dump_json(indent=2), encoding="utf-8")  # JSON is YAML
        self.scene.write(self.run_dir / "scene.json")  # what `mobman view` shows of the run
        return path

    def _inbox(self, key: str, payload: bytes) -> None:
        try:
            envelope = Envelope.from_json(payload)
        except ValidationError:
            return  # the receiver answers and counts it
        kind = envelope.content.kind
        conversation = envelope.conversation_id
        in_mission = conversation == self.conversation_id or (
            self.idle and not conversation.endswith(ASIDES)  # missions from a REPL
        )
        if self.steps is not None and conversation == self.conversation_id:
            self.steps.on_message(envelope)
        record = MessageRecord(
            FIG6.get(kind, TASK_ARROWS.get(kind, "")) if in_mission else "",
            kind,
            envelope.performative.value,
            envelope.sender,
            envelope.receiver,
            envelope.stamp,
            envelope.conversation_id,
            envelope.clock,
        )
        with self._lock:
            self.records.append(record)
        if self.on_message is not None:
            self.on_message(record)

    def _record(self, bus: Bus) -> None:
        """Record every message from before the agents start until after they have exited."""
        assert self.log_path is not None and self.swarm is not None
        self.recorder = Recorder(
            bus,
            self.log_path,
            translator=RobotView(self.scene, SIM),
            metadata=self.scene.metadata(),
        ).start()
        self.swarm.before_close.append(self.recorder.stop)

    def _step_failed(self, reason: str) -> None:
        """The truth refutes a step the agents call done: SA ends the mission (stopping)."""
        self._event(SIM, reason)
        if self.swarm is not None and self.swarm.bus is not None:
            try:
                self.swarm.bus.tell("sa", AbortMission(reason=reason[:500]))
            except AgentError:
                pass  # the bus is closing

    def _contact(self, _key: str, contact: Contact) -> None:
        if self.steps is not None:
            self.steps.on_contact(_key, contact)
        if contact.drops > self.drops:
            self._event(SIM, f"{contact.dropped} dropped")
        self.drops = max(self.drops, contact.drops)
        if contact.contacts > self.collisions:
            at = f"({contact.x:.2f}, {contact.y:.2f})"
            self._event(SIM, f"contact at {at}: the base hit an obstacle")
        if contact.arm_contacts > self.arm_collisions:
            self._event(SIM, f"arm contact: {contact.what}")
        self.collisions = max(self.collisions, contact.contacts)
        self.arm_collisions = max(self.arm_collisions, contact.arm_contacts)
        if contact.arm_out_driving > self.arm_out_driving:
            self._event(SIM, "the base drives with the arm out of its footprint")
        self.arm_out_driving = max(self.arm_out_driving, contact.arm_out_driving)

    def _recorded(self) -> int:
        """Messages the recorder has received so far (0 without one)."""
        return 0 if self.recorder is None else self.recorder.received

    def _count(self, _key: str, _payload: bytes) -> None:
        if self.running:
            self.bus_messages += 1

    def _event(self, agent: str, text: str) -> None:
        if self.running and self.on_event is not None:
            self.on_event(agent, text)

    def start(self) -> None:
        """Start the swarm and wait until every agent is alive and the streams flow."""
        swarm = self.swarm = Swarm(
            self.spec,
            self._spec_path(),
            log_dir=self.run_dir,
            clock=self.clock,
            endpoint=self.endpoint,
            patience=LOST_AFTER,
        )
        if self.log_path is not None:
            swarm.on_bus.append(self._record)
        summary = swarm.start(timeout=START_TIMEOUT)
        bus = swarm.bus
        assert bus is not None and swarm.directory is not None
        swarm.directory.on_leave(lambda name, why: self._event(name, f"lost ({why})"))
        if summary.died is not None:
            raise SwarmStartError(str(summary.died))
        if summary.alive_after is None:
            missing = sorted(set(summary.agents) - swarm.alive())
            raise SwarmStartError(
                f"agents did not come alive ({START_TIMEOUT} s without progress): {missing}"
            )
        if summary.waiting:
            raise SwarmStartError(
                f"agents without their inputs ({START_TIMEOUT} s without progress): "
                f"{summary.waiting_text()}"
            )
        self.clock.attach(bus)
        bus.subscribe(bus.key(SIM, "truth"), GroundTruth, self.truth.on_pose)
        bus.subscribe(bus.key(SIM, "joints"), JointState, self.truth.on_joints)
        bus.subscribe(bus.key(SIM, "gripper"), GripperState, self.truth.on_gripper)
        bus.subscribe(bus.key(SIM, "contact"), Contact, self._contact)
        if self.steps is not None:
            bus.subscribe(bus.key(SIM, "objects"), ObjectPoses, self.steps.on_objects)
        swarm.directory.on_activity(self._event)  # the directory reads the heartbeats already
        if self.mission.collaborative:
            bus.subscribe(bus.key("lara", "hri"), HRIState, self.trace.on_step)
            bus.subscribe(bus.key(SIM, "person"), HumanForce, self.trace.on_person)
        odom = threading.Event()
        first_odom = bus.subscribe(bus.key("lmra", "odom"), OdometryReading, lambda *_: odom.set())
        bus.subscribe_raw(bus.inbox_of("*"), self._inbox)
        if self.recorder is None:  # the recorder counts what it gets: one subscription, not two
            bus.subscribe_raw(bus.all_keys, self._count)
        for hook in self.on_swarm:
            hook(swarm)
        deadline = time.monotonic() + 10.0
        arm = not self.mission.collaborative
        while time.monotonic() < deadline and not (
            odom.is_set() and (self.truth.q is not None or not arm) and self.truth.pose is not None
        ):
            time.sleep(0.02)
        bus.release(first_odom)  # the streams flow: its 50 readings a second are not wanted

    def run(self) -> MissionReport:
        """Start, run the mission to its outcome, stop; the report."""
        wall0 = time.monotonic()
        report = MissionReport(self.mission.file.name, Outcome.FAILED, "")
        try:
            try:
                self.start()
            except SwarmStartError as exc:  # a line for the user; the others stop (finally)
                report.reason = str(exc)
                return report
            assert self.swarm is not None
            report.alive_after_s = self.swarm.summary.alive_after
            report.ready_after_s = self.swarm.summary.ready_after
            sim0, wall_mission = self.clock.now(), time.monotonic()
            cpu0 = self.swarm.cpu_seconds()
            recorded0 = self._recorded()
            try:
                if self.idle:
                    outcome, reason = self._wait_idle()
                elif self.mission.collaborative:
                    outcome, reason = self._collaborate()
                else:
                    outcome, reason = self._hand_over()
            finally:
                self.running = False
                self.ended_at = time.monotonic()
            report.outcome, report.reason = outcome, reason
            cpu1 = self.swarm.cpu_seconds()
            if self.recorder is not None:
                self.bus_messages = self._recorded() - recorded0
            report.cpu_s = {n: round(c - cpu0[n], 3) for n, c in cpu1.items() if n in cpu0}
            if outcome not in (Outcome.ACCOMPLISHED, Outcome.IMPOSSIBLE):  # refused: never moved
                self._protective_stop(f"the launcher: {outcome.value}: {reason}")
            report.duration_s = {
                "sim": (self.clock.now() - sim0) * 1e-9,
                "wall": time.monotonic() - wall_mission,
                "wall_total": time.monotonic() - wall0,
            }
            self._settle()
            if self.mission.collaborative:
                report.hri = self._hri_figures()
        finally:
            self.stop()
        with self.truth.lock:
            pose = self.truth.pose
            if pose is not None:
                report.final_base_pose = {"x": pose.x, "y": pose.y, "theta": pose.theta}
            report.base_travel_m = self.truth.travel
            report.arm_travel_rad = self.truth.arm_travel
        held = None if self.truth.gripper is None else self.truth.gripper.held
        report.held = held
        task = self.mission.file.mission
        report.object_grasped = isinstance(task, GraspTask) and held == task.object
        with self._lock:
            kept = [
                r for r in self.records if r.kind not in ("StatusRequest", "Status", "Shutdown")
            ]
        # causal order: arrival at an observer is not (a relay may overtake what it relays)
        report.messages = sorted(kept, key=lambda r: r.clock)
        report.bus_messages = self.bus_messages
        report.collisions = self.collisions
        report.arm_collisions = self.arm_collisions
        report.arm_out_driving = self.arm_out_driving
        report.drops = self.drops
        if self.steps is not None:
            report.steps = self.steps.records()
        if self.accomplished is not None:
            report.vision_correction_m = self.accomplished.correction
            report.final_q = self.accomplished.q
        if self.swarm is not None:
            report.lost = list(self.swarm.summary.lost)
        return report

    def _dead_agent(self, names: tuple[str, ...] | None = None) -> str | None:
        """An agent (of ``names``, default all) whose process exited or that is lost.

        The launcher's directory waits LOST_AFTER of silence, so a busy moment (a slow
        start) is not taken for a death.
        """
        swarm = self.swarm
        assert swarm is not None
        for name, process in swarm.processes.items():
            if names is not None and name not in names:
                continue
            if process.poll() is not None:
                why = next((w for n, w in swarm.summary.lost if n == name), "exited")
                return f"{name} lost ({why}; exit code {process.returncode})"
        alive = swarm.alive()
        for name, why in swarm.summary.lost:
            if (names is None or name in names) and name not in alive:
                return f"{name} lost ({why})"
        return None

    def _wait_idle(self) -> tuple[Outcome, str]:
        """No mission of its own: run until stopped (missions come from a REPL)."""
        self.running = True
        assert self.swarm is not None
        if self.on_event is not None:
            where = self.swarm.endpoint[0]
            self.on_event("launcher", f"idle: missions from `mobman repl --connect {where}`")
        while not self.stop_requested.wait(0.1):
            if (dead := self._dead_agent()) is not None:
                return Outcome.FAILED, dead
        return Outcome.IDLE, "stopped by the user"

    def _collaborate(self) -> tuple[Outcome, str]:
        """Start the scripted person; wait (robot clock) until it is done and the base rests."""
        swarm = self.swarm
        assert swarm is not None and swarm.bus is not None
        task = self.mission.file.mission
        assert isinstance(task, CollaborateTask)
        self.running = True
        if (untared := self._wait_tared()) is not None:
            return untared
        try:
            started = expect_reply(swarm.bus.ask(SIM, StartPerson(), 10.0), PersonStarted)
        except (ReplyError, NoReply) as exc:
            return Outcome.FAILED, f"the simulator did not start the person: {exc}"
        self.trace.start(started)
        end = started.stamp + int((started.duration + task.settle) * 1e9)
        wall_limit = (
            time.monotonic() + (started.duration + task.settle) / max(self.speed, 0.05) * 4 + 20
        )
        while self.clock.now() < end:
            if self.stop_requested.is_set():
                return Outcome.ABORTED, "stopped by the user"
            if (dead := self._dead_agent()) is not None:
                return Outcome.FAILED, dead
            if time.monotonic() > wall_limit:
                return Outcome.FAILED, "the robot's clock stopped advancing"
            time.sleep(WATCH_PERIOD)
        peak = self.trace.peak_speed()
        return Outcome.ACCOMPLISHED, (
            f"the person's profile played ({started.duration:.1f} s); peak speed {peak:.3f} m/s, "
            f"{self.trace.stops()} protective stop(s)"
        )

    def _wait_tared(self, timeout: float = 10.0) -> tuple[Outcome, str] | None:
        """Wait (wall ``timeout`` [s] at most) until LARA has tared the handle; the end, if not.

        The person starts after the tare, as a person takes the handle once the robot says it
        is ready: a push during the tare would be taken for the handle's rest.
        """
        assert self.swarm is not None and self.swarm.bus is not None
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.stop_requested.is_set():
                return Outcome.ABORTED, "stopped by the user"
            if (dead := self._dead_agent()) is not None:
                return Outcome.FAILED, dead
            try:
                status = expect_reply(self.swarm.bus.ask("lara", StatusRequest(), 2.0), Status)
                if status.counters.get("hri_tared", 1):
                    return None
            except (ReplyError, NoReply):
                pass
            time.sleep(0.02)
        why = f"LARA did not tare the handle within {timeout:.0f} s (was it still?)"
        return Outcome.FAILED, why

    def _hri_figures(self) -> dict[str, Any]:
        """The HRI loop's lateness and the encoder-to-wheel latency, from LARA and the sim."""
        assert self.swarm is not None and self.swarm.bus is not None
        figures: dict[str, Any] = {
            "steps": len(self.trace.rows),
            "peak_speed": self.trace.peak_speed(),
            "stops": self.trace.stops(),
            "releases": self.trace.releases,
        }
        for name in ("lara", SIM):
            try:
                status = expect_reply(self.swarm.bus.ask(name, StatusRequest(), 5.0), Status)
            except (ReplyError, NoReply):
                continue
            figures.update({k: v for k, v in status.counters.items() if k.startswith("hri_")})
        return figures

    def _settle(self, timeout: float = 3.0) -> None:
        """Wait (wall ``timeout`` [s] at most) until the base is at rest: the final pose is.

        At rest: three readings of zero speed, or one that nothing has followed for
        :data:`QUIET` of robot time (the simulator repeats an unchanged reading only now and
        then).
        """
        deadline = time.monotonic() + timeout
        time.sleep(0.1)
        while time.monotonic() < deadline:
            with self.truth.lock:
                speeds = self.truth.speeds[-3:]
            if speeds and abs(speeds[-1][1]) < 1e-6:
                if len(speeds) == 3 and all(abs(v) < 1e-6 for _, v in speeds):
                    return
                if self.clock.now() - speeds[-1][0] > QUIET:
                    return
            time.sleep(0.02)

    def _hand_over(self) -> tuple[Outcome, str]:
        swarm = self.swarm
        assert swarm is not None and swarm.bus is not None
        bus = swarm.bus
        self.conversation_id = f"{self.mission.file.name}-{time.time_ns()}"
        self.running = True
        request = self.mission.task if self.mission.task is not None else self.mission.grasp()
        future: Future[Envelope] = bus.ask_async(
            "sa", request, self.mission.file.timeout, self.conversation_id
        )
        while not future.done():
            if self.stop_requested.is_set():
                return Outcome.ABORTED, "stopped by the user"
            if (dead := self._dead_agent(("sa",))) is not None:
                return Outcome.ABORTED, f"{dead}: the mission has no supervisor"
            if (dead := self._dead_agent(self.clock_owners)) is not None:
                return Outcome.FAILED, f"{dead}: the robot's clock stopped"
            bus.expire(self.clock.now())
            wait([future], timeout=WATCH_PERIOD)  # the outcome ends the wait at once
        try:
            reply = future.result()
        except NoReply as exc:
            return Outcome.FAILED, f"no outcome within the timeout: {exc}"
        content = reply.content
        if isinstance(content, MissionAccomplished):
            self.accomplished = content
            return Outcome.ACCOMPLISHED, "Mission accomplished"
        if isinstance(content, MissionImpossible):
            return Outcome.IMPOSSIBLE, content.reason
        return Outcome.FAILED, content.explanation()

    def _protective_stop(self, reason: str) -> None:
        """Before anything exits: LMRA brakes and LARA holds, whatever ended the mission."""
        swarm = self.swarm
        if swarm is None or swarm.bus is None:
            return
        alive = swarm.alive()
        for name in ("lmra", "lara"):
            if name in alive:
                try:
                    swarm.bus.tell(name, ProtectiveStop(reason=reason[:500]))
                except AgentError:
                    pass  # the bus is closing: the agents stop with it
        self.stopped_at = time.monotonic()

    def stop(self) -> None:
        """Stop every process (the log is finished once they have exited); write the trace."""
        if self.trace_path is not None and self.mission.collaborative:
            self.trace.write(self.trace_path)
        if self.swarm is not None:
            self.swarm.stop()


__all__ = ["MissionRun"]
