"""Robot config files: YAML into pydantic schemas; errors name the file, line and field."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Any, Literal, Self, TypeVar

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .errors import ConfigError

LengthUnit = Literal["m", "cm", "mm"]
AngleUnit = Literal["rad", "deg"]

LENGTH_SCALE: dict[str, float] = {"m": 1.0, "cm": 0.01, "mm": 0.001}
ANGLE_SCALE: dict[str, float] = {"rad": 1.0, "deg": math.pi / 180.0}

M = TypeVar("M", bound=BaseModel)


class Schema(BaseModel):
    """Base of every file schema: unknown keys are errors, numbers must be finite."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class MDHRow(Schema):
    """One row of a Modified-DH table (Khalil-Kleinfinger), in the table's units.

    ``theta`` is the joint variable's name for an actuated row, or the constant angle of a
    fixed row. Actuated rows carry limits; fixed rows carry none.
    """

    k: int = Field(ge=1)
    alpha: float
    d: float
    theta: float | str
    a: float
    q_min: float | None = None
    q_max: float | None = None

    @field_validator("theta", mode="before")
    @classmethod
    def _theta_number_or_name(cls, value: Any) -> Any:
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise ValueError("must be a number (fixed row) or a joint name (actuated row)")
        if isinstance(value, str):
            try:
                return float(value)
            except ValueError:
                if not value.isidentifier():
                    raise ValueError(f"joint name {value!r} must be an identifier") from None
        return value

    @property
    def actuated(self) -> bool:
        """True when theta is a joint variable."""
        return isinstance(self.theta, str)

    @model_validator(mode="after")
    def _limits(self) -> Self:
        if self.actuated:
            if self.q_min is None or self.q_max is None:
                raise ValueError(f"actuated row {self.k} needs q_min and q_max")
            if self.q_min > self.q_max:
                raise ValueError(f"q_min = {self.q_min} is greater than q_max = {self.q_max}")
        elif self.q_min is not None or self.q_max is not None:
            raise ValueError(f"fixed row {self.k} (theta = {self.theta}) takes no joint limits")
        return self


class MDHTable(Schema):
    """A Modified-DH table with the units it is written in."""

    length_unit: LengthUnit
    angle_unit: AngleUnit
    rows: list[MDHRow] = Field(min_length=1)

    @model_validator(mode="after")
    def _rows(self) -> Self:
        ks = [row.k for row in self.rows]
        if ks != list(range(1, len(ks) + 1)):
            raise ValueError(f"rows must be numbered k = 1..{len(ks)} in order, got {ks}")
        names = [row.theta for row in self.rows if row.actuated]
        if not names:
            raise ValueError("the table has no actuated row")
        if len(set(names)) != len(names):
            raise ValueError(f"joint names repeat: {names}")
        return self


class JointVelocities(Schema):
    """Joint limits, one per actuated joint: speeds [angle_unit/s] (or accelerations)."""

    angle_unit: AngleUnit
    values: list[float]

    @field_validator("values")
    @classmethod
    def _positive(cls, values: list[float]) -> list[float]:
        if any(v <= 0 for v in values):
            raise ValueError("every joint speed limit must be > 0")
        return values


class JointAngles(Schema):
    """Joint angles, one per actuated joint [angle_unit]."""

    angle_unit: AngleUnit
    values: list[float]

    def radians(self) -> np.ndarray:
        """(n,) [rad]."""
        return np.array(self.values) * ANGLE_SCALE[self.angle_unit]


class ArmConfig(Schema):
    """The serial arm: its MDH table, joint speed limits, the pose it drives in."""

    mdh: MDHTable
    max_velocity: JointVelocities | None = None
    max_acceleration: JointVelocities | None = None
    travel: JointAngles | None = Field(
        default=None,
        description="the arm's pose while the base drives: inside the footprint, clear",
    )

    @model_validator(mode="after")
    def _lengths(self) -> Self:
        n = sum(row.actuated for row in self.mdh.rows)
        for name in ("max_velocity", "max_acceleration", "travel"):
            limits = getattr(self, name)
            if limits is not None and len(limits.values) != n:
                raise ValueError(f"{name} has {len(limits.values)} values for {n} joints")
        return self

    def acceleration_limits(self) -> np.ndarray | None:
        """(n,) [rad/s^2], None if the file gives none."""
        a = self.max_acceleration
        return None if a is None else np.array(a.values) * ANGLE_SCALE[a.angle_unit]


