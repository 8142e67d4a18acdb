"""The HRI loop's pure part: SEA displacement and force in, a safe body twist out.

what the laws read -> deadband -> translation law + rotation law -> speed and acceleration
limits -> protective stop. The laws read, by ``input``, either the measured push over the
handle's sideways stiffness at rest, -F / k_h [m] (``force``: along the push, whatever the
delta's pose), or the paper's displacement (``displacement``: off the push by up to 5 deg where
the delta is not symmetric, at large deflections).

The protective stop latches on one of four named causes: ``force limit`` (the measured force
above ``force_limit``, ISO/TS 15066: 140 N quasi-static for the hand), ``saturation`` (a spring
at its end stop or a link at its limit: the force is then more than the springs can tell),
``non-finite`` and ``stale`` readings. It clears once the readings are fresh and finite and the
handle is back within the deadband (let go), and the laws start again from rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from agents.control.limits import MotionLimits, TwistLimiter
from agents.errors import InvalidValueError
from kinematics import DeltaKinematics
from kinematics.config import HRIConfig
from kinematics.frames import wrap_angle

from .laws import (
    PI,
    NoRotation,
    OrientationHold,
    P,
    RotationLaw,
    SwitchedPI,
    TranslationLaw,
    ZRotation,
)


def at_mechanical_stop(
    delta: DeltaKinematics,
    yoke: np.ndarray,
    proximal: np.ndarray,
    max_deflection: float,
    margin: float = 0.01,
) -> bool:
    """A spring within ``margin`` [rad] of its end stop, or a link within it of its limit."""
    return bool(
        (np.abs(np.asarray(yoke) - proximal) >= max_deflection - margin).any()
        or (np.asarray(proximal) <= delta.lower + margin).any()
        or (np.asarray(proximal) >= delta.upper - margin).any()
    )


@dataclass(frozen=True)
class HRIStep:
    """One step's outcome: the twist [m/s, m/s, rad/s] and why it is what it is."""

    twist: np.ndarray  # (3,) vx, vy, wz, limited
    stopped: bool  # a protective stop holds the base
    reason: str = ""  # why the stop


def translation_law(config: HRIConfig) -> TranslationLaw:
    """The configured translation law."""
    if config.translation == "p":
        return P(config.kp)
    if config.translation == "pi":
        return PI(config.kp, config.ki)
    return SwitchedPI(config.kp, config.ki, ki_decay=config.ki_decay, e_tol=config.e_tol)


def rotation_law(config: HRIConfig) -> RotationLaw:
    """The configured rotation law."""
    if config.rotation == "z":
        return ZRotation(config.kp_rotation, config.deadband)
    if config.rotation == "orientation_hold":
        return OrientationHold(
            config.hold_time, config.kp_heading, math.radians(config.hold_tolerance)
        )
    return NoRotation()


@dataclass
class HRIController:
    """Deadband, laws, limits and the protective stop, stepped at the loop's rate."""

    config: HRIConfig
    stiffness: float | None = None  # [N/m] the handle's sideways stiffness at rest (force input)
    translation: TranslationLaw = field(init=False)
    rotation: RotationLaw = field(init=False)
    limiter: TwistLimiter = field(init=False)
    stopped: bool = False
    reason: str = ""
    stops: int = 0
    heading: float | None = None  # [rad] at the last step

    def __post_init__(self) -> None:
        c = self.config
        if c.input == "force" and not (self.stiffness is not None and self.stiffness > 0):
            raise InvalidValueError("the force input needs the handle's stiffness > 0 [N/m]")
        self.translation = translation_law(c)
        self.rotation = rotation_law(c)
        self.limiter = TwistLimiter(MotionLimits.of_hri(c))

    def step(
        self,
        displacement: np.ndarray,
        force: np.ndarray,
        heading: float,
        dt: float,
        fresh: bool = True,
        at_stop: bool = False,
    ) -> HRIStep:
        """One period of the loop.

        Args: displacement (3,) [m] and force (3,) [N] of the handle in the base frame (the
        springs' force on the platform: a push reads as its opposite), tared; the base's
        heading [rad] (odometry), ``dt`` [s], ``fresh``: the reading is new enough,
        ``at_stop``: a joint is at a mechanical stop (the springs measure no more).
        """
        c = self.config
        d = np.asarray(displacement, dtype=float)
        f = np.asarray(force, dtype=float)
        problem = ""
        if not (
            d.shape == (3,) and f.shape == (3,) and np.isfinite(d).all() and np.isfinite(f).all()
        ):
            problem = "non-finite: an SEA reading is not a number"
        elif not fresh:
            problem = f"stale: no SEA reading for {c.stale_after * 1e3:.0f} ms"
        elif at_stop:
            problem = (
                "saturation: the handle is at a mechanical stop, the force is beyond what the "
                "springs measure"
            )
        elif float(np.linalg.norm(f)) > c.force_limit:
            problem = (
                f"force limit: {np.linalg.norm(f):.0f} N measured, above the limit "
                f"{c.force_limit:.0f} N"
            )
        if problem:
            return self._stop(problem)
        if c.input == "force":
            assert self.stiffness is not None
            d = -f / self.stiffness  # [m] along the push
        if self.stopped:
            if float(np.linalg.norm(d)) > c.deadband:
                return HRIStep(np.zeros(3), True, self.reason)  # until the handle is let go
            self.stopped, self.reason = False, ""
        if self.heading is not None:
            self.translation.turned(wrap_angle(heading - self.heading))
        self.heading = heading
        planar = d[:2] if math.hypot(d[0], d[1]) > c.deadband else np.zeros(2)
        velocity = self.translation.step(planar, dt)
        wz = self.rotation.step(d, heading, dt)
        wanted = np.array([velocity[0], velocity[1], wz])
        twist = self.limiter(wanted, dt)
        self.translation.saturated(velocity, twist[:2])
        return HRIStep(twist, False)

    def _stop(self, reason: str) -> HRIStep:
        if not self.stopped:
            self.stops += 1
        self.stopped, self.reason = True, reason
        self.translation.reset()
        self.rotation.reset()
        self.limiter.reset()  # a protective stop: zero at once, no ramp
        return HRIStep(np.zeros(3), True, reason)
