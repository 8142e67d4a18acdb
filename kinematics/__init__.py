"""Kinematics of mobile manipulators: MDH arm, SEA delta, wheeled bases, odometry. Pure math.

Names are loaded on first use, so that importing one submodule (e.g. ``kinematics.config``)
does not pull in Pinocchio and SciPy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

_EXPORTS = {
    "ArmWorkspace": ".workspace",
    "BasePlacement": ".mobile",
    "Circle": ".geometry",
    "ConfigError": ".errors",
    "DeltaGeometry": ".delta",
    "DeltaKinematics": ".delta",
    "DifferentialDrive": ".drives",
    "Encoder": ".odometry",
    "IKResult": ".mdh",
    "InvalidInputError": ".errors",
    "JointLimitError": ".errors",
    "KinematicsError": ".errors",
    "MDHArm": ".mdh",
    "MDHParameters": ".mdh",
    "MecanumDrive": ".drives",
    "MobileManipulator": ".mobile",
    "MobileManipulatorConfig": ".config",
    "Obstacle": ".geometry",
    "Odometry": ".odometry",
    "OmniDrive": ".drives",
    "Polygon": ".geometry",
    "Pose2D": ".frames",
    "Prism": ".geometry",
    "SEADeltaAMRConfig": ".config",
    "Twist": ".drives",
    "UnknownFrameError": ".errors",
    "UnreachableError": ".errors",
    "WheeledBase": ".drives",
    "drive_from_config": ".drives",
    "euler_to_matrix": ".frames",
    "integrate_twist": ".odometry",
    "load_yaml": ".config",
    "matrix_to_euler": ".frames",
}

if TYPE_CHECKING:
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
    from .geometry import Circle, Obstacle, Polygon, Prism
    from .mdh import IKResult, MDHArm, MDHParameters
    from .mobile import BasePlacement, MobileManipulator
    from .odometry import Encoder, Odometry, integrate_twist
    from .workspace import ArmWorkspace

__all__ = [
    "ArmWorkspace",
    "BasePlacement",
    "Circle",
    "ConfigError",
    "DeltaGeometry",
    "DeltaKinematics",
    "DifferentialDrive",
    "Encoder",
    "IKResult",
    "InvalidInputError",
    "JointLimitError",
    "KinematicsError",
    "MDHArm",
    "MDHParameters",
    "MecanumDrive",
    "MobileManipulator",
    "MobileManipulatorConfig",
    "Obstacle",
    "Odometry",
    "OmniDrive",
    "Polygon",
    "Pose2D",
    "Prism",
    "SEADeltaAMRConfig",
    "Twist",
    "UnknownFrameError",
    "UnreachableError",
    "WheeledBase",
    "drive_from_config",
    "euler_to_matrix",
    "integrate_twist",
    "load_yaml",
    "matrix_to_euler",
]


def __getattr__(name: str) -> Any:
    """Import the submodule that defines ``name`` on first use."""
    if name not in _EXPORTS:
        raise AttributeError(f"module 'kinematics' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name], __name__), name)
    globals()[name] = value
    return value