class Mount(Schema):
    """A fixed pose: translation xyz and roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll))."""

    length_unit: LengthUnit
    angle_unit: AngleUnit
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def homogeneous(self) -> np.ndarray:
        """The pose as a (4, 4) matrix in SI units."""
        from .frames import rpy_to_matrix

        out = np.eye(4)
        out[:3, :3] = rpy_to_matrix(np.asarray(self.rpy) * ANGLE_SCALE[self.angle_unit])
        out[:3, 3] = np.asarray(self.xyz) * LENGTH_SCALE[self.length_unit]
        return out


class Footprint(Schema):
    """Axis-aligned rectangle of the base in its own frame R_B."""

    x: tuple[float, float]
    y: tuple[float, float]

    @model_validator(mode="after")
    def _ordered(self) -> Self:
        for name, (lo, hi) in (("x", self.x), ("y", self.y)):
            if lo >= hi:
                raise ValueError(f"footprint {name} = [{lo}, {hi}]: the first must be < second")
        return self


class BaseConfig(Schema):
    """What every wheeled base has: unit, height of its frame, wheels, encoders, footprint."""

    length_unit: LengthUnit
    height: float = Field(default=0.0, ge=0, description="height of O_B above the floor")
    wheel_radius: float = Field(gt=0)
    encoder_counts: int = Field(default=4096, gt=0, description="wheel encoder counts per rev")
    footprint: Footprint | None = None

    def si(self, value: float) -> float:
        """Convert a length of this section to metres."""
        return value * LENGTH_SCALE[self.length_unit]

    def footprint_m(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((x_min, x_max), (y_min, y_max)) [m] of the footprint (0.6 m square if none given)."""
        if self.footprint is None:
            return ((-0.3, 0.3), (-0.3, 0.3))
        fp = self.footprint
        return ((self.si(fp.x[0]), self.si(fp.x[1])), (self.si(fp.y[0]), self.si(fp.y[1])))


class DifferentialBaseConfig(BaseConfig):
    """A differential-drive base (RobuTER): two driving wheels on one axle through O_B."""

    type: Literal["differential"]
    half_track: float = Field(gt=0, description="L: half the distance between the wheels")


class MecanumBaseConfig(BaseConfig):
    """Four mecanum wheels (rollers at 45 deg, X layout) at (+-half_length, +-half_width)."""

    type: Literal["mecanum"]
    half_length: float = Field(gt=0)
    half_width: float = Field(gt=0)


class OmniBaseConfig(BaseConfig):
    """n omni wheels evenly spaced on a circle, driving tangentially."""

    type: Literal["omni"]
    base_radius: float = Field(gt=0, description="centre to wheel contact")
    n_wheels: int = Field(default=3, ge=3)


WheeledBaseConfig = Annotated[
    DifferentialBaseConfig | MecanumBaseConfig | OmniBaseConfig, Field(discriminator="type")
]


class GripperConfig(Schema):
    """A two-finger gripper."""

    length_unit: LengthUnit
    stroke: float = Field(gt=0, description="full opening between the fingers")
    stroke_time: float = Field(gt=0, description="[s] from open to closed")
    axis: Literal["x", "y"] = Field(
        default="y", description="the end-effector axis the fingers close along"
    )


class CameraConfig(Schema):
    """The camera on the gripper: its pose in the end-effector frame, pinhole intrinsics.

    Camera frame as OpenCV's: z along the optical axis, x right, y down (pixels).
    """

    mount: Mount = Mount(length_unit="m", angle_unit="deg", xyz=(0.0, -0.05, -0.15))
    width: int = Field(default=320, gt=0, description="[px]")
    height: int = Field(default=240, gt=0, description="[px]")
    fx: float = Field(default=300.0, gt=0, description="[px]")
    fy: float = Field(default=300.0, gt=0, description="[px]")
    cx: float = Field(default=160.0, description="[px]")
    cy: float = Field(default=120.0, description="[px]")
    rate: float = Field(default=2.0, gt=0, description="[Hz] frames")


class UltrasonicRingConfig(Schema):
    """Ultrasonic rangers evenly spaced in bearing on the footprint's border, facing out."""

    length_unit: LengthUnit = "m"
    angle_unit: AngleUnit = "deg"
    count: int = Field(default=24, ge=1, description="rangers (RobuTER: 24)")
    max_range: float = Field(default=3.0, gt=0, description="reading when nothing is nearer")
    min_range: float = Field(default=0.02, ge=0, description="readings below read as this")
    beam_width: float = Field(default=25.0, gt=0, description="full cone of one ranger")
    rays: int = Field(default=5, ge=1, description="rays cast per cone by a simulator")
    height: float = Field(default=0.25, gt=0, description="above the floor: sees what stands there")


class LaserConfig(Schema):
    """A planar laser scanner: beams from -fov/2 to +fov/2 every ``step`` (LMS200: 181)."""

    length_unit: LengthUnit = "m"
    angle_unit: AngleUnit = "deg"
    fov: float = Field(default=180.0, gt=0, le=360)
    step: float = Field(default=1.0, gt=0)
    max_range: float = Field(default=8.0, gt=0)
    mount: tuple[float, float, float] | None = Field(
        default=None, description="x, y, heading in R_B (default: mid front edge, ahead)"
    )
    height: float = Field(default=0.3, gt=0, description="above the floor: sees what stands there")


class CollisionMonitorConfig(Schema):
    """LMRA's collision monitor, below every command (on unless ``enabled: false``)."""

    enabled: bool = True
    length_unit: LengthUnit = "m"
    stop_margin: float = Field(
        default=0.03,
        gt=0,
        description="no motion toward an obstacle nearer than this (under the placements' "
        "clearance, 0.05 m: a New Position that clears by that is reached)",
    )
    time_to_collision: float = Field(
        default=1.0, gt=0, description="[s] slowed so that contact stays this far ahead"
    )


class SensorsConfig(Schema):
    """The base's range sensors (defaults: RobuTER's 24 ultrasonic rangers and a front laser)."""

    ultrasonic: UltrasonicRingConfig = UltrasonicRingConfig()
    laser: LaserConfig = LaserConfig()


class BoxShape(Schema):
    """A box: full ``size`` along its axes, centred at ``center``, turned by ``rpy``."""

    size: tuple[float, float, float] = Field(description="full lengths along x, y, z")
    center: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = Field(default=(0.0, 0.0, 0.0), description="[rad]")

    @field_validator("size")
    @classmethod
    def _positive(cls, size: tuple[float, float, float]) -> tuple[float, float, float]:
        if min(size) <= 0:
            raise ValueError(f"every side of a box must be > 0, got {size}")
        return size


class CollisionConfig(Schema):
    """The robot's collision shapes, in ``length_unit``; each default can be overridden.

    Defaults: a capsule of ``link_radius`` along each MDH link (``links`` sets one link's
    radius by its frame's name, ``link2``; 0 removes it); for the gripper, in the end-effector
    frame R_E (the tool point at its origin, approaching along z, the fingers closing along
    the gripper's ``axis``), a box round both fingers fully open (their tips at the tool point)
    and a box for the palm behind them; a box for the camera, in R_E, round the camera's mount;
    a box for the base over its footprint from the floor to ``deck`` (default: the height of
    the arm's mount). The boxes' sizes are given for fingers closing along y.
    """

    length_unit: LengthUnit = "m"
    margin: float = Field(
        default=0.02, ge=0, description="every commanded configuration clears everything by this"
    )
    approach_margin: float = Field(
        default=0.003,
        ge=0,
        description="the gripper's clearance of the surface under the object it grasps",
    )
    link_radius: float = Field(default=0.04, gt=0)
    links: dict[str, float] = Field(default_factory=dict, description="frame name -> radius")
    fingers: BoxShape = BoxShape(size=(0.015, 0.10, 0.05), center=(0.0, 0.0, -0.025))
    palm: BoxShape = BoxShape(size=(0.06, 0.10, 0.07), center=(0.0, 0.0, -0.085))
    camera: BoxShape | None = Field(
        default=None, description="default: 5 x 4 x 6 cm round the camera's mount"
    )
    deck: float | None = Field(default=None, gt=0, description="the base box's top above the floor")

    @field_validator("links")
    @classmethod
    def _radii(cls, links: dict[str, float]) -> dict[str, float]:
        bad = {name: r for name, r in links.items() if not (math.isfinite(r) and r >= 0)}
        if bad:
            raise ValueError(f"a link's radius must be >= 0 (0: no capsule), got {bad}")
        return links

    def si(self, value: float) -> float:
        """A length of this section in metres."""
        return value * LENGTH_SCALE[self.length_unit]


class MobileManipulatorConfig(Schema):
    """A mobile manipulator file such as ``configs/robuter_ulm.yaml``."""

    name: str
    arm: ArmConfig
    mount: Mount
    base: WheeledBaseConfig  # differential (the RobuTER), mecanum or omni
    gripper: GripperConfig
    camera: CameraConfig = CameraConfig()
    sensors: SensorsConfig = SensorsConfig()
    collision_monitor: CollisionMonitorConfig = CollisionMonitorConfig()
    collision: CollisionConfig = CollisionConfig()

    @model_validator(mode="after")
    def _footprint(self) -> Self:
        if self.base.footprint is None:
            raise ValueError("base.footprint is required for a mobile manipulator")
        return self


class DeltaConfig(Schema):
    """Delta geometry as radii (f base, e platform), arm lengths, leg angles, joint limits."""

    length_unit: LengthUnit
    angle_unit: AngleUnit
    f: float = Field(gt=0, description="centre of the base to a motor axis")
    e: float = Field(gt=0, description="centre of the platform to a forearm joint")
    rf: float = Field(gt=0, description="upper arm")
    re: float = Field(gt=0, description="forearm")
    leg_angles: tuple[float, float, float]
    theta_min: float
    theta_max: float
    neutral: float = Field(description="joint angle of the rest pose, all three legs")

    @model_validator(mode="after")
    def _limits(self) -> Self:
        if self.theta_min > self.theta_max:
            raise ValueError(
                f"theta_min = {self.theta_min} is greater than theta_max = {self.theta_max}"
            )
        if not self.theta_min <= self.neutral <= self.theta_max:
            raise ValueError(f"neutral = {self.neutral} is outside [theta_min, theta_max]")
        if self.re <= self.rf / 2:
            raise ValueError(f"re = {self.re} is too short for rf = {self.rf}")
        return self


class SEAConfig(Schema):
    """Series-elastic joints: spring, encoders, deflection range."""

    angle_unit: AngleUnit
    stiffness: float = Field(gt=0, description="[N m/rad] torsion spring per joint")
    encoder_counts_yoke: int = Field(gt=0, description="counts per revolution")
    encoder_counts_proximal: int = Field(gt=0, description="counts per revolution")
    max_deflection: float = Field(gt=0, description="mechanical stop of yoke - proximal")
    handle_mass: float = Field(
        default=0.0, ge=0, description="[kg] platform and handle, hanging on the springs"
    )


class HRIConfig(Schema):
    """Collaborative-mode settings; the HRI controllers read them (defaults: ISO-cited caps)."""

    rate: float = Field(default=500.0, gt=0, description="[Hz] control loop")
    translation: Literal["p", "pi", "switched_pi"] = "switched_pi"
    rotation: Literal["none", "z", "orientation_hold"] = "none"
    input: Literal["force", "displacement"] = Field(
        default="force",
        description="what the laws read: force, the measured push over the handle's sideways "
        "stiffness at rest [m] (along the push); displacement, the paper's position change",
    )
    kp: float = Field(default=2.0, ge=0, description="[1/s] (m/s per m)")
    ki: float = Field(default=1.0, ge=0, description="[1/s^2]")
    ki_decay: float = Field(default=2.0, ge=0, description="[1/s] switched PI, below e_tol")
    e_tol: float = Field(default=0.005, ge=0, description="[m]")
    kp_rotation: float = Field(default=10.0, ge=0, description="[rad/s per m]")
    hold_time: float = Field(default=1.0, gt=0, description="[s] orientation hold")
    deadband: float = Field(default=0.002, ge=0, description="[m]")
    max_speed: float = Field(default=0.25, gt=0, description="[m/s] ISO 10218-1 reduced speed")
    max_angular_speed: float = Field(default=0.5, gt=0, description="[rad/s]")
    max_acceleration: float = Field(
        default=2.0, gt=0, description="[m/s^2] quick enough to follow the hand"
    )
    force_limit: float = Field(default=140.0, gt=0, description="[N] ISO/TS 15066, hand")
    stale_after: float = Field(default=0.05, gt=0, description="[s] readings older stop")
    tare_time: float = Field(
        default=0.2, gt=0, description="[s] of still readings LARA tares the handle over"
    )
    tare_limit: float = Field(
        default=20.0, gt=0, description="[N] the most it tares (more: a hand on the handle)"
    )
    hold_tolerance: float = Field(
        default=10.0, gt=0, description="[deg] orientation hold: a direction held within this"
    )
    kp_heading: float = Field(default=2.0, gt=0, description="[1/s] orientation hold's turn")
    priority: int | None = Field(
        default=20, ge=1, le=99, description="real-time priority of the loop (None: normal)"
    )


class SEADeltaAMRConfig(Schema):
    """The SEA-delta on a holonomic AMR, such as ``configs/sea_delta_amr.yaml``."""

    name: str
    delta: DeltaConfig
    sea: SEAConfig
    base: WheeledBaseConfig
    mount: Mount
    hri: HRIConfig = HRIConfig()
    sensors: SensorsConfig = SensorsConfig()
    collision_monitor: CollisionMonitorConfig = CollisionMonitorConfig()


def _node_line(node: yaml.Node | None, loc: tuple[int | str, ...]) -> int | None:
    """1-based line of the YAML node at ``loc`` (or of its deepest existing ancestor).

    A step that is not a key of its mapping but that mapping's ``type`` is a tagged union's
    tag (``base.differential.half_track``): it stays at the mapping.
    """
    line = None if node is None else node.start_mark.line + 1
    for key in loc:
        if isinstance(node, yaml.MappingNode):
            entries = {getattr(k, "value", None): v for k, v in node.value}
            if str(key) not in entries and getattr(entries.get("type"), "value", None) == key:
                continue
            match = [v for k, v in node.value if getattr(k, "value", None) == str(key)]
            if not match:
                break
            node = match[0]
        elif isinstance(node, yaml.SequenceNode) and isinstance(key, int):
            if key >= len(node.value):
                break
            node = node.value[key]
        else:
            break
        line = node.start_mark.line + 1
    return line


def _field(loc: tuple[int | str, ...]) -> str:
    out = ""
    for key in loc:
        out += f"[{key}]" if isinstance(key, int) else (f".{key}" if out else str(key))
    return out or "(top level)"


def line_of(path: str | Path, loc: tuple[int | str, ...]) -> int | None:
    """The 1-based line of the entry at ``loc`` (keys and indices) in a YAML file."""
    try:
        node, _ = read_yaml(path)
    except ConfigError:
        return None
    return _node_line(node, loc)


def field_error(path: str | Path, loc: tuple[int | str, ...], message: str) -> ConfigError:
    """A ConfigError for the entry at ``loc`` of a file already read (line looked up)."""
    return ConfigError(str(path), line_of(path, loc), _field(loc), message)


MAX_FILE_BYTES = 1 << 20  # a robot, mission or swarm file: at most 1 MiB
MAX_DIGITS = 30  # of an integer in a file (Python refuses to parse 4300 and more)
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f]")


