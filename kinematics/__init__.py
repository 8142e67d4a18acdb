"""Kinematics of mobile manipulators: MDH arms on Pinocchio, frames, base placement. Pure math."""

from .config import MobileManipulatorConfig, load_yaml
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
from .workspace import ArmWorkspace

__all__ = [
    "ArmWorkspace",
    "BasePlacement",
    "Circle",
    "MobileManipulator",
    "Obstacle",
    "Polygon",
    "ConfigError",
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
