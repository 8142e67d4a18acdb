"""Kinematics of mobile manipulators: MDH arm, SEA delta, wheeled bases, odometry. Pure math."""

from .config import MobileManipulatorConfig, SEADeltaAMRConfig, load_yaml
from .delta import DeltaGeometry, DeltaKinematics
from .drives import (
    DifferentialDrive,
    MecanumDrive,
    OmniDrive,
    Twist,
    WheeledBase,
    drive_from_config,
)
from .errors import (
    ConfigError,
    InvalidInputError,
    JointLimitError,
    KinematicsError,
    UnknownFrameError,
    UnreachableError,
)
from .frames import Pose2D, euler_to_matrix, matrix_to_euler
from .geometry import Circle, Obstacle, Polygon
from .mdh import IKResult, MDHArm, MDHParameters
from .mobile import BasePlacement, MobileManipulator
from .odometry import Encoder, Odometry, integrate_twist
from .workspace import ArmWorkspace

__all__ = [
    "ArmWorkspace",
    "BasePlacement",
    "Circle",
    "MobileManipulator",
    "Obstacle",
    "Polygon",
    "ConfigError",
    "DeltaGeometry",
    "DeltaKinematics",
    "DifferentialDrive",
    "Encoder",
    "MecanumDrive",
    "Odometry",
    "OmniDrive",
    "SEADeltaAMRConfig",
    "Twist",
    "WheeledBase",
    "drive_from_config",
    "integrate_twist",
    "IKResult",
    "InvalidInputError",
    "JointLimitError",
    "KinematicsError",
    "MDHArm",
    "MDHParameters",
    "MobileManipulatorConfig",
    "Pose2D",
    "UnknownFrameError",
    "UnreachableError",
    "euler_to_matrix",
    "load_yaml",
    "matrix_to_euler",
]