class _StrictLoader(yaml.SafeLoader):
    """YAML as a person writes it: a key twice in a mapping, or a 40-digit integer, is an error."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: dict[Any, int] = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, str | int | float | bool):
                continue  # an unhashable key: the SafeConstructor says so itself
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    "while reading a mapping",
                    node.start_mark,
                    f"duplicate key {key!r} (first at line {seen[key]})",
                    key_node.start_mark,
                )
            seen[key] = key_node.start_mark.line + 1
        return super().construct_mapping(node, deep)

    def construct_yaml_int(self, node: yaml.ScalarNode) -> int:
        digits = sum(c.isdigit() for c in str(node.value))
        if digits > MAX_DIGITS:
            raise yaml.constructor.ConstructorError(
                None, None, f"an integer of {digits} digits (at most {MAX_DIGITS})", node.start_mark
            )
        return super().construct_yaml_int(node)


_StrictLoader.add_constructor("tag:yaml.org,2002:int", _StrictLoader.construct_yaml_int)
# YAML 1.2's booleans: true and false only. YAML 1.1 also reads on, off, yes and no as booleans,
# which would turn a place's ``on: table`` into ``True: table`` (pydantic still reads "yes" or
# "on" as a boolean where a field is one)
_StrictLoader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF")
)
_StrictLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _StrictLoader.construct_mapping
)


def read_text(path: Path) -> str:
    """A configuration file's text: at most MAX_FILE_BYTES, UTF-8, no control characters.

    Raises:
        ConfigError: naming the file (and the line of a bad byte or character).
    """
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ConfigError(
                str(path), None, None, f"the file is {size} bytes; at most {MAX_FILE_BYTES}"
            )
        data = path.read_bytes()
    except OSError as exc:
        raise ConfigError(str(path), None, None, f"cannot read the file: {exc.strerror}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        column = exc.start - data.rfind(b"\n", 0, exc.start)
        byte = data[exc.start]
        raise ConfigError(
            str(path), line, None, f"not UTF-8: byte 0x{byte:02x} at column {column}"
        ) from None
    bad = _CONTROL.search(text)
    if bad is not None:
        line = text.count("\n", 0, bad.start()) + 1
        column = bad.start() - text.rfind("\n", 0, bad.start())
        code = ord(bad.group())
        raise ConfigError(
            str(path), line, None, f"a control character (U+{code:04X}) at column {column}"
        )
    return text


def read_yaml(path: str | Path) -> tuple[yaml.Node | None, Any]:
    """A YAML file's node tree (for line numbers) and its data, read strictly.

    Raises:
        ConfigError: as :func:`read_text`, a YAML syntax error, a duplicate key or an integer
            too long to be meant, naming the file and the line.
    """
    path = Path(path)
    loader = _StrictLoader(read_text(path))
    try:
        node = loader.get_single_node()
        data = None if node is None else loader.construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = None if mark is None else mark.line + 1
        raise ConfigError(str(path), line, None, f"invalid YAML: {exc.problem}") from None
    except (ValueError, RecursionError) as exc:  # what the YAML constructors let through
        raise ConfigError(str(path), None, None, f"invalid YAML: {exc}") from None
    finally:
        loader.dispose()
    return node, data


def load_yaml(path: str | Path, schema: type[M]) -> M:
    """Read a YAML file into ``schema``.

    Raises:
        ConfigError: naming the file, the line and the field, for a missing, unreadable or
            too large file, one that is not UTF-8 text, a YAML syntax error, a duplicate key,
            or any schema violation (the first one; the message counts the others).
    """
    path = Path(path)
    node, data = read_yaml(path)
    try:
        return schema.model_validate(data if data is not None else {})
    except ValidationError as exc:
        errors = exc.errors(include_url=False)
        first = errors[0]
        loc = tuple(k for k in first["loc"] if not (isinstance(k, str) and k[:1].isupper()))
        loc = tuple(k for k in loc if k not in ("function-after", "float", "str"))
        more = f" (and {len(errors) - 1} more error(s))" if len(errors) > 1 else ""
        message = first["msg"].removeprefix("Value error, ")
        if first["type"] == "missing":
            message = "missing: this field is required"
        elif first["type"] == "extra_forbidden":
            message = "unknown field: " + message.lower()
        elif "input" in first and first["type"] not in ("value_error",):
            message = f"{message} (got {_shown(first['input'])})"
        raise ConfigError(str(path), _node_line(node, loc), _field(loc), message + more) from None


def _shown(value: Any, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters (a value can be a 1 MB string)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 5] + " ...)"


def load_robot(path: str | Path) -> MobileManipulatorConfig | SEADeltaAMRConfig:
    """Either kind of robot file: an SEA-delta AMR (it has ``delta``) or an arm on a base."""
    _, data = read_yaml(path)
    schema: type[MobileManipulatorConfig] | type[SEADeltaAMRConfig] = (
        SEADeltaAMRConfig if isinstance(data, dict) and "delta" in data else MobileManipulatorConfig
    )
    return load_yaml(path, schema)
