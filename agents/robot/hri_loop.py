"""LARA's HRI loop: SEA encoders -> displacement and force -> control law -> LMRA's velocity mode.

Runs on its own thread, so that it keeps its rate whatever the agent's thread is doing, and
publishes the twist on ``lara/cmd_vel`` (LMRA's watchdog stops the base if these stop) and the
step on ``lara/hri``. Two ways of keeping time:

- wall time (a physical robot): a :class:`~agents.runtime.timing.RateLoop` at the configured
  rate; each step takes the newest SEA sample and the newest odometry;
- simulation time (the virtual robot, or a replayed log): one step per SEA sample, in order,
  at the sample's own stamp, with the heading of the newest odometry at least
  ``HEADING_DELAY`` older than the sample (waiting, briefly, until that one is known). The
  inputs of every step are then fixed by the recorded streams, not by thread timing, so a
  replay of a log through a live LARA reproduces its commands exactly. Staleness is read
  from the stamps too: a sample more than ``stale_after`` after the one before is stepped as
  stale (a protective stop); and when samples stop while the clock goes on, the loop steps
  on the last one as stale, once ``STALE_GRACE`` of wall time has passed without any. A loop
  more than ``CATCH_UP`` behind the clock with newer samples queued (a loaded machine) skips
  to the newest: its commands would reach LMRA older than its 200 ms watchdog, and stepping the
  backlog in turn kept it behind, the base stopped in the middle of a push.
"""

from __future__ import annotations

import queue
import sys
import threading
import time
from collections import deque

import numpy as np

from agents.control.hri import HRIController, HRIStep, Tare, at_mechanical_stop
from agents.runtime import Agent, RateLoop, SimClock
from kinematics import DeltaKinematics, UnreachableError
from kinematics.config import HRIConfig

from .streams import HRIState, OdometryReading, SEAReading, VelocityCommand, vector3

HEADING_DELAY = 20_000_000  # [ns] odometry used is at least this much older than the sample
# [s] of wall time without a sample before the clock alone says they are stale: zenoh-python
# runs each subscription's callbacks on a thread of its own, so the clock's can run ahead of
# the samples' (by tens of ms on a loaded machine) when nothing is missing
STALE_GRACE = 0.5
CATCH_UP = 150_000_000  # [ns] behind the clock, with newer samples queued: on to the newest


class HRILoop:
    """The collaborative mode's control loop of one agent."""

    def __init__(
        self,
        agent: Agent,
        delta: DeltaKinematics,
        config: HRIConfig,
        max_deflection: float,
        neutral: float,
        driver: str = "sim",
    ) -> None:
        """Configure; :meth:`start` subscribes and starts the thread.

        ``max_deflection`` [rad]: the springs' mechanical stop; ``neutral`` [rad]: the joints'
        rest angle, where the handle's stiffness is taken for the force input; ``driver``: the
        robot process whose ``sea`` stream it reads.
        """
        self.agent, self.delta, self.config, self.driver = agent, delta, config, driver
        self.max_deflection = max_deflection
        stiffness = delta.handle_stiffness(np.full(3, neutral))
        self.stiffness = float(stiffness[0, 0])  # [N/m] sideways, at rest (isotropic in x-y)
        self.controller = HRIController(config, self.stiffness)
        # the first still readings are the handle at rest (its weight): subtracted from then on
        self.tare = Tare(max(1, round(config.tare_time * config.rate)), limit=config.tare_limit)
        self.period = 1.0 / config.rate
        self.loop = RateLoop(
            agent.clock, self.period, self.step, f"{agent.name}-hri", config.priority
        )
        self.steps = 0
        self.last: SEAReading | None = None  # the newest sample, with its displacement and force
        self.sample_driven = isinstance(agent.clock, SimClock)
        self._last_stamp: int | None = None
        self._new_at = 0  # [ns] agent clock when the newest sample arrived
        self._samples: queue.SimpleQueue[SEAReading] = queue.SimpleQueue()
        self._headings: deque[tuple[int, float]] = deque(maxlen=512)  # (stamp, theta)
        self._headings_lock = threading.Lock()  # appended on the bus's thread, read on ours
        self.held = ""  # what LMRA's collision monitor holds back, from its odometry
        self._due = 0  # [ns] the next step's time (sample-driven)
        self._gone_at: int | None = None  # the newest odometry stamp when a wait ran out
        self.heading_waits_out = 0  # waits for odometry that ran out (its stream stopped)
        self.samples_skipped = 0  # queued samples passed over to catch up with the clock
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def start(self) -> None:
        """Subscribe to the SEA samples and odometry, start the loop."""
        bus = self.agent.bus
        sea, odom = bus.key(self.driver, "sea"), bus.key("lmra", "odom")
        self._new_at = self.agent.clock.now()
        # the interpreter hands the GIL over every 5 ms by default: a busy agent thread would
        # hold the loop that long; a tenth of the period keeps it on time
        sys.setswitchinterval(min(sys.getswitchinterval(), self.period / 10))
        if self.sample_driven:
            bus.subscribe(sea, SEAReading, lambda _key, reading: self._samples.put(reading))
            bus.subscribe(odom, OdometryReading, self._odometry)
            self._thread = threading.Thread(
                target=self._follow_samples, name=f"{self.agent.name}-hri", daemon=True
            )
            self._thread.start()
        else:
            self._sea = bus.latest(sea, SEAReading)
            self._odom = bus.latest(odom, OdometryReading)
            self.loop.start()

    def stop(self) -> None:
        """Stop the loop's thread."""
        self._stop.set()
        self.loop.stop()
        if self._thread is not None:
            self._thread.join(1.0)

    # -- wall time ---------------------------------------------------------------------------

    def step(self) -> None:
        """One period of the rate loop: the newest sample and odometry."""
        now = self.agent.clock.now()
        reading = self._sea.get()
        if reading is None:
            return  # nothing to act on yet: LMRA's watchdog keeps the base still
        if reading.stamp != self._last_stamp:
            self._last_stamp, self._new_at = reading.stamp, now
        fresh = now - self._new_at <= int(self.config.stale_after * 1e9)
        odom = self._odom.get()
        self.held = "" if odom is None else odom.held
        self._step(reading, now, fresh, 0.0 if odom is None else float(odom.theta))

    # -- simulation time ---------------------------------------------------------------------

    def _odometry(self, _key: str, reading: OdometryReading) -> None:
        with self._headings_lock:
            self._headings.append((reading.stamp, reading.theta))
        self.held = reading.held  # the base's collision monitor, shown in the HRI state

    def heading_known(self, stamp: int, patience: float = 0.5) -> None:
        """Wait (``patience`` [s] of wall time at most) until :meth:`heading_at` is settled.

        It is once an odometry reading newer than ``stamp - HEADING_DELAY`` has come (readings
        of one key arrive in order): the heading a step uses then depends on the stamps of the
        streams only, not on which arrived first. Not waited for before the first reading, nor
        again after a wait ran out, until a new reading comes (the stream has stopped).
        """
        limit = time.monotonic() + patience
        while not self._stop.is_set():
            newest = self._headings[-1][0] if self._headings else None
            if newest is None or newest > stamp - HEADING_DELAY or newest == self._gone_at:
                return
            if time.monotonic() > limit:
                self._gone_at = newest
                self.heading_waits_out += 1
                return
            time.sleep(0.0005)

    def heading_at(self, stamp: int) -> float:
        """The newest odometry heading at least HEADING_DELAY older than ``stamp`` [rad]."""
        with self._headings_lock:
            headings = tuple(self._headings)
        for odom_stamp, theta in reversed(headings):
            if odom_stamp <= stamp - HEADING_DELAY:
                return float(theta)
        return 0.0

    def _follow_samples(self) -> None:
        period = int(self.period * 1e9)
        stale = int(self.config.stale_after * 1e9)
        last: SEAReading | None = None
        arrived = time.monotonic()  # [s] wall, when ``last`` was taken
        while not self._stop.is_set():
            try:
                reading = self._samples.get(timeout=0.01)
            except queue.Empty:
                now = self.agent.clock.now()
                if (
                    last is not None
                    and now - last.stamp > stale
                    and time.monotonic() - arrived > STALE_GRACE
                    and self._samples.empty()
                ):
                    try:
                        self._step(last, now, False, self.heading_at(now))
                    except Exception:  # noqa: BLE001 - the loop outlives a bad step; counted
                        self.loop.failed()
                continue
            arrived = time.monotonic()
            hole = last is not None and reading.stamp - last.stamp > stale
            while not self._samples.empty() and self.agent.clock.now() - reading.stamp > CATCH_UP:
                newer = self._samples.get_nowait()  # commands this late LMRA would not follow
                hole = hole or newer.stamp - reading.stamp > stale
                reading = newer
                self.samples_skipped += 1
            last = reading
            if reading.stamp < self._due:
                continue  # faster samples than the loop's rate
            self._due = reading.stamp + period - period // 10  # a little slack for jitter
            self.loop.lateness.append(self.agent.clock.now() - reading.stamp)  # behind the robot
            self.heading_known(reading.stamp)  # so that the step's inputs do not race
            try:
                self._step(reading, reading.stamp, not hole, self.heading_at(reading.stamp))
            except Exception:  # noqa: BLE001
                self.loop.failed()

    # -- both ----------------------------------------------------------------------------------

    def _step(self, reading: SEAReading, now: int, fresh: bool, heading: float) -> None:
        """Controller and publications for one sample at time ``now`` [ns]."""
        yoke, proximal, stamp = np.array(reading.yoke), np.array(reading.proximal), reading.stamp
        try:
            displacement = self.delta.displacement(yoke, proximal)
            force = self.delta.sea_force(yoke, proximal)
        except (UnreachableError, np.linalg.LinAlgError, ValueError):
            displacement = force = np.full(3, np.nan)  # the controller stops on it
        finite = bool(np.isfinite(displacement).all() and np.isfinite(force).all())
        if finite:  # LARA's sea stream: the kinematics of the encoders, untared
            raw = {"displacement": vector3(displacement), "force": vector3(force)}
            self.last = reading.model_copy(update=raw)
        taring = ""
        if not self.tare.done:
            taring = self.tare.add(displacement, force)
            if self.tare.done:
                self.agent.activity = f"collaborating; {self.tare.describe()}"
        displacement, force = self.tare.apply(displacement, force)
        if taring:
            result = HRIStep(np.zeros(3), True, taring)
        else:
            result = self.controller.step(
                displacement,
                force,
                heading,
                self.period,
                fresh,
                at_mechanical_stop(self.delta, yoke, proximal, self.max_deflection),
            )
        vx, vy, wz = (float(v) for v in result.twist)
        agent = self.agent
        agent.action.publish(
            "cmd_vel",
            VelocityCommand(
                stamp=now, vx=vx, vy=vy, wz=wz, source_stamp=stamp, stop=result.stopped
            ),
        )
        d, f = (  # what the laws were given: tared
            vector3(displacement if finite else np.zeros(3)),
            vector3(force if finite else np.zeros(3)),
        )
        agent.action.publish(
            "hri",
            HRIState(
                stamp=now,
                source_stamp=stamp,
                displacement=d,
                force=f,
                heading=heading,
                twist=(vx, vy, wz),
                stopped=result.stopped,
                reason=result.reason or self.held,
            ),
        )
        self.steps += 1
